#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "neuroservo/sim/rig.hpp"

using namespace neuroservo::sim;
using Eigen::Vector2d;
using Eigen::Vector3d;

TEST(SimDynamics, StepResponseLagsThenRamps) {
  RigConfig cfg;
  const double tau_m = cfg.axes.translation_time_constant_s;
  Rig rig(cfg);
  const double q0 = rig.pose(0).position_um.x();
  Drive u = Drive::Zero();
  u[drive_index(0, 0)] = 1000.0;  // µm/s on a's x axis
  const double dt = 0.001;
  for (int i = 0; i < 10; ++i) rig.step(u, dt);
  const double t1 = 0.01;
  const double q1 = rig.pose(0).position_um.x() - q0;
  // Lag: well behind the commanded ramp, and exactly the first-order-lag solution.
  EXPECT_LT(q1, 0.2 * 1000.0 * t1);
  EXPECT_NEAR(q1, 1000.0 * (t1 - tau_m * (1 - std::exp(-t1 / tau_m))), 1e-9);
  for (int i = 0; i < 990; ++i) rig.step(u, dt);
  // Ramp: after many time constants the rate equals the command, the offset is u·τ_m.
  EXPECT_NEAR(rig.axes()[drive_index(0, 0)].v, 1000.0, 1e-3);
  EXPECT_NEAR(rig.pose(0).position_um.x() - q0, 1000.0 * (1.0 - tau_m), 1e-3);
  // Other axes untouched.
  EXPECT_EQ(rig.pose(1).position_um, cfg.objects[1].initial.position_um);
  EXPECT_NEAR(rig.time_s(), 1.0, 1e-9);
  EXPECT_EQ(rig.step_count(), 1000u);
}

TEST(SimDynamics, ZeroOrderHoldIsExactUnderSubdivision) {
  Drive u;
  u << 100, -50, 20, -10, 30, 5, 0.1, -0.05, 0.02, 0.03;
  Rig one, two;
  one.step(u, 0.02);
  two.step(u, 0.01);
  two.step(u, 0.01);
  for (int i = 0; i < 10; ++i) {
    EXPECT_NEAR(one.axes()[i].q, two.axes()[i].q, 1e-9) << i;
    EXPECT_NEAR(one.axes()[i].v, two.axes()[i].v, 1e-9) << i;
  }
}

TEST(SimDynamics, NonFiniteDriveRejectedAndStateKept) {
  Rig rig;
  const auto before = rig.axes();
  Drive u = Drive::Zero();
  u[3] = std::nan("");
  try {
    rig.step(u, 0.01);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("tau[3] (b translation x) must be finite"),
              std::string::npos)
        << e.what();
  }
  u[3] = 0;
  u[9] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(rig.step(u, 0.01), std::invalid_argument);
  EXPECT_THROW(rig.step(Drive::Zero(), -0.01), std::invalid_argument);
  EXPECT_THROW(rig.step(Drive::Zero(), std::nan("")), std::invalid_argument);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(rig.axes()[i].q, before[i].q);
  EXPECT_EQ(rig.step_count(), 0u);
}

TEST(SimRig, TravelLimitsAreHardStops) {
  RigConfig cfg;
  cfg.axes.translation_max_um.z() = 100.0;
  Rig rig(cfg);
  Drive u = Drive::Zero();
  u[drive_index(1, 2)] = 5000.0;
  for (int i = 0; i < 100; ++i) rig.step(u, 0.01);
  EXPECT_DOUBLE_EQ(rig.pose(1).position_um.z(), 100.0);
  EXPECT_EQ(rig.axes()[drive_index(1, 2)].v, 0.0);
  Pose p = rig.pose(0);
  p.position_um.z() = 101.0;
  try {
    rig.set_pose(0, p);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("a translation z must be in"), std::string::npos)
        << e.what();
  }
}

