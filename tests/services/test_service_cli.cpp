// Every service answers --help and rejects bad config naming the key and the allowed values,
// before it joins DDS.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "../support/process.hpp"

using neuroservo::testing::bin;
using neuroservo::testing::Process;
using namespace std::chrono_literals;

namespace {

struct Case {
  std::string exe;
  std::string yaml;
  std::vector<std::string> must_contain;
};

std::string run_with_config(const std::string& exe, const std::string& yaml, int* code) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("ns-cfg-" + std::to_string(getpid()) + "-" + exe + ".yaml");
  std::ofstream(path) << yaml;
  Process p({bin(exe), "--config", path.string(), "--domain", "231"});
  EXPECT_TRUE(p.wait(30s)) << exe << " did not exit on bad config";
  *code = p.exit_code().value_or(-100);
  std::filesystem::remove(path);
  return p.output();
}

}  // namespace

class ServiceCli : public ::testing::TestWithParam<std::string> {};

TEST_P(ServiceCli, AnswersHelp) {
  Process p({bin(GetParam()), "--help"});
  ASSERT_TRUE(p.wait(10s));
  EXPECT_EQ(p.exit_code(), 0);
  const auto out = p.output();
  for (const char* opt : {"--config", "--domain", "--dds-participant", "--log-level"}) {
    EXPECT_NE(out.find(opt), std::string::npos) << GetParam() << " --help lacks " << opt;
  }
}

TEST_P(ServiceCli, RejectsUnknownKeysNamingThem) {
  int code = 0;
  const auto out = run_with_config(GetParam(), "no_such_key: 1\n", &code);
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("unknown key(s) 'no_such_key'"), std::string::npos) << out;
  EXPECT_EQ(out.find("up on DDS domain"), std::string::npos) << "joined DDS before checking config";
}

INSTANTIATE_TEST_SUITE_P(Services, ServiceCli,
                         ::testing::Values("neuroservo-rig", "neuroservo-gateway",
                                           "neuroservo-driver"));

// $NEUROSERVO_DOMAIN_ID is read by one function for the services and the CLI: a value that is no
// domain id is a config error naming it, not domain 0 or a wrapped number.
TEST(ServiceConfig, ADomainIdFromTheEnvironmentOutside0To232IsAnErrorNamingIt) {
  for (const char* bad : {"233", "12x", "-1"}) {
    ::setenv("NEUROSERVO_DOMAIN_ID", bad, 1);
    Process service({bin("neuroservo-gateway")});
    Process record({bin("neuroservo"), "record", "-o",
                    (std::filesystem::temp_directory_path() / "ns-env-domain.mcap").string()});
    ::unsetenv("NEUROSERVO_DOMAIN_ID");
    for (Process* p : {&service, &record}) {
      ASSERT_TRUE(p->wait(30s)) << bad;
      EXPECT_EQ(p->exit_code(), 2) << p->output();
      EXPECT_NE(p->output().find(std::string("NEUROSERVO_DOMAIN_ID must be an integer in [0, 232], got '") +
                                 bad + "'"),
                std::string::npos)
          << p->output();
    }
  }
  std::filesystem::remove(std::filesystem::temp_directory_path() / "ns-env-domain.mcap");
}

TEST(ServiceConfig, BadValuesNameTheKeyAndTheAllowedValues) {
  const std::vector<Case> cases = {
      {"neuroservo-rig", "mode: fast\n", {"'mode'", "[lockstep, realtime]", "'fast'"}},
      {"neuroservo-rig", "period_s: -0.1\n", {"'period_s'", "> 0"}},
      {"neuroservo-rig", "rig: {cameras: [{magnification: 9}, {}]}\n",
       {"magnification", "[0.7, 4.5]"}},
      {"neuroservo-gateway", "axis_max: [1, 2, 3]\n", {"'axis_max'", "10 numbers"}},
      {"neuroservo-gateway", "inputs: [{name: pfc}]\n", {"'inputs[0].topic' is required"}},
      {"neuroservo-driver", "segments: [{steps: 0, tau: [0,0,0,0,0,0,0,0,0,0]}]\n",
       {"'segments[0].steps'", "> 0"}},
  };
  for (const auto& c : cases) {
    int code = 0;
    const auto out = run_with_config(c.exe, c.yaml, &code);
    EXPECT_EQ(code, 2) << c.exe << ": " << c.yaml << out;
    for (const auto& s : c.must_contain) {
      EXPECT_NE(out.find(s), std::string::npos) << c.exe << " with " << c.yaml << " said: " << out;
    }
  }
}
