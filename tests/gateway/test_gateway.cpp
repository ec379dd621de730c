// Gateway rules: summing, saturation, NaN guard, deadline safe stop and resumption.
#include <neuroservo/gateway/config.hpp>
#include <neuroservo/gateway/gateway.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace neuroservo::gateway;
using namespace std::chrono_literals;

namespace {

GatewayParams two_inputs(bool cerebellum_required) {
  GatewayParams p;
  p.tau_max = 100.0;
  p.axis_max = Drive::Constant(80.0);
  p.deadline_s = 0.1;
  p.inputs = {{"pfc", "pfc/torque", true}, {"cerebellum", "cerebellum/torque", cerebellum_required}};
  return p;
}

Drive unit(int i, double v) {
  Drive d = Drive::Zero();
  d[i] = v;
  return d;
}

}  // namespace

TEST(Gateway, SumsBothRequiredInputsOfTheSameStep) {
  Gateway gw(two_inputs(true));
  const auto t = Clock::now();
  EXPECT_FALSE(gw.on_input(0, 7, unit(0, 10.0), t));  // waits for the cerebellum
  auto out = gw.on_input(1, 7, unit(0, 5.0) + unit(3, -4.0), t);
  ASSERT_TRUE(out);
  EXPECT_EQ(out->step, 7u);
  EXPECT_EQ(out->mode, Mode::Drive);
  EXPECT_DOUBLE_EQ(out->tau[0], 15.0);
  EXPECT_DOUBLE_EQ(out->tau[3], -4.0);
  EXPECT_FALSE(out->saturated);
}

TEST(Gateway, DoesNotMixSteps) {
  Gateway gw(two_inputs(true));
  const auto t = Clock::now();
  EXPECT_FALSE(gw.on_input(0, 1, unit(0, 10.0), t));
  EXPECT_FALSE(gw.on_input(1, 2, unit(0, 1.0), t));   // other step
  auto out = gw.on_input(1, 1, unit(0, 2.0), t);
  ASSERT_TRUE(out);
  EXPECT_DOUBLE_EQ(out->tau[0], 12.0);
  // A required input re-delivering the commanded step gets the same command again (lost
  // command, the rig re-published the step); the optional input's re-delivery does not.
  auto again = gw.on_input(0, 1, unit(0, 99.0), t);
  ASSERT_TRUE(again);
  EXPECT_DOUBLE_EQ(again->tau[0], 12.0);
  auto out2 = gw.on_input(0, 2, unit(0, 3.0), t);
  ASSERT_TRUE(out2);
  EXPECT_DOUBLE_EQ(out2->tau[0], 4.0);
  EXPECT_FALSE(gw.on_input(0, 1, unit(0, 1.0), t));  // older than the last command: ignored
}

TEST(Gateway, OptionalInputIsAddedWhenPresentButDoesNotPace) {
  Gateway gw(two_inputs(false));
  const auto t = Clock::now();
  EXPECT_FALSE(gw.on_input(1, 3, unit(1, 2.0), t));  // optional first: no command yet
  auto out = gw.on_input(0, 3, unit(1, 1.0), t);
  ASSERT_TRUE(out);
  EXPECT_DOUBLE_EQ(out->tau[1], 3.0);
  auto alone = gw.on_input(0, 4, unit(1, 1.0), t);  // optional absent: required alone suffices
  ASSERT_TRUE(alone);
  EXPECT_DOUBLE_EQ(alone->tau[1], 1.0);
}

TEST(Gateway, ClampsAxesThenSaturatesTheNorm) {
  Gateway gw(two_inputs(false));
  const auto t = Clock::now();
  // One axis over its limit: clamped to 80.
  auto a = gw.on_input(0, 1, unit(2, 500.0), t);
  ASSERT_TRUE(a);
  EXPECT_DOUBLE_EQ(a->tau[2], 80.0);
  EXPECT_TRUE(a->saturated);
  // Two axes at 70 each: |tau| = 99 < 100, unchanged. Three: norm 121 -> scaled to 100.
  auto b = gw.on_input(0, 2, unit(0, 70.0) + unit(1, 70.0), t);
  EXPECT_FALSE(b->saturated);
  auto c = gw.on_input(0, 3, unit(0, 70.0) + unit(1, 70.0) + unit(4, -70.0), t);
  ASSERT_TRUE(c);
  EXPECT_TRUE(c->saturated);
  EXPECT_NEAR(c->tau.norm(), 100.0, 1e-9);
  EXPECT_LT(c->tau[4], 0.0);  // direction kept
  EXPECT_NEAR(c->tau[0] / c->tau[1], 1.0, 1e-12);
}

TEST(Gateway, NeverForwardsNonFiniteDrives) {
  Gateway gw(two_inputs(false));
  const auto t = Clock::now();
  for (double bad : {std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity(),
                     -std::numeric_limits<double>::infinity()}) {
    static std::uint64_t step = 10;
    auto out = gw.on_input(0, ++step, unit(5, bad), t);
    ASSERT_TRUE(out);
    EXPECT_EQ(out->mode, Mode::SafeStop);
    EXPECT_TRUE(out->tau.isZero());
    EXPECT_NE(out->reason.find("non-finite"), std::string::npos);
  }
  // NaN in an optional input poisons the step as well.
  EXPECT_FALSE(gw.on_input(1, 20, unit(0, std::nan("")), t));
  auto out = gw.on_input(0, 20, unit(0, 1.0), t);
  ASSERT_TRUE(out);
  EXPECT_EQ(out->mode, Mode::SafeStop);
  EXPECT_EQ(gw.rejected_inputs(), 4u);
}

