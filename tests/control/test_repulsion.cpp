#include <gtest/gtest.h>

#include <stdexcept>

#include "helpers.hpp"
#include "neuroservo/control/baseline.hpp"
#include "neuroservo/control/repulsion.hpp"

using namespace neuroservo::control;
using neuroservo::control::test::r_after;
using neuroservo::control::test::Random;

namespace {
constexpr double kH = 1e-4;  // a small time to apply the drive [s]

RepulsionParams random_params(Random& rnd) {
  RepulsionParams p;
  p.K_rs = rnd.spd(0.5, 2.0);
  p.K_rd = rnd.spd(0.0, 0.5);
  p.R_m = rnd.mount();
  p.s_T = rnd.uniform(100.0, 600.0);
  p.epsilon = rnd.uniform(0.5, 3.0) * p.s_T;
  p.dt = rnd.uniform(0.001, 0.1);
  return p;
}
}  // namespace

TEST(Repulsion, DriveLayoutIsMinusPlusZero) {
  RepulsionController c;
  const Eigen::VectorXd tau = c.step(Eigen::Vector3d(0, 0, 100));
  ASSERT_EQ(tau.size(), kDriveSize);
  EXPECT_TRUE(tau.segment<3>(0).isApprox(-tau.segment<3>(3)));
  EXPECT_TRUE(tau.tail<4>().isZero());
  EXPECT_GT(tau(5), 0.0);  // b pushed along +s (= +z here)
  EXPECT_LT(tau(2), 0.0);  // a along −s
}

// Entering the region, resting inside, or approaching: the spring-damper must push apart.
TEST(Repulsion, EveryStepIncreasesDistanceForRandomGeometries) {
  Random rnd(11);
  for (int trial = 0; trial < 500; ++trial) {
    const RepulsionParams p = random_params(rnd);
    RepulsionController c(p);
    const Eigen::Vector3d p_a = rnd.vec(2000.0);
    const Eigen::Vector3d d = rnd.unit();
    const double r = rnd.uniform(1.0, p.s_T);
    // History: fresh (entering), or a previous step further out along d (approaching), or at
    // the same spot (resting).
    const int history = trial % 3;
    if (history == 1) c.step(std::min(p.s_T, r + rnd.uniform(0.0, 50.0)), d);
    if (history == 2) c.step(r, d);
    const Eigen::Vector3d p_b = p_a + r * d;
    const Eigen::VectorXd tau = c.step(p_b - p_a);
    EXPECT_GT(r_after(p_a, p_b, tau, p.R_m, kH), r) << "trial " << trial << " history " << history;
  }
}

// A fast exit near s_T: the literal eq. 13 damper pulls the pair back together; never_attract
// (default) removes that radial part, so r does not fall, whatever the history.
TEST(Repulsion, NeverPullsTogetherEvenWhileBrakingAnExit) {
  Random rnd(14);
  int literal_pulls = 0;
  for (int trial = 0; trial < 300; ++trial) {
    RepulsionParams p = random_params(rnd);
    p.K_rd = rnd.spd(0.2, 0.5);
    const Eigen::Vector3d p_a = rnd.vec(2000.0), d = rnd.unit();
    const double r = p.s_T * rnd.uniform(0.9, 1.0);
    const Eigen::Vector3d d_prev = (d + 0.2 * rnd.unit()).normalized();
    const double r_prev = r * rnd.uniform(0.0, 0.5);  // was much closer: receding fast
    const Eigen::Vector3d p_b = p_a + r * d;
    RepulsionController guarded(p);
    guarded.step(r_prev, d_prev);
    const Eigen::VectorXd tau = guarded.step(p_b - p_a);
    EXPECT_GE(r_after(p_a, p_b, tau, p.R_m, kH), r - 1e-9) << trial;
    p.never_attract = false;
    RepulsionController literal(p);
    literal.step(r_prev, d_prev);
    if (r_after(p_a, p_b, literal.step(p_b - p_a), p.R_m, kH) < r) ++literal_pulls;
  }
  EXPECT_GT(literal_pulls, 0);  // the guard is not vacuous
}

TEST(Repulsion, CollisionDetachmentAtZeroDistancePushesAlongLastDirection) {
  Random rnd(12);
  for (int trial = 0; trial < 200; ++trial) {
    const RepulsionParams p = random_params(rnd);
    RepulsionController c(p);
    const Eigen::Vector3d d = rnd.unit();
    if (trial % 2 == 0) c.step(rnd.uniform(1.0, p.s_T), d);  // was inside, now in contact
    else c.step(p.s_T * 1.5, d);                               // jumped from outside to contact
    const Eigen::Vector3d p_a = rnd.vec(1000.0);
    const Eigen::VectorXd tau = c.step(0.0, Eigen::Vector3d::Zero());
    // Separation must start along +d: b − a moves along d.
    const Eigen::Vector3d rel = p.R_m * (tau.segment<3>(3) - tau.segment<3>(0));
    EXPECT_GT(rel.dot(d), 0.0) << trial;
    EXPECT_GT(r_after(p_a, p_a, tau, p.R_m, kH), 0.0);
    // Staying in contact keeps pushing (ε target, no damper kick since s̃ stays 0).
    const Eigen::VectorXd tau2 = c.step(0.0, Eigen::Vector3d::Zero());
    EXPECT_GT((p.R_m * (tau2.segment<3>(3) - tau2.segment<3>(0))).dot(d), 0.0);
  }
}

