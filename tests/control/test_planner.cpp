#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "helpers.hpp"
#include "neuroservo/control/attraction.hpp"
#include "neuroservo/control/predictive.hpp"

using namespace neuroservo::control;
using neuroservo::control::test::r_after;
using neuroservo::control::test::Random;

namespace {
ImageJacobians random_jacobians(Random& rnd) {
  ImageJacobians J;
  // Two orthogonal horizontal cameras at magnification ~2 (3.45 µm pixels): each sees z and
  // one horizontal axis, plus a small random misalignment.
  const double m = 2.0 / 3.45;
  J.Ju << m, 0, 0,  //
      0, 0, -m,     //
      0, m, 0,      //
      0, 0, -m;
  for (int i = 0; i < 12; ++i) J.Ju(i) += rnd.uniform(-0.05, 0.05) * m;
  J.Jalpha << 1.0, rnd.uniform(-0.1, 0.1), rnd.uniform(-0.1, 0.1), 1.0;
  return J;
}
}  // namespace

TEST(Confidence, OneAtSigmaZeroFallsWithSigma) {
  const double s0 = 13.6;
  EXPECT_NEAR(prediction_confidence(s0, s0), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(prediction_confidence(0.0, s0), 1.0);
  EXPECT_DOUBLE_EQ(prediction_confidence(0.5 * s0, s0), 1.0);  // capped at 1
  double prev = 1.0;
  for (double k = 1.1; k < 50.0; k *= 1.3) {
    const double g = prediction_confidence(k * s0, s0);
    EXPECT_LT(g, prev) << k;
    EXPECT_GT(g, 0.0);
    prev = g;
  }
  // 2σ₀: P(|N(0,2σ₀)| ≤ σ₀)/P(|N(0,σ₀)| ≤ σ₀) = erf(1/(2√2))/erf(1/√2)
  EXPECT_NEAR(prediction_confidence(2 * s0, s0), std::erf(0.5 * M_SQRT1_2) / std::erf(M_SQRT1_2),
              1e-12);
  EXPECT_DOUBLE_EQ(prediction_confidence(std::numeric_limits<double>::infinity(), s0), 0.0);
  EXPECT_THROW(prediction_confidence(-1.0, s0), std::invalid_argument);
  EXPECT_THROW(prediction_confidence(1.0, 0.0), std::invalid_argument);
}

TEST(Predictive, ZeroWhenNoPredictedIntrusion) {
  PredictiveRepulsion p;
  std::vector<PredictedDistance> preds;
  EXPECT_TRUE(p.drive(preds).isZero(0.0));
  for (double r : {400.001, 500.0, 9000.0}) {
    preds.push_back({r, Eigen::Vector3d::UnitX(), 1.0});
  }
  EXPECT_TRUE(p.drive(preds).isZero(0.0));
  preds.push_back({399.0, Eigen::Vector3d::UnitX(), 1.0});
  EXPECT_FALSE(p.drive(preds).isZero(0.0));
}

TEST(Predictive, IncreasesDistanceForRandomGeometries) {
  Random rnd(21);
  for (int trial = 0; trial < 300; ++trial) {
    PredictiveParams pp;
    pp.K_ar = rnd.spd(0.2, 1.5);
    pp.R_m = rnd.mount();
    pp.s_T = rnd.uniform(100.0, 600.0);
    PredictiveRepulsion pr(pp);
    const Eigen::Vector3d p_a = rnd.vec(2000.0), d = rnd.unit();
    const double r = rnd.uniform(pp.s_T, 3.0 * pp.s_T);  // now still outside, approaching
    std::vector<PredictedDistance> preds;
    for (int j = 1; j <= 3; ++j) {
      // The predicted direction wanders a little around the current one.
      const Eigen::Vector3d dj = (d + 0.1 * rnd.unit()).normalized();
      preds.push_back({std::max(0.0, r - j * rnd.uniform(0.0, 0.6) * pp.s_T), dj,
                       rnd.uniform(0.0, 50.0)});
    }
    const Eigen::Vector3d p_b = p_a + r * d;
    const Eigen::VectorXd tau = pr.drive(preds);
    const bool any = std::any_of(preds.begin(), preds.end(),
                                 [&](const PredictedDistance& q) { return q.r <= pp.s_T; });
    if (!any) {
      EXPECT_TRUE(tau.isZero(0.0));
      continue;
    }
    EXPECT_GT(r_after(p_a, p_b, tau, pp.R_m, 1e-4), r) << trial;
    EXPECT_TRUE(tau.tail<4>().isZero(0.0));
  }
}

TEST(Predictive, ConfidenceWeightsEachStep) {
  PredictiveParams pp;  // K_ar = I, R_m = I, s_T = 400, σ₀ = 13.6
  PredictiveRepulsion pr(pp);
  const Eigen::Vector3d t1 = pr.tau_tilde({{300.0, Eigen::Vector3d::UnitZ(), 0.0}});
  EXPECT_TRUE(t1.isApprox(Eigen::Vector3d(0, 0, 100)));
  const double g = prediction_confidence(40.0, 13.6);
  const Eigen::Vector3d t2 = pr.tau_tilde({{300.0, Eigen::Vector3d::UnitZ(), 40.0},
                                           {200.0, Eigen::Vector3d::UnitX(), 13.6}});
  EXPECT_TRUE(t2.isApprox(Eigen::Vector3d(200, 0, 100 * g)));
  EXPECT_THROW(pr.tau_tilde({{300.0, Eigen::Vector3d(1, 1, 0), 0.0}}), std::invalid_argument);
  EXPECT_THROW(pr.tau_tilde({{-1.0, Eigen::Vector3d::UnitX(), 0.0}}), std::invalid_argument);
}

TEST(Predictive, FromSphericalUsesEquationTwelve) {
  const auto p = PredictedDistance::from_spherical(100.0, M_PI / 2, M_PI / 2, 1.0);
  EXPECT_TRUE(p.direction.isApprox(Eigen::Vector3d::UnitY()));
  const auto q = PredictedDistance::from_vector(Eigen::Vector3d(0, 0, -5), 2.0);
  EXPECT_DOUBLE_EQ(q.r, 5.0);
  EXPECT_TRUE(q.direction.isApprox(-Eigen::Vector3d::UnitZ()));
}

TEST(Jacobian, StackedPseudoInverseHasDriveByStateShapeAndInvertsOnRange) {
  Random rnd(22);
  const ImageJacobians J = random_jacobians(rnd);
  const Eigen::MatrixXd P = stacked_pseudo_inverse(J);
  ASSERT_EQ(P.rows(), kDriveSize);
  ASSERT_EQ(P.cols(), kStateSize);
  EXPECT_TRUE((P * stacked_jacobian(J)).isApprox(Eigen::MatrixXd::Identity(10, 10), 1e-9));
  ImageJacobians bad = J;
  bad.Ju.col(2).setZero();
  try {
    stacked_pseudo_inverse(bad);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("Ju"), std::string::npos);
  }
}

