// Multi-process: deploy/local.yaml, the demo: the loop with every region on its spiking network
// (the shipped models), launched as `neuroservo launch` runs it, on a DDS domain of this test's
// own over loopback. The default scenario must end with its goal reached and no collision, as the
// episode monitor reports it.
#include <gtest/gtest.h>

#include <string>

#include "../support/monitor_summary.hpp"
#include "../support/service_test.hpp"

using neuroservo::testing::bin;
using neuroservo::testing::source;
using namespace std::chrono_literals;

namespace {

/// Suite base 220 (tests/README.md).
class SnnDemo : public neuroservo::testing::ServiceTest {
 protected:
  SnnDemo() : ServiceTest(220, "snn-demo") {}
};

TEST_F(SnnDemo, TheLoopOnTheSpikingNetworksReachesTheDemosGoalWithoutCollision) {
  auto& launch = start({bin("neuroservo"), "launch", source("deploy/local.yaml"), "--domain",
                        std::to_string(domain()), "--log-dir", (dir() / "logs").string()},
                       "launch.log");
  const auto status = launch.wait(280s);  // the monitor ends the launch (111 steps here)
  const std::string out = launch.output();
  ASSERT_TRUE(status.has_value()) << "the loop did not end\n" << out;
  EXPECT_EQ(launch.exit_code(), 0) << out;
  EXPECT_TRUE(neuroservo::testing::reached_goal_without_collision(
      neuroservo::testing::monitor_summary(out)))
      << out;
  // Every region ran its network: each snn service says which model it loaded.
  for (const char* region : {"v1", "vh", "pfc_predict", "pfc_summary", "pfc_plan", "cerebellum"})
    EXPECT_NE(out.find(std::string("config/snn/") + region + ".yaml"), std::string::npos) << region;
}

}  // namespace
