#pragma once
// Test support: "hosts" on one machine (issue 14), as scripts/hosts makes them: N network
// namespaces <prefix>h1..hN on a bridge of the case's own, torn down (with whatever still runs in
// them) in TearDown, also when an assertion ended the test early.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

#include "process.hpp"

namespace neuroservo::testing {

/// Whether this process may make network namespaces and bridges: root with CAP_NET_ADMIN and
/// CAP_SYS_ADMIN (a container may drop them from root). The reason when not, else empty.
inline std::string hosts_unavailable() {
  if (geteuid() != 0) return "needs root (network namespaces: scripts/hosts)";
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);) {
    if (line.rfind("CapEff:", 0) != 0) continue;
    const unsigned long long caps = std::stoull(line.substr(7), nullptr, 16);
    if (!(caps & (1ull << 12)) || !(caps & (1ull << 21)))
      return "root lacks CAP_NET_ADMIN or CAP_SYS_ADMIN (network namespaces)";
  }
  return "";
}

/// A case with its own DDS domain (test_domain(base)), a work folder and its own hosts: prefix
/// "nt<domain>-", bridge "ntb<domain>", subnet 10.231.0 (each bridge is a network of its own, so
/// cases running at once may share the subnet). Skips, naming the reason, only when the process
/// may not make namespaces.
class HostsTest : public ::testing::Test {
 protected:
  explicit HostsTest(int domain_base, std::string tag) : base_(domain_base), tag_(std::move(tag)) {}

  void SetUp() override {
    if (const auto why = hosts_unavailable(); !why.empty()) GTEST_SKIP() << why;
    domain_ = test_domain(base_);
    prefix_ = "nt" + std::to_string(domain_) + "-";
    bridge_ = "ntb" + std::to_string(domain_);
    dir_ = std::filesystem::temp_directory_path() /
           ("ns-" + tag_ + "-" + std::to_string(getpid()));
    std::filesystem::create_directories(dir_);
    active_ = true;
  }
  void TearDown() override {
    if (!active_) return;
    procs_.clear();  // SIGKILL what is left; the launcher's services get SIGTERM (PDEATHSIG)
    hosts("down");   // and whatever still runs in the namespaces, SIGKILL
    clean_dds_shm(domain_);
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }

  /// `scripts/hosts CMD` on this case's prefix and bridge; fails the test when it fails.
  void hosts(const std::string& cmd) {
    const std::string line = source("scripts/hosts") + " " + cmd + " --prefix " + prefix_ +
                             " --bridge " + bridge_ + " > " + (dir_ / "hosts.log").string() +
                             " 2>&1";
    const int rc = std::system(line.c_str());
    std::ifstream in(dir_ / "hosts.log");
    const std::string out((std::istreambuf_iterator<char>(in)), {});
    EXPECT_EQ(rc, 0) << line << "\n" << out;
  }

  /// `neuroservo launch FILE --hosts netns` on this case's hosts and domain; logs in dir()/logs.
  Process& launch(const std::string& file) {
    procs_.push_back(std::make_unique<Process>(
        std::vector<std::string>{bin("neuroservo"), "launch", file, "--hosts", "netns",
                                 "--netns-prefix", prefix_, "--domain", std::to_string(domain_),
                                 "--quiet", "--log-dir", (dir_ / "logs").string()},
        std::map<std::string, std::string>{}, (dir_ / "launch.log").string()));
    return *procs_.back();
  }

  /// `neuroservo launch FILE --host H` inside H's namespace, as a real machine H runs it; its
  /// logs in dir()/logs-H.
  Process& launch_on(const std::string& host, const std::string& file) {
    procs_.push_back(std::make_unique<Process>(
        std::vector<std::string>{"/sbin/ip", "netns", "exec", prefix_ + host, bin("neuroservo"),
                                 "launch", file, "--host", host, "--domain",
                                 std::to_string(domain_), "--quiet", "--log-dir",
                                 (dir_ / ("logs-" + host)).string()},
        std::map<std::string, std::string>{}, (dir_ / ("launch-" + host + ".log")).string()));
    return *procs_.back();
  }

  /// A service's log of the last launch ("" while it has none); `logs` names another log folder
  /// (launch_on's "logs-H").
  std::string log(const std::string& service, const std::string& logs = "logs") const {
    std::ifstream in(dir_ / logs / (service + ".log"));
    return std::string(std::istreambuf_iterator<char>(in), {});
  }

  /// Waits until `service`'s log holds `text`, or `launcher` ends, or `timeout`; true when seen.
  bool wait_for_log(Process& launcher, const std::string& service, const std::string& text,
                    std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      if (log(service).find(text) != std::string::npos) return true;
      if (!launcher.running()) return log(service).find(text) != std::string::npos;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  }

  /// Writes `body` to dir()/name; returns the path.
  std::string write(const std::string& name, const std::string& body) const {
    const auto p = (dir_ / name).string();
    std::ofstream(p) << body;
    return p;
  }

  int domain() const { return domain_; }
  const std::filesystem::path& dir() const { return dir_; }

 private:
  int base_;
  std::string tag_;
  bool active_ = false;
  int domain_ = -1;
  std::string prefix_, bridge_;
  std::filesystem::path dir_;
  std::vector<std::unique_ptr<Process>> procs_;
};

}  // namespace neuroservo::testing
