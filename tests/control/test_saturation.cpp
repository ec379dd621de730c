#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "neuroservo/control/saturation.hpp"

using neuroservo::control::all_finite;
using neuroservo::control::clamp_axes;
using neuroservo::control::saturate_norm;

TEST(SaturateNorm, KeepsSmallDrive) {
  Eigen::VectorXd t(3);
  t << 1.0, -2.0, 2.0;  // norm 3
  EXPECT_TRUE(saturate_norm(t, 3.0).isApprox(t));
  EXPECT_TRUE(saturate_norm(t, 10.0).isApprox(t));
}

TEST(SaturateNorm, ScalesLargeDriveToTauMaxKeepingDirection) {
  Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(10, -5.0, 4.0);
  const Eigen::VectorXd s = saturate_norm(t, 2.5);
  EXPECT_NEAR(s.norm(), 2.5, 1e-12);
  EXPECT_NEAR(s.normalized().dot(t.normalized()), 1.0, 1e-12);
}

TEST(SaturateNorm, RejectsBadTauMaxNamingIt) {
  Eigen::VectorXd t = Eigen::VectorXd::Ones(4);
  for (double bad : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity()}) {
    try {
      saturate_norm(t, bad);
      FAIL() << "accepted tau_max " << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("tau_max"), std::string::npos);
    }
  }
}

TEST(SaturateNorm, RejectsNonFiniteDrive) {
  Eigen::VectorXd t = Eigen::VectorXd::Ones(4);
  t(2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(saturate_norm(t, 1.0), std::invalid_argument);
}

TEST(ClampAxes, ClampsEachAxisSymmetrically) {
  Eigen::VectorXd t(4), m(4);
  t << 5.0, -5.0, 0.5, -0.5;
  m << 1.0, 2.0, 1.0, 0.25;
  const Eigen::VectorXd c = clamp_axes(t, m);
  EXPECT_DOUBLE_EQ(c(0), 1.0);
  EXPECT_DOUBLE_EQ(c(1), -2.0);
  EXPECT_DOUBLE_EQ(c(2), 0.5);
  EXPECT_DOUBLE_EQ(c(3), -0.25);
}

TEST(ClampAxes, RejectsSizeMismatchAndBadLimits) {
  Eigen::VectorXd t = Eigen::VectorXd::Ones(3);
  EXPECT_THROW(clamp_axes(t, Eigen::VectorXd::Ones(2)), std::invalid_argument);
  Eigen::VectorXd m = Eigen::VectorXd::Ones(3);
  m(1) = 0.0;
  try {
    clamp_axes(t, m);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("axis_max(1)"), std::string::npos);
  }
}

TEST(AllFinite, DetectsNanAndInf) {
  Eigen::VectorXd v = Eigen::VectorXd::Zero(3);
  EXPECT_TRUE(all_finite(v));
  EXPECT_TRUE(all_finite(Eigen::VectorXd()));
  v(1) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(all_finite(v));
  v(1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(all_finite(v));
}