TEST(SimRig, StateXIsProjectedFeatures) {
  Rig rig;
  const StateX x = rig.state_x();
  for (int o = 0; o < 2; ++o) {
    const Pose p = rig.pose(o);
    for (int c = 0; c < 2; ++c) {
      const Vector2d uv = rig.camera(c).project(p.position_um);
      EXPECT_NEAR(x[4 * o + 2 * c], uv.x(), 1e-12);
      EXPECT_NEAR(x[4 * o + 2 * c + 1], uv.y(), 1e-12);
      EXPECT_NEAR(x[8 + 2 * o + c], *rig.camera(c).alpha(p.direction()), 1e-12);
    }
  }
  // Default poses: a on the left of both images, b on the right, tips facing each other.
  EXPECT_LT(x[0], x[4]);
  EXPECT_LT(x[2], x[6]);
  EXPECT_NEAR(std::abs(x[8]), std::numbers::pi, 1e-9);  // a's axis points left in camera 1
  EXPECT_NEAR(x[10], 0.0, 1e-9);                        // b's points right
}

TEST(SimRig, TruthJacobiansMatchFiniteDifferences) {
  Rig rig;
  Pose pa = rig.pose(0);
  pa.yaw_rad = -2.2;
  pa.pitch_rad = 0.3;
  rig.set_pose(0, pa);
  const Truth t = rig.truth();
  EXPECT_TRUE((t.J_u.topRows<2>() - rig.camera(0).jacobian()).isZero(0));
  EXPECT_TRUE((t.J_u.bottomRows<2>() - rig.camera(1).jacobian()).isZero(0));
  // Translating a moves u_a by ᶜᵘJ_w δ and leaves α.
  Rig moved = rig;
  Pose q = pa;
  const Vector3d delta(30, -20, 10);
  q.position_um += delta;
  moved.set_pose(0, q);
  const StateX dx = moved.state_x() - t.x;
  EXPECT_NEAR((dx.head<4>() - t.J_u * delta).norm(), 0.0, 1e-9);
  EXPECT_NEAR(dx.tail<4>().norm(), 0.0, 1e-12);
  // ᶜᵅJ_w by central differences in yaw and pitch.
  const double h = 1e-6;
  for (int j = 0; j < 2; ++j) {
    Pose plus = pa, minus = pa;
    (j == 0 ? plus.yaw_rad : plus.pitch_rad) += h;
    (j == 0 ? minus.yaw_rad : minus.pitch_rad) -= h;
    Rig rp = rig, rm = rig;
    rp.set_pose(0, plus);
    rm.set_pose(0, minus);
    const StateX xp = rp.state_x(), xm = rm.state_x();
    for (int c = 0; c < 2; ++c) {
      EXPECT_NEAR(t.J_alpha[0](c, j), (xp[8 + c] - xm[8 + c]) / (2 * h), 1e-6) << c << j;
    }
    // Eucentric: rotation leaves the end-face features in place.
    EXPECT_NEAR((xp.head<8>() - t.x.head<8>()).norm(), 0.0, 1e-9);
  }
  EXPECT_NEAR(t.radius_px(0, 0), 492.5 * 0.7 / 3.45, 1e-9);
  EXPECT_TRUE(t.alpha_defined[0][0] && t.alpha_defined[0][1]);
}

TEST(SimRig, AlphaAlongViewAxisIsFlagged) {
  Rig rig;
  Pose p = rig.pose(0);
  p.yaw_rad = std::numbers::pi / 2;  // d = +y: camera 1's view axis
  p.pitch_rad = 0.0;
  rig.set_pose(0, p);
  const Truth t = rig.truth();
  EXPECT_FALSE(t.alpha_defined[0][0]);
  EXPECT_TRUE(std::isnan(t.x[8]));
  EXPECT_TRUE(t.alpha_defined[0][1]);
  EXPECT_TRUE(std::isfinite(t.x[9]));
  EXPECT_TRUE(t.J_alpha[0].row(0).isZero(0));
}