TEST(Repulsion, ContactWithoutHistoryUsesFallbackDirection) {
  RepulsionParams p;
  p.fallback_direction = Eigen::Vector3d(0, 2, 0);
  RepulsionController c(p);
  const Eigen::VectorXd tau = c.step(Eigen::Vector3d::Zero());
  EXPECT_GT(tau(4), 0.0);
  EXPECT_NEAR(tau(3), 0.0, 1e-12);
}

TEST(Repulsion, ZeroOutsideRegionAndForgetsState) {
  RepulsionController c;
  c.step(Eigen::Vector3d(0, 0, 200));
  EXPECT_TRUE(c.state().inside);
  const Eigen::VectorXd tau = c.step(Eigen::Vector3d(0, 0, 400.001));
  EXPECT_TRUE(tau.isZero(0.0));
  EXPECT_FALSE(c.state().inside);
  EXPECT_TRUE(c.state().s_tilde_prev.isZero(0.0));
  // On the boundary r = s_T it acts (r ≤ s_T), with zero spring and no damper kick on entry.
  const Eigen::VectorXd at = c.step(Eigen::Vector3d(0, 0, 400.0));
  EXPECT_TRUE(at.isZero(1e-9));
  EXPECT_TRUE(c.state().inside);
}

TEST(Repulsion, EquationThirteenValues) {
  RepulsionParams p;
  p.K_rs = Eigen::Matrix3d::Identity() * 2.0;
  p.K_rd = Eigen::Matrix3d::Identity() * 0.5;
  p.dt = 0.1;
  RepulsionController c(p);
  c.step(Eigen::Vector3d(300, 0, 0));
  c.step(Eigen::Vector3d(250, 0, 0));  // s̃ went 300 → 250: ṡ̃ = −500 µm/s
  EXPECT_NEAR(c.last_tau_tilde()(0), 2.0 * 150.0 + 0.5 * 500.0, 1e-9);
  EXPECT_NEAR(c.state().s_tilde_prev(0), 250.0, 1e-12);
}

TEST(Repulsion, RejectsBadParamsNamingThem) {
  auto expect_msg = [](RepulsionParams p, const std::string& name) {
    try {
      RepulsionController c(p);
      FAIL() << "accepted bad " << name;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  RepulsionParams p;
  p.K_rs = -Eigen::Matrix3d::Identity();
  expect_msg(p, "K_rs");
  p = {};
  p.K_rd = -Eigen::Matrix3d::Identity();
  expect_msg(p, "K_rd");
  p = {};
  p.R_m = Eigen::Matrix3d::Zero();
  expect_msg(p, "R_m");
  p = {};
  p.s_T = 0.0;
  expect_msg(p, "s_T");
  p = {};
  p.epsilon = -1.0;
  expect_msg(p, "epsilon");
  p = {};
  p.dt = 0.0;
  expect_msg(p, "dt");
  RepulsionController c;
  EXPECT_THROW(c.step(-1.0, Eigen::Vector3d::UnitX()), std::invalid_argument);
  EXPECT_THROW(c.step(10.0, Eigen::Vector3d(1, 1, 0)), std::invalid_argument);
}

TEST(Baseline, IncreasesDistanceForRandomGeometriesAndIsGated) {
  Random rnd(13);
  for (int trial = 0; trial < 300; ++trial) {
    BaselineParams p;
    p.k_s = rnd.uniform(0.5, 10.0);
    p.k_d = rnd.uniform(0.0, 1.0);
    p.R_m = rnd.mount();
    p.s_T = rnd.uniform(100.0, 600.0);
    BaselineSpringDamper c(p);
    const Eigen::Vector3d p_a = rnd.vec(2000.0), d = rnd.unit();
    const double r = rnd.uniform(0.0, p.s_T);
    if (trial % 2) c.step(std::min(p.s_T, r + rnd.uniform(0.0, 50.0)) * d);  // approaching
    const Eigen::Vector3d p_b = p_a + r * d;
    const Eigen::VectorXd tau = c.step(p_b - p_a);
    if (r > 0.0) {
      EXPECT_GT(r_after(p_a, p_b, tau, p.R_m, kH), r) << trial;
    }
    EXPECT_TRUE(c.step((p.s_T + 1.0) * d).isZero(0.0));  // outside: nothing
  }
}

TEST(Baseline, ContactKeepsPushingAlongLastNormal) {
  BaselineSpringDamper c;
  c.step(Eigen::Vector3d(0, 100, 0));
  const Eigen::VectorXd tau = c.step(Eigen::Vector3d::Zero());
  EXPECT_GT(tau(4), 0.0);
  EXPECT_LT(tau(1), 0.0);
}

TEST(Baseline, RejectsBadParams) {
  BaselineParams p;
  p.k_s = 0.0;
  EXPECT_THROW(BaselineSpringDamper{p}, std::invalid_argument);
  p = {};
  p.k_d = -0.1;
  EXPECT_THROW(BaselineSpringDamper{p}, std::invalid_argument);
}
