// The region services' strict config: `backend: snn` needs its model file (named with the file and
// the key), unknown keys and bad values are rejected with exit code 2 and a message naming the key
// (no DDS needed: the config is checked before the node is created).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "../support/process.hpp"

using neuroservo::testing::bin;
using neuroservo::testing::Process;
namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

struct Result {
  int code = -1;
  std::string output;
};

Result run(const std::string& exe, const std::string& yaml, std::vector<std::string> extra = {}) {
  const fs::path cfg = fs::temp_directory_path() /
                       ("ns-teacher-cfg-" + std::to_string(getpid()) + "-" + exe + ".yaml");
  std::ofstream(cfg) << yaml;
  std::vector<std::string> argv{bin(exe), "--config", cfg.string()};
  argv.insert(argv.end(), extra.begin(), extra.end());
  Process p(argv, {{"NEUROSERVO_DOMAIN_ID", "231"}, {"NEUROSERVO_DDS_PARTICIPANT", "loopback"}});
  Result r;
  const auto st = p.wait(20s);
  if (st && WIFEXITED(*st)) r.code = WEXITSTATUS(*st);
  r.output = p.output();
  fs::remove(cfg);
  return r;
}

// The region services (every one has its teacher and its snn backend).
const char* kServices[] = {"neuroservo-v1", "neuroservo-vh", "neuroservo-pfc_predict",
                           "neuroservo-pfc_summary", "neuroservo-pfc_plan"};

TEST(TeacherConfig, SnnBackendWithoutAModelIsRefusedNamingTheFileAndTheKey) {
  // Every region's snn backend needs its model file.
  for (const char* exe : {"neuroservo-v1", "neuroservo-vh", "neuroservo-cerebellum",
                          "neuroservo-pfc_predict", "neuroservo-pfc_summary", "neuroservo-pfc_plan"}) {
    const Result c = run(exe, "backend: snn\n");
    EXPECT_EQ(c.code, 2) << exe << "\n" << c.output;
    EXPECT_NE(c.output.find(".yaml: key 'model' is required with backend: snn"), std::string::npos)
        << exe << "\n" << c.output;
  }
  // Neither a backend that does not exist at all.
  const Result r = run("neuroservo-vh", "backend: quantum\n");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("'backend'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("snn"), std::string::npos) << r.output;
}

TEST(TeacherConfig, CheckConfigReadsTheConfigAndExitsBeforeDds) {
  for (const char* exe : kServices) {
    const Result ok = run(exe, "backend: teacher\n", {"--check-config"});
    EXPECT_EQ(ok.code, 0) << exe << "\n" << ok.output;
    EXPECT_NE(ok.output.find("config ok"), std::string::npos) << exe << "\n" << ok.output;
    EXPECT_EQ(ok.output.find("up on DDS domain"), std::string::npos) << exe << "\n" << ok.output;
    const Result bad = run(exe, "backend: snn\n", {"--check-config"});
    EXPECT_EQ(bad.code, 2) << exe << "\n" << bad.output;
  }
}

TEST(TeacherConfig, UnknownKeysAndBadValuesAreRejected) {
  Result r = run("neuroservo-pfc_summary", "backend: teacher\ndeadline: 0.1\n");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("deadline"), std::string::npos) << r.output;
  r = run("neuroservo-vh", "direction: guess\n");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("direction"), std::string::npos) << r.output;
  r = run("neuroservo-pfc_plan", "calibration: no-such-file.yaml\n");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("calibration"), std::string::npos) << r.output;
  r = run("neuroservo-v1", "gate_px: -1\n");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("gate_px"), std::string::npos) << r.output;
  r = run("neuroservo-pfc_plan", "retreat_along: sideways\n");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("retreat_along"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("both_views"), std::string::npos) << r.output;
  r = run("neuroservo-pfc_predict", "history: 9\n");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("history"), std::string::npos) << r.output;
}

}  // namespace