TEST(SimRig, ClosestDistanceHookFillsTruth) {
  Rig rig;
  EXPECT_FALSE(rig.truth().closest.has_value());
  int calls = 0;
  rig.set_closest_distance([&](const neuroservo::geometry::Cylinder& a,
                               const neuroservo::geometry::Cylinder& b) {
    ++calls;
    ClosestDistance cd;
    cd.pa = a.p;
    cd.pb = b.p;
    cd.s = b.p - a.p;
    cd.r = cd.s.norm();
    return std::optional<ClosestDistance>(cd);
  });
  const Truth t = rig.truth();
  ASSERT_TRUE(t.closest.has_value());
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(t.closest->pa, rig.pose(0).position_um);
  EXPECT_EQ(t.cylinder[1].length, 6000.0);
  EXPECT_NEAR(t.cylinder[0].d.norm(), 1.0, 1e-12);
}

TEST(SimRig, RejectsBadConfigAndIndices) {
  RigConfig cfg;
  cfg.objects[1].initial.pitch_rad = 1.5;
  EXPECT_THROW(Rig{cfg}, std::invalid_argument);
  Rig rig;
  EXPECT_THROW(rig.camera(2), std::out_of_range);
  EXPECT_THROW(rig.pose(-1), std::out_of_range);
}

TEST(SimRig, ResetStartsANewEpisode) {
  Rig rig;
  rig.step(Drive::Constant(10.0), 0.1);
  Pose a = rig.config().objects[0].initial, b = rig.config().objects[1].initial;
  a.position_um.z() = 500.0;
  rig.reset({a, b});
  EXPECT_EQ(rig.step_count(), 0u);
  EXPECT_EQ(rig.time_s(), 0.0);
  EXPECT_EQ(rig.pose(0).position_um.z(), 500.0);
  for (const auto& ax : rig.axes()) EXPECT_EQ(ax.v, 0.0);
  b.pitch_rad = 2.0;  // out of travel: nothing changes
  EXPECT_THROW(rig.reset({a, b}), std::invalid_argument);
  EXPECT_EQ(rig.pose(0).position_um.z(), 500.0);
  rig.reset();
  EXPECT_EQ(rig.pose(0).position_um, rig.config().objects[0].initial.position_um);
}

TEST(SimRig, DriveMovesFeaturesWithTheExpectedSigns) {
  // +x: right in camera 1, no motion in camera 2; +y: right in camera 2 only; +z: up (v falls)
  // in both. Checked for a and b through τ.
  for (int o = 0; o < 2; ++o) {
    for (int axis = 0; axis < 3; ++axis) {
      Rig rig;
      const StateX x0 = rig.state_x();
      Drive u = Drive::Zero();
      u[drive_index(o, axis)] = 1000.0;
      for (int i = 0; i < 10; ++i) rig.step(u, 0.01);
      const StateX dx = rig.state_x() - x0;
      const double du1 = dx[4 * o], dv1 = dx[4 * o + 1], du2 = dx[4 * o + 2], dv2 = dx[4 * o + 3];
      const int other = 4 * (1 - o);
      EXPECT_NEAR(dx.segment<4>(other).norm(), 0.0, 1e-12);  // the other object stays
      EXPECT_NEAR(dx.tail<4>().norm(), 0.0, 1e-12);          // translations keep α
      if (axis == 0) {
        EXPECT_GT(du1, 1.0);
        EXPECT_NEAR(du2, 0.0, 1e-9);
      } else if (axis == 1) {
        EXPECT_NEAR(du1, 0.0, 1e-9);
        EXPECT_GT(du2, 1.0);
      } else {
        EXPECT_LT(dv1, -1.0);
        EXPECT_LT(dv2, -1.0);
      }
      if (axis < 2) {
        EXPECT_NEAR(dv1, 0.0, 1e-9);
        EXPECT_NEAR(dv2, 0.0, 1e-9);
      }
    }
  }
}
