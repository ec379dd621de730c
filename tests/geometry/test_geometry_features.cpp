// Spherical form (eq. 12) and features -> Cartesian (eqs. 9–10).
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <numbers>
#include <random>

#include "neuroservo/geometry/features.hpp"
#include "neuroservo/geometry/spherical.hpp"
#include "random_pairs.hpp"

using namespace neuroservo::geometry;
using Eigen::Vector2d;
using Eigen::Vector3d;
using Eigen::Vector4d;
constexpr double kPi = std::numbers::pi;

TEST(GeometrySpherical, RoundTripOnRandomVectors) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-5000.0, 5000.0);
  for (int i = 0; i < 10000; ++i) {
    const Vector3d s(u(rng), u(rng), u(rng));
    const Spherical sph = to_spherical(s);
    EXPECT_GT(sph.theta, -kPi);
    EXPECT_LE(sph.theta, kPi);
    EXPECT_GE(sph.phi, 0.0);
    EXPECT_LE(sph.phi, kPi);
    EXPECT_NEAR((to_cartesian(sph) - s).norm(), 0.0, 1e-9);
    EXPECT_NEAR(direction(sph.theta, sph.phi).norm(), 1.0, 1e-15);
  }
}

TEST(GeometrySpherical, AxesAndBoundaries) {
  Spherical s = to_spherical(Vector3d(-2, 0, 0));
  EXPECT_DOUBLE_EQ(s.r, 2.0);
  EXPECT_DOUBLE_EQ(s.theta, kPi);
  EXPECT_DOUBLE_EQ(s.phi, kPi / 2);
  EXPECT_DOUBLE_EQ(to_spherical(Vector3d(-2, -0.0, 0)).theta, kPi);  // −π is folded to π
  EXPECT_DOUBLE_EQ(to_spherical(Vector3d(0, 0, 3)).phi, 0.0);
  EXPECT_DOUBLE_EQ(to_spherical(Vector3d(0, 0, -3)).phi, kPi);
  EXPECT_DOUBLE_EQ(to_spherical(Vector3d(0, -1, 0)).theta, -kPi / 2);
  s = to_spherical(Vector3d::Zero());
  EXPECT_EQ(s.r, 0.0);
  EXPECT_EQ(s.theta, 0.0);
  EXPECT_EQ(s.phi, 0.0);
  // Eq. 12 component by component.
  const Vector3d d = direction(0.3, 1.1);
  EXPECT_DOUBLE_EQ(d.x(), std::sin(1.1) * std::cos(0.3));
  EXPECT_DOUBLE_EQ(d.y(), std::sin(1.1) * std::sin(0.3));
  EXPECT_DOUBLE_EQ(d.z(), std::cos(1.1));
}

TEST(GeometrySpherical, RangesAreCheckedWithTheParameterName) {
  auto msg = [](auto f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  EXPECT_NE(msg([] { direction(-kPi, 1.0); }).find("theta"), std::string::npos);
  EXPECT_NE(msg([] { direction(3.5, 1.0); }).find("theta"), std::string::npos);
  EXPECT_NE(msg([] { direction(0.0, -0.1); }).find("phi"), std::string::npos);
  EXPECT_NE(msg([] { to_cartesian({-1.0, 0.0, 0.0}); }).find("r:"), std::string::npos);
  EXPECT_NE(msg([] { to_spherical(Vector3d(NAN, 0, 0)); }).find("s:"), std::string::npos);
}

namespace {

// Two orthographic cameras looking along y (sees x, z) and along x (sees y, z); image v points
// down. Magnification 2 at 3.45 µm a pixel: px per µm.
ImageJacobian orthogonal_cameras() {
  const double k = 2.0 / 3.45;
  ImageJacobian J;
  J << k, 0, 0,  //
      0, 0, -k,  //
      0, k, 0,   //
      0, 0, -k;
  return J;
}

Vector4d features(const ImageJacobian& J, const Vector3d& p) { return J * p + Vector4d(1224, 1025, 1224, 1025); }

Vector2d angles(const ImageJacobian& J, const Vector3d& d) {
  const Vector4d m = J * d;
  return {std::atan2(m[1], m[0]), std::atan2(m[3], m[2])};
}

}  // namespace

TEST(GeometryFeatures, Eq9RecoversTheRelativePosition) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-3000.0, 3000.0);
  ImageJacobian tilted = orthogonal_cameras();
  tilted.row(1) += 0.1 * tilted.row(0);  // a camera rotated about its optical axis
  for (const ImageJacobian& J : {orthogonal_cameras(), tilted}) {
    for (int i = 0; i < 100; ++i) {
      const Vector3d pa(u(rng), u(rng), u(rng)), pb(u(rng), u(rng), u(rng));
      const Vector3d ps = relative_position(J, features(J, pa), features(J, pb));
      EXPECT_NEAR((ps - (pb - pa)).norm(), 0.0, 1e-8);
    }
  }
}