TEST(Gateway, SafeStopWhenARequiredInputMissesItsDeadlineAndResumes) {
  Gateway gw(two_inputs(false));
  const auto t0 = Clock::now();
  EXPECT_FALSE(gw.poll(t0 + 10s));  // not armed before the first drive
  ASSERT_TRUE(gw.on_input(0, 1, unit(0, 50.0), t0));
  EXPECT_FALSE(gw.poll(t0 + 50ms));  // within the deadline
  auto stop = gw.poll(t0 + 101ms);
  ASSERT_TRUE(stop);
  EXPECT_EQ(stop->mode, Mode::SafeStop);
  EXPECT_TRUE(stop->tau.isZero());
  EXPECT_EQ(stop->step, 2u);
  EXPECT_NE(stop->reason.find("pfc"), std::string::npos);
  EXPECT_NE(stop->reason.find("deadline"), std::string::npos);
  EXPECT_TRUE(gw.stopped());
  EXPECT_FALSE(gw.poll(t0 + 150ms));  // repeated only once a deadline later
  EXPECT_TRUE(gw.poll(t0 + 202ms));
  // The input returns: drive resumes.
  auto back = gw.on_input(0, 2, unit(0, 5.0), t0 + 250ms);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->mode, Mode::Drive);
  EXPECT_FALSE(gw.stopped());
  EXPECT_FALSE(gw.poll(t0 + 300ms));
}

TEST(Gateway, SilentOptionalInputDoesNotStop) {
  Gateway gw(two_inputs(false));
  const auto t0 = Clock::now();
  ASSERT_TRUE(gw.on_input(0, 1, unit(0, 1.0), t0));
  ASSERT_TRUE(gw.on_input(0, 2, unit(0, 1.0), t0 + 90ms));
  EXPECT_FALSE(gw.poll(t0 + 150ms));  // cerebellum silent all along: fine, it is optional
}

TEST(GatewayParams, RejectsBadValuesNamingThem) {
  auto expect_msg = [](GatewayParams p, const std::string& needle) {
    try {
      Gateway gw(p);
      ADD_FAILURE() << "accepted bad params (" << needle << ")";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  auto p = two_inputs(true);
  p.tau_max = 0.0;
  expect_msg(p, "tau_max");
  p = two_inputs(true);
  p.axis_max[7] = -1.0;
  expect_msg(p, "axis_max[7]");
  p = two_inputs(true);
  p.deadline_s = std::nan("");
  expect_msg(p, "deadline_s");
  p = two_inputs(true);
  p.inputs[0].required = false;
  p.inputs[1].required = false;
  expect_msg(p, "required");
}

TEST(Gateway, WaitsForTheTaskBeforeItDrives) {
  // A gateway service takes τ_max from task/goal: before the task, every step is a safe stop,
  // never a drive bounded by a τ_max of its own; after it, the task's τ_max bounds the drive.
  GatewayParams p = two_inputs(true);
  p.task_from_goal = true;
  Gateway gw(p);
  const auto t = Clock::now();
  gw.on_input(0, 0, unit(0, 50.0), t);
  auto out = gw.on_input(1, 0, unit(1, 50.0), t);
  ASSERT_TRUE(out);
  EXPECT_EQ(out->mode, Mode::SafeStop);
  EXPECT_EQ(out->tau.norm(), 0.0);
  EXPECT_NE(out->reason.find("no task/goal yet"), std::string::npos) << out->reason;
  neuroservo::task::TaskParams task;
  task.tau_max = 30.0;
  gw.set_task(task);
  gw.on_input(0, 1, unit(0, 50.0), t);
  out = gw.on_input(1, 1, unit(1, 50.0), t);
  ASSERT_TRUE(out);
  EXPECT_EQ(out->mode, Mode::Drive);
  EXPECT_NEAR(out->tau.norm(), 30.0, 1e-9);  // the task's bound, not the params' 100
  task.tau_max = -1;
  EXPECT_THROW(gw.set_task(task), std::invalid_argument);
}

TEST(Gateway, BoundClampsEachAxisThenTheNorm) {
  const Bounded b = bound(unit(0, 500.0) + unit(1, 30.0), Drive::Constant(80.0), 50.0);
  EXPECT_TRUE(b.saturated);
  // clamp: (80, 30) → saturate to 50 along that direction
  EXPECT_NEAR(b.tau.norm(), 50.0, 1e-9);
  EXPECT_NEAR(b.tau[0] / b.tau[1], 80.0 / 30.0, 1e-9);
}

TEST(GatewayConfig, TauMaxIsTheTasksAndRefusedInTheGatewayFile) {
  auto cfg = neuroservo::io::ConfigReader::from_string("tau_max: 2000\n", "gateway.yaml");
  try {
    load_params(cfg);
    FAIL() << "tau_max accepted";
  } catch (const neuroservo::io::ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("gateway.yaml"), std::string::npos) << m;
    EXPECT_NE(m.find("'tau_max'"), std::string::npos) << m;
    EXPECT_NE(m.find("task.tau_max"), std::string::npos) << m;
  }
  auto ok = neuroservo::io::ConfigReader::from_string("deadline_s: 1\n", "gateway.yaml");
  EXPECT_TRUE(load_params(ok).task_from_goal);
}
