// `neuroservo calibrate` as its own process over loopback on a DDS domain of this test's own:
//  - against the simulated rig + gateway + v1 (teacher backend): the regressed ᶜᵘJ_w matches the
//    simulator's exact J_u from rig/truth (read here only, to check; calibrate never reads it),
//    and the written file loads with regions' loader;
//  - against a scripted fake v1: a clear failure when features are never valid, when the features
//    do not move (rank-deficient fit), and when no v1/state arrives at all.
#include <neuroservo/dds/node.hpp>
#include <neuroservo/msgs/convert.hpp>
#include <neuroservo/regions/calibration.hpp>

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include "../support/declared.hpp"
#include "../support/service_test.hpp"

using neuroservo::testing::bin;
using neuroservo::testing::Process;
using neuroservo::testing::source;
namespace dds = neuroservo::dds;
namespace msg = neuroservo::msg;
namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

/// `neuroservo calibrate` and the services it talks to, on this case's own domain (suite base 10).
class CalibrateTest : public neuroservo::testing::ServiceTest {
 protected:
  CalibrateTest() : ServiceTest(10, "calib") {}
  Process& calibrate(std::vector<std::string> extra) {
    std::vector<std::string> argv = {bin("neuroservo"), "calibrate", "--out", out(), "--base",
                                     source("deploy/config/calibration.yaml")};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return start(argv, "calibrate.log");
  }
  std::string out() const { return (dir() / "calibration.yaml").string(); }
};

/// Stands where v1 would: publishes `state(k)` for step k, waits for calibrate's Torque of step k,
/// then goes on to k + 1 (re-publishing a step whose answer is late), until `stop`.
/// Publishes v1/state and advances a step when calibrate's torque for it arrives, or, with
/// `through_gateway`, when the gateway's command for it arrives (lockstep as with a rig: nothing
/// moves on before the gateway carries the drive).
void fake_v1(dds::Node& node, std::atomic<bool>& stop,
             const std::function<msg::ObjectState(std::uint64_t)>& state,
             bool through_gateway = false) {
  auto writer = neuroservo::testing::stand_in<msg::ObjectState>(node, "calibrate", "state");
  auto torque = neuroservo::testing::observe<msg::Torque>(node, "calibrate", "torque");
  auto command = neuroservo::testing::observe<msg::Command>(node, "gateway", "command");
  std::uint64_t k = 0;
  while (!stop) {
    msg::ObjectState s = state(k);
    s.header(msg::make_header(k, "fake-v1"));
    writer.write(s);
    if (through_gateway) {
      if (auto c = command.wait_take(100ms); c && c->header().step() == k) ++k;
    } else if (auto t = torque.wait_take(100ms); t && t->header().step() == k) {
      ++k;
    }
  }
}

msg::ObjectState still_state(bool valid) {
  msg::ObjectState s;
  const double x[12] = {300, 250, 310, 250, 200, 260, 400, 260, 0.1, 0.1, 3.0, 3.0};
  for (int i = 0; i < 12; ++i) s.x()[i] = x[i];
  for (int i = 0; i < 4; ++i) {
    s.radius_px()[i] = 25.0;
    s.valid()[i] = valid;
  }
  return s;
}

}  // namespace

