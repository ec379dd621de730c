#pragma once
// Test support: the fixture of every multi-process test.
#include <neuroservo/dds/node.hpp>

#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

#include "process.hpp"

namespace neuroservo::testing {

/// A multi-process test case: a DDS domain of its own (test_domain(base)), a work folder, an
/// observer node on loopback in that domain, and child processes started with the domain in
/// their environment. TearDown kills what still runs, drops the node, removes the domain's shared
/// memory and the folder, also when an assertion ended the test early.
///
/// A reader a test makes on node() must be a local declared after the state its callback fills,
/// so that it is destroyed (its callbacks stopped) before that state.
class ServiceTest : public ::testing::Test {
 protected:
  /// `domain_base`: the suite's base (tests/README.md); `tag` names the work folder.
  ServiceTest(int domain_base, std::string tag) : base_(domain_base), tag_(std::move(tag)) {}

  void SetUp() override {
    domain_ = test_domain(base_);
    dir_ = std::filesystem::temp_directory_path() / ("ns-" + tag_ + "-" + std::to_string(getpid()));
    std::filesystem::create_directories(dir_);
    env_ = {{"NEUROSERVO_DOMAIN_ID", std::to_string(domain_)},
            {"NEUROSERVO_DDS_PARTICIPANT", "loopback"}};
    node_ = std::make_unique<dds::Node>("test-observer", domain_, dds::NodeOptions{"", "loopback"});
  }
  void TearDown() override {
    procs_.clear();  // SIGKILL what is left
    node_.reset();
    clean_dds_shm(domain_);
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }

  int domain() const { return domain_; }
  dds::Node& node() { return *node_; }
  const std::filesystem::path& dir() const { return dir_; }
  /// The environment every child gets (the domain, loopback only).
  const std::map<std::string, std::string>& env() const { return env_; }

  /// Writes `body` to dir()/name; returns the path.
  std::string write(const std::string& name, const std::string& body) const {
    const auto p = (dir_ / name).string();
    std::ofstream(p) << body;
    return p;
  }
  /// Starts `argv` with env(); its stdout and stderr go to dir()/log.
  Process& start(std::vector<std::string> argv, const std::string& log) {
    procs_.push_back(std::make_unique<Process>(std::move(argv), env_, (dir_ / log).string()));
    return *procs_.back();
  }
  /// Sends `sig` to every child, then waits up to `timeout` for each.
  void stop_all(int sig = SIGTERM, std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    for (auto& p : procs_) p->signal(sig);
    for (auto& p : procs_) p->wait(timeout);
  }
  /// Every child's output, in start order.
  std::string logs() const {
    std::string s;
    for (const auto& p : procs_) s += "----\n" + p->output();
    return s;
  }

 private:
  int base_;
  std::string tag_;
  int domain_ = -1;
  std::filesystem::path dir_;
  std::map<std::string, std::string> env_;
  std::unique_ptr<dds::Node> node_;
  std::vector<std::unique_ptr<Process>> procs_;
};

}  // namespace neuroservo::testing