// Linear plant x = x0 + ᶜJ_w q with integrating stages (q += τ Δt): every step from rest moves
// x towards x_d, and the loop converges.
TEST(Attraction, DecreasesErrorOnLinearPlant) {
  Random rnd(23);
  for (int trial = 0; trial < 50; ++trial) {
    AttractionParams ap;
    ap.jacobians = random_jacobians(rnd);
    ap.K_ai = AttractionParams::block_diagonal({2.0, 3.0, 1.5, 2.5});
    ap.K_ap = AttractionParams::block_diagonal({1.0, 1.0, 0.5, 0.5});
    AttractionPlanner planner(ap);
    const Eigen::MatrixXd F = stacked_jacobian(ap.jacobians);
    Eigen::VectorXd x0 = Eigen::VectorXd::Zero(kStateSize);
    x0.head(8) = Eigen::VectorXd::Random(8) * 1000.0;
    Eigen::VectorXd q = Eigen::VectorXd::Zero(kDriveSize);
    Eigen::VectorXd q_d(kDriveSize);
    q_d << rnd.vec(500.0), rnd.vec(500.0), rnd.uniform(-0.3, 0.3), rnd.uniform(-0.3, 0.3),
        rnd.uniform(-0.3, 0.3), rnd.uniform(-0.3, 0.3);
    const Eigen::VectorXd x_d = x0 + F * q_d;  // reachable goal
    const double dt = 0.05;
    double err = (x_d - x0).norm();
    const double err0 = err;
    for (int t = 0; t < 200; ++t) {
      const Eigen::VectorXd x = x0 + F * q;
      const Eigen::VectorXd tau = planner.step(x, x_d);
      ASSERT_EQ(tau.size(), kDriveSize);
      q += tau * dt;
      const double e = (x_d - (x0 + F * q)).norm();
      if (t == 0) {
        EXPECT_LT(e, err) << "first step from rest must reduce the error";
      }
      err = e;
    }
    EXPECT_LT(err, 1e-6 * err0) << trial;
  }
}

TEST(Attraction, WrapsAngleErrorsTheShortWay) {
  AttractionParams ap;
  ap.jacobians.Ju << 1, 0, 0, 0, 0, 1, 0, 1, 0, 0, 0, 1;
  AttractionPlanner planner(ap);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(12), x_d = Eigen::VectorXd::Zero(12);
  x(8) = M_PI - 0.01;
  x_d(8) = -M_PI + 0.01;  // 0.02 rad ahead across the cut
  const Eigen::VectorXd tau = planner.evaluate(x, x, x_d);
  EXPECT_NEAR(tau(6), 2.0 * 0.02, 1e-9);  // default K_ai = 2
}

TEST(Attraction, RejectsBadShapesNamingThem) {
  AttractionParams ap;
  EXPECT_THROW(AttractionPlanner{ap}, std::invalid_argument);  // zero Ju: rank 0
  ap.jacobians.Ju << 1, 0, 0, 0, 0, 1, 0, 1, 0, 0, 0, 1;
  ap.K_ap = Eigen::MatrixXd::Identity(10, 10);
  try {
    AttractionPlanner p(ap);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("K_ap must be 12x12"), std::string::npos);
  }
  EXPECT_THROW(AttractionParams::block_diagonal({1.0, -1.0, 1.0, 1.0}), std::invalid_argument);
}