TEST(GeometryFeatures, Eq10RecoversEquallyForeshortenedDirections) {
  // |J1 d| = |J2 d| whenever |d_x| = |d_y| with these cameras: eq. 10 is then exact.
  const ImageJacobian J = orthogonal_cameras();
  for (const Vector3d& d0 : {Vector3d(1, 1, 1), Vector3d(1, -1, 0.2), Vector3d(-1, -1, -3)}) {
    const Vector3d d = d0.normalized();
    EXPECT_NEAR((axis_direction(J, angles(J, d)) - d).norm(), 0.0, 1e-12) << d.transpose();
    EXPECT_NEAR((axis_direction_exact(J, angles(J, d)) - d).norm(), 0.0, 1e-12) << d.transpose();
  }
  // A horizontal axis is a horizontal line in both images: the angles alone cannot say which
  // horizontal direction it is. Eq. 10 still answers (by assuming equal foreshortening, true
  // here); the exact method refuses.
  const Vector3d h = Vector3d(1, 1, 0).normalized();
  EXPECT_NEAR((axis_direction(J, angles(J, h)) - h).norm(), 0.0, 1e-12);
  EXPECT_THROW(axis_direction_exact(J, angles(J, h)), std::invalid_argument);
}

TEST(GeometryFeatures, ExactDirectionRecoversAnyAxisWhereEq10IsBiased) {
  const ImageJacobian J = orthogonal_cameras();
  std::mt19937_64 rng(3);
  double worst_eq10 = 0.0, worst_exact = 0.0;
  for (int i = 0; i < 10000; ++i) {
    const Vector3d d = neuroservo::geometry::geomtest::random_unit(rng);
    // Skip axes seen nearly end-on by a camera (α undefined there).
    if (std::hypot(d.x(), d.z()) < 0.05 || std::hypot(d.y(), d.z()) < 0.05) continue;
    const Vector2d al = angles(J, d);
    worst_exact = std::max(worst_exact, std::acos(std::min(1.0, axis_direction_exact(J, al).dot(d))));
    worst_eq10 = std::max(worst_eq10, std::acos(std::min(1.0, axis_direction(J, al).dot(d))));
  }
  std::cout << "axis angle error over 10000 random axes: eq. 10 worst " << worst_eq10
            << " rad, exact worst " << worst_exact << " rad\n";
  EXPECT_LT(worst_exact, 1e-6);
  EXPECT_GT(worst_eq10, 0.1);  // eq. 10 ignores per-camera foreshortening
}

TEST(GeometryFeatures, ViewAxisIsTheDirectionACameraCannotSee) {
  const ImageJacobian J = orthogonal_cameras();  // camera 1 sees x and z, camera 2 y and z
  for (int c = 0; c < 2; ++c) {
    const Vector3d w = view_axis(J, c);
    EXPECT_NEAR(w.norm(), 1.0, 1e-12);
    EXPECT_NEAR((J.block<2, 3>(2 * c, 0) * w).norm(), 0.0, 1e-12) << "camera " << c;
  }
  EXPECT_NEAR(std::abs(view_axis(J, 0).y()), 1.0, 1e-12);
  EXPECT_NEAR(std::abs(view_axis(J, 1).x()), 1.0, 1e-12);
  EXPECT_THROW(view_axis(J, 2), std::invalid_argument);
  ImageJacobian flat = J;
  flat.row(1) = flat.row(0);  // camera 1's rows parallel
  EXPECT_THROW(view_axis(flat, 0), std::invalid_argument);
}

TEST(GeometryFeatures, RankDeficientJacobianIsRejected) {
  ImageJacobian J = orthogonal_cameras();
  J.col(2).setZero();  // no camera sees z
  try {
    relative_position(J, Vector4d::Zero(), Vector4d::Ones());
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("cu_J_w"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("rank 2"), std::string::npos);
  }
  EXPECT_THROW(axis_direction(J, Vector2d(0.1, 0.2)), std::invalid_argument);
  J = orthogonal_cameras();
  J(0, 0) = NAN;
  EXPECT_THROW(relative_position(J, Vector4d::Zero(), Vector4d::Ones()), std::invalid_argument);
}