TEST_F(CalibrateTest, RegressedJacobianMatchesTheSimulatorsExactOne) {
  std::mutex m;
  std::optional<msg::RigTruth> first_truth;
  auto truth = neuroservo::testing::observe<msg::RigTruth>(node(), "rig", "truth",
                                   [&](const msg::RigTruth& t, const dds::SampleMeta&) {
                                     std::lock_guard l(m);
                                     if (!first_truth) first_truth = t;
                                   });
  start({bin("neuroservo-rig"), "--config", source("deploy/config/calibrate/rig.yaml")}, "rig.log");
  start({bin("neuroservo-gateway"), "--config", source("deploy/config/calibrate/gateway.yaml")},
        "gateway.log");
  start({bin("neuroservo-v1"), "--config", source("deploy/config/teacher/v1.yaml")}, "v1.log");
  auto& cal = calibrate({"--period-s", "0.05"});  // all 10 axes
  ASSERT_TRUE(cal.wait(100s)) << "calibrate did not finish\n" << logs();
  ASSERT_EQ(cal.exit_code(), 0) << logs();
  const std::string output = cal.output();
  EXPECT_NE(output.find("residual"), std::string::npos) << output;
  EXPECT_NE(output.find("disagreement"), std::string::npos) << output;

  const auto c = neuroservo::regions::load_calibration(out());  // regions' loader accepts it
  EXPECT_EQ(c.source.rfind("neuroservo calibrate", 0), 0u) << c.source;
  {
    std::ifstream in(out());
    std::string first_line;
    std::getline(in, first_line);
    EXPECT_EQ(first_line, "# source: neuroservo calibrate");
  }
  std::lock_guard l(m);
  ASSERT_TRUE(first_truth) << logs();
  Eigen::Matrix<double, 4, 3> exact;
  for (int r = 0; r < 4; ++r)
    for (int col = 0; col < 3; ++col) exact(r, col) = first_truth->jacobian_u()[3 * r + col];
  const double rel = (c.J_u - exact).norm() / exact.norm();
  std::cout << "J_u regressed:\n" << c.J_u << "\nexact:\n" << exact << "\nrelative error " << rel
            << "\n";
  EXPECT_LT(rel, 0.02) << logs();
  // Every entry's sign and size: a non-zero exact entry within 2 % of its own value.
  for (int r = 0; r < 4; ++r)
    for (int col = 0; col < 3; ++col)
      EXPECT_NEAR(c.J_u(r, col), exact(r, col), 0.02 * exact.cwiseAbs().maxCoeff())
          << "J_u(" << r << ", " << col << ")";
  // Radii measured from v1's radius_px are near the simulator's.
  EXPECT_NEAR(c.radius_um[0], first_truth->a().radius(), 0.05 * first_truth->a().radius());
  EXPECT_NEAR(c.radius_um[1], first_truth->b().radius(), 0.05 * first_truth->b().radius());
  // J_alpha of a at the start pose: regressed close to the exact one, signs included.
  for (int o = 0; o < 2; ++o) {
    const auto* ja = o == 0 ? first_truth->jacobian_alpha_a().data()
                            : first_truth->jacobian_alpha_b().data();
    Eigen::Matrix2d exact_alpha;
    exact_alpha << ja[0], ja[1], ja[2], ja[3];
    const double rel_alpha = (c.J_alpha[o] - exact_alpha).norm() / exact_alpha.norm();
    std::cout << "J_alpha " << o << " regressed:\n" << c.J_alpha[o] << "\nexact:\n" << exact_alpha
              << "\nrelative error " << rel_alpha << "\n";
    EXPECT_LT(rel_alpha, 0.1);
  }
}

TEST_F(CalibrateTest, FailsClearlyWhenV1NeverReportsValidFeatures) {
  std::atomic<bool> stop{false};
  std::thread v1([&] { fake_v1(node(), stop, [](std::uint64_t) { return still_state(false); }); });
  auto& cal = calibrate({"--settle-steps", "2", "--timeout-s", "10"});
  const auto done = cal.wait(30s);
  stop = true;
  v1.join();
  ASSERT_TRUE(done) << logs();
  EXPECT_NE(cal.exit_code(), 0);
  EXPECT_NE(cal.output().find("v1 never reported valid features for object a"), std::string::npos)
      << cal.output();
  EXPECT_FALSE(fs::exists(out()));
}

