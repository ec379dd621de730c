// `cmake --install` into a temporary prefix, then the installed CLI and services run from another
// folder: they take their defaults from <prefix>/share/neuroservo, or from $NEUROSERVO_HOME
// (common/io's home.hpp), never from the working directory.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "../support/process.hpp"

using neuroservo::testing::Process;
namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

std::string read(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

/// A prefix with the build installed in it, and an empty working folder beside it that the
/// commands run from (the test process changes into it and back).
class Install : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("ns-install-" + std::to_string(getpid()));
    fs::remove_all(root_);
    prefix_ = root_ / "prefix";
    work_ = root_ / "work";
    fs::create_directories(work_);
    unsetenv("NEUROSERVO_HOME");  // the tests set it where they mean to
    Process install({NEUROSERVO_CMAKE_COMMAND, "--install", NEUROSERVO_BINARY_DIR, "--prefix",
                     prefix_.string()});
    ASSERT_TRUE(install.wait(120s).has_value()) << install.output();
    ASSERT_EQ(install.exit_code(), 0) << install.output();
    old_cwd_ = fs::current_path();
    fs::current_path(work_);
  }
  void TearDown() override {
    fs::current_path(old_cwd_);
    unsetenv("NEUROSERVO_HOME");
    std::error_code ec;
    fs::remove_all(root_, ec);
  }

  fs::path home() const { return prefix_ / "share" / "neuroservo"; }
  std::string installed(const std::string& name) const { return (prefix_ / "bin" / name).string(); }

  /// Runs `argv` from work_ to its end; its exit code and output.
  std::pair<int, std::string> run(std::vector<std::string> argv) {
    Process p(std::move(argv));
    if (!p.wait(240s)) return {-1, "timed out\n" + p.output()};
    return {*p.exit_code(), p.output()};
  }
  /// `neuroservo eval avoidance` of one episode on exact features into work_/out.
  std::pair<int, std::string> eval_one() {
    return run({installed("neuroservo"), "eval", "avoidance", "--episodes", "1", "--perception",
                "features", "--jobs", "2", "--out", "out"});
  }

  fs::path root_, prefix_, work_, old_cwd_;
};

TEST_F(Install, LaysOutTheProgramsAndTheHome) {
  for (const char* p : {"neuroservo", "neuroservo-rig", "neuroservo-gateway", "neuroservo-driver",
                        "neuroservo-v1", "neuroservo-vh", "neuroservo-pfc_predict",
                        "neuroservo-pfc_summary", "neuroservo-pfc_plan", "neuroservo-cerebellum",
                        "neuroservo-episode-monitor"})
    EXPECT_TRUE(fs::exists(installed(p))) << p;
  for (const auto& e : fs::directory_iterator(prefix_ / "bin")) {
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(name == "neuroservo" || name.rfind("neuroservo-", 0) == 0) << "installed: " << name;
  }
  for (const char* f : {"deploy/local.yaml", "deploy/teacher.yaml", "deploy/bringup.yaml",
                        "deploy/calibrate.yaml", "deploy/config/calibration.yaml",
                        "deploy/config/teacher/rig.yaml", "deploy/config/snn/vh.yaml",
                        "models/vh_compact.nsm", "deploy/fastdds/profiles.xml",
                        "config/control/gains.yaml", "presets/cerebellum_compact.yaml",
                        "plot/fig11.py"})
    EXPECT_TRUE(fs::exists(home() / f)) << f;
}

// From an empty folder the installed eval reads the installed deployment and writes its results.
TEST_F(Install, EvalRunsFromAnotherFolder) {
  const auto [rc, out] = eval_one();
  ASSERT_EQ(rc, 0) << out;
  const auto j = nlohmann::json::parse(read(work_ / "out" / "summary.json"));
  EXPECT_EQ(j["episodes"], 1);
  EXPECT_EQ(j["runs"].size(), 2u);  // predictive and baseline
  EXPECT_EQ(j["config"]["rig"], (home() / "deploy/config/teacher/rig.yaml").string());
  EXPECT_EQ(j["config"]["gains"], (home() / "config/control/gains.yaml").string());
  EXPECT_EQ(j["config"]["members"], 3);
  EXPECT_TRUE(fs::exists(work_ / "out" / "traces" / "episode_0000_predictive.csv"));
  EXPECT_TRUE(fs::exists(work_ / "out" / "traces" / "episode_0000_baseline.csv"));
}

// The installed demo checks: every service found beside the installed neuroservo, every service's
// config parses (--check-config: the snn configs' models found in the installed models/), the
// ports and the ensemble match.
TEST_F(Install, LaunchCheckRunsFromAnotherFolder) {
  const std::string file = (home() / "deploy/local.yaml").string();
  const auto [rc, out] = run({installed("neuroservo"), "launch", file, "--check"});
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find(file + ": ok, 11 services match the loop declaration"), std::string::npos)
      << out;
}

// NEUROSERVO_HOME replaces the install's home: a copy with an ensemble of 2 is what eval runs.
TEST_F(Install, HomeFromTheEnvironment) {
  const fs::path copy = root_ / "home";
  fs::copy(home(), copy, fs::copy_options::recursive);
  const fs::path summary = copy / "deploy/config/teacher/pfc_summary.yaml";
  std::string text = read(summary);
  const auto at = text.find("members: 3");
  ASSERT_NE(at, std::string::npos) << text;
  std::ofstream(summary) << text.replace(at, 10, "members: 2");
  setenv("NEUROSERVO_HOME", copy.c_str(), 1);

  const auto [rc, out] = eval_one();
  ASSERT_EQ(rc, 0) << out;
  const auto j = nlohmann::json::parse(read(work_ / "out" / "summary.json"));
  EXPECT_EQ(j["config"]["pfc_summary"], summary.string());
  EXPECT_EQ(j["config"]["members"], 2);

  // The copy's teacher loop runs 3 pfc_predict services against its ensemble of 2.
  const std::string file = (copy / "deploy/teacher.yaml").string();
  const auto [lrc, lout] = run({installed("neuroservo"), "launch", file, "--check"});
  EXPECT_EQ(lrc, 2) << lout;
  EXPECT_NE(lout.find("expects 2 members (" + summary.string() + ": members), the launch runs 3"),
            std::string::npos)
      << lout;
}

// A default that is not in the home says where it was looked for and how to choose another; a
// service's default (v1 without --config: the home's calibration) comes from the home as well.
TEST_F(Install, MissingDefaultsSayWhereTheyWereLookedFor) {
  const fs::path empty = root_ / "empty-home";
  fs::create_directories(empty);
  setenv("NEUROSERVO_HOME", empty.c_str(), 1);
  const auto [rc, out] = eval_one();
  EXPECT_NE(rc, 0);
  EXPECT_NE(out.find("--rig: cannot read '" + (empty / "deploy/config/teacher/rig.yaml").string() +
                     "' (the default, from the neuroservo home " + empty.string() +
                     " ($NEUROSERVO_HOME); pass --rig FILE, or set NEUROSERVO_HOME"),
            std::string::npos)
      << out;

  const auto [vrc, vout] = run({installed("neuroservo-v1"), "--check-config"});
  EXPECT_EQ(vrc, 2) << vout;
  EXPECT_NE(vout.find((empty / "deploy/config/calibration.yaml").string()), std::string::npos)
      << vout;
  EXPECT_NE(vout.find("the default, from the neuroservo home " + empty.string()), std::string::npos)
      << vout;
}

}  // namespace