TEST_F(CalibrateTest, FailsClearlyWhenTheFitIsRankDeficient) {
  // Valid features that never move: J_u regresses to zero, which has no pseudo-inverse.
  std::atomic<bool> stop{false};
  std::thread v1([&] { fake_v1(node(), stop, [](std::uint64_t) { return still_state(true); }); });
  auto& cal = calibrate({"--settle-steps", "2", "--drive-steps", "2", "--timeout-s", "10"});
  const auto done = cal.wait(30s);
  stop = true;
  v1.join();
  ASSERT_TRUE(done) << logs();
  EXPECT_NE(cal.exit_code(), 0);
  EXPECT_NE(cal.output().find("rank deficient"), std::string::npos) << cal.output();
  EXPECT_FALSE(fs::exists(out()));
}

TEST_F(CalibrateTest, FailsClearlyWithoutV1) {
  auto& cal = calibrate({"--timeout-s", "1"});
  ASSERT_TRUE(cal.wait(20s)) << logs();
  EXPECT_NE(cal.exit_code(), 0);
  EXPECT_NE(cal.output().find("no new v1/state within --timeout-s"), std::string::npos)
      << cal.output();
}

TEST_F(CalibrateTest, RefusesARunTheGatewaySaturated) {
  // 200 um in 5 steps of 0.05 s is 800 um/s, above this gateway's 100 um/s axis limit: the moves
  // did not travel the commanded distance, so no Jacobian may be fitted from them.
  // The test plays the rig's task/goal (latched), from which the gateway takes τ_max.
  auto goal = neuroservo::testing::stand_in<msg::Goal>(node(), "gateway", "goal");
  goal.write(msg::to_goal(neuroservo::task::StateX::Zero(), neuroservo::task::TaskParams{},
                          msg::make_header(0, "test")));
  start({bin("neuroservo-gateway"), "--config",
         write("gw.yaml", "axis_max: [100, 100, 100, 100, 100, 100, 0.5, 0.5, 0.5, "
                          "0.5]\ndeadline_s: 2.5\ninputs: [{name: pfc, topic: pfc/torque}]\n")},
        "gateway.log");
  // As the rig does (--wait-goal-readers), start stepping only once the gateway holds the task:
  // before it, the gateway safe-stops every step.
  ASSERT_TRUE(goal.wait_for_matched(1, std::chrono::seconds(30))) << logs();
  ASSERT_TRUE(goal.wait_for_acknowledgments(std::chrono::seconds(30))) << logs();
  std::atomic<bool> stop{false};
  std::thread v1([&] {
    fake_v1(node(), stop, [](std::uint64_t) { return still_state(true); }, /*through_gateway=*/true);
  });
  auto& cal = calibrate({"--settle-steps", "2", "--timeout-s", "10", "--axes", "0,1,2,3,4,5"});
  const auto done = cal.wait(30s);
  stop = true;
  v1.join();
  ASSERT_TRUE(done) << logs();
  EXPECT_NE(cal.exit_code(), 0);
  EXPECT_NE(cal.output().find("the gateway saturated"), std::string::npos) << logs();
  EXPECT_FALSE(fs::exists(out()));
}

TEST_F(CalibrateTest, ChecksItsOptions) {
  auto& bad_out = start({bin("neuroservo"), "calibrate", "--out", (dir() / "no/such/cal.yaml").string(),
                         "--base", source("deploy/config/calibration.yaml")},
                        "bad_out.log");
  ASSERT_TRUE(bad_out.wait(20s));
  EXPECT_NE(bad_out.exit_code(), 0);
  EXPECT_NE(bad_out.output().find("--out: folder"), std::string::npos) << bad_out.output();
  auto& bad_axis = start({bin("neuroservo"), "calibrate", "--out", out(), "--base",
                          source("deploy/config/calibration.yaml"), "--axes", "0,10"},
                         "bad_axis.log");
  ASSERT_TRUE(bad_axis.wait(20s));
  EXPECT_NE(bad_axis.exit_code(), 0);
  EXPECT_NE(bad_axis.output().find("--axes"), std::string::npos) << bad_axis.output();
}
