#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "neuroservo/sim/camera.hpp"
#include "neuroservo/sim/config.hpp"

using namespace neuroservo::sim;
using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {
constexpr double kPi = std::numbers::pi;

std::array<Camera, 2> default_cameras() {
  const auto c = RigConfig::default_cameras();
  return {Camera(c[0]), Camera(c[1])};
}
}  // namespace

TEST(SimCamera, DefaultsAreFullResolutionOrthogonalViews) {
  const auto cams = default_cameras();
  for (const auto& c : cams) {
    EXPECT_EQ(c.width(), 2448);
    EXPECT_EQ(c.height(), 2050);
    EXPECT_NEAR(c.px_per_um(), 0.7 / 3.45, 1e-12);
  }
  EXPECT_NEAR(cams[0].view_axis().dot(Vector3d::UnitY()), 1.0, 1e-12);
  EXPECT_NEAR(cams[1].view_axis().dot(-Vector3d::UnitX()), 1.0, 1e-12);
  EXPECT_NEAR(cams[0].view_axis().dot(cams[1].view_axis()), 0.0, 1e-12);
}

TEST(SimCamera, LookAtMapsToImageCentre) {
  CameraConfig cfg;
  cfg.look_at_um = Vector3d(100, -50, 20);
  const Camera c(cfg);
  const Vector2d uv = c.project(cfg.look_at_um);
  EXPECT_NEAR(uv.x(), (2448 - 1) / 2.0, 1e-9);
  EXPECT_NEAR(uv.y(), (2050 - 1) / 2.0, 1e-9);
  cfg.principal_point_px = Vector2d(10, 20);
  EXPECT_NEAR((Camera(cfg).project(cfg.look_at_um) - Vector2d(10, 20)).norm(), 0.0, 1e-9);
}

TEST(SimCamera, JacobianMatchesFiniteDifferences) {
  for (const auto& c : default_cameras()) {
    const Vector3d x(123.0, -456.0, 789.0);
    const double h = 1.0;
    for (int i = 0; i < 3; ++i) {
      const Vector3d e = Vector3d::Unit(i) * h;
      const Vector2d fd = (c.project(x + e) - c.project(x - e)) / (2 * h);
      EXPECT_NEAR((fd - c.jacobian().col(i)).norm(), 0.0, 1e-9) << "column " << i;
    }
  }
}

TEST(SimCamera, ImageMotionSignsPerCamera) {
  const auto cams = default_cameras();
  const Vector3d x0(300, 200, -100);
  const double step = 100.0;
  auto du = [&](int cam, int axis) {
    return Vector2d(cams[cam].project(x0 + step * Vector3d::Unit(axis)) - cams[cam].project(x0));
  };
  // Camera 1 looks along +y: +x right, +y along the view (no motion), +z up (v decreases).
  EXPECT_GT(du(0, 0).x(), 0);
  EXPECT_NEAR(du(0, 0).y(), 0, 1e-12);
  EXPECT_NEAR(du(0, 1).norm(), 0, 1e-12);
  EXPECT_LT(du(0, 2).y(), 0);
  EXPECT_NEAR(du(0, 2).x(), 0, 1e-12);
  // Camera 2 looks along −x: +y right, +x along the view, +z up.
  EXPECT_GT(du(1, 1).x(), 0);
  EXPECT_NEAR(du(1, 1).y(), 0, 1e-12);
  EXPECT_NEAR(du(1, 0).norm(), 0, 1e-12);
  EXPECT_LT(du(1, 2).y(), 0);
  // Magnitude: M / pitch px per µm.
  EXPECT_NEAR(du(0, 0).x(), step * 0.7 / 3.45, 1e-9);
}

TEST(SimCamera, AlphaOfKnownDirections) {
  const auto cams = default_cameras();
  const Camera& c1 = cams[0];
  EXPECT_NEAR(*c1.alpha(Vector3d::UnitX()), 0.0, 1e-12);
  EXPECT_NEAR(*c1.alpha(-Vector3d::UnitX()), kPi, 1e-12);  // π, not −π
  EXPECT_NEAR(*c1.alpha(Vector3d::UnitZ()), -kPi / 2, 1e-12);  // up = −v
  EXPECT_NEAR(*c1.alpha(-Vector3d::UnitZ()), kPi / 2, 1e-12);
  EXPECT_NEAR(*c1.alpha(Vector3d(1, 5, -1)), kPi / 4, 1e-12);  // the y part is along the view
  EXPECT_FALSE(c1.alpha(Vector3d::UnitY()).has_value());
  EXPECT_FALSE(c1.alpha(Vector3d::Zero()).has_value());
  const Camera& c2 = cams[1];
  EXPECT_NEAR(*c2.alpha(Vector3d::UnitY()), 0.0, 1e-12);
  EXPECT_NEAR(*c2.alpha(Vector3d(0, -1, 1)), -3 * kPi / 4, 1e-12);
  EXPECT_FALSE(c2.alpha(Vector3d::UnitX()).has_value());
}

TEST(SimCamera, AlphaGradientMatchesFiniteDifferences) {
  for (const auto& c : default_cameras()) {
    const Vector3d d = Vector3d(0.6, -0.5, 0.3).normalized();
    const double h = 1e-6;
    for (int i = 0; i < 3; ++i) {
      const Vector3d e = Vector3d::Unit(i) * h;
      const double fd = (*c.alpha(d + e) - *c.alpha(d - e)) / (2 * h);
      EXPECT_NEAR(c.alpha_gradient(d)[i], fd, 1e-6);
    }
  }
}

TEST(SimCamera, DownscaleMakesBiggerPixels) {
  CameraConfig cfg;
  cfg.downscale = 4.0;
  const Camera c(cfg);
  EXPECT_EQ(c.width(), 612);
  EXPECT_EQ(c.height(), 513);  // round(512.5)
  EXPECT_NEAR(c.px_per_um(), 0.7 / (3.45 * 4), 1e-12);
  cfg.downscale = 2.5;
  EXPECT_EQ(Camera(cfg).width(), 979);
}

TEST(SimCamera, DefocusGrowsAwayFromFocalPlane) {
  CameraConfig cfg;
  cfg.focal_offset_um = 500.0;
  cfg.depth_of_field_um = 1000.0;
  const Camera c(cfg);
  const Vector3d on_plane = 500.0 * c.view_axis();
  EXPECT_NEAR(c.depth(on_plane), 0.0, 1e-9);
  EXPECT_NEAR(c.defocus_sigma_px(0.0), 0.0, 1e-12);
  EXPECT_LT(c.defocus_sigma_px(499.0), 1.0);  // under a pixel within ±DoF/2
  EXPECT_GT(c.defocus_sigma_px(2000.0), c.defocus_sigma_px(1000.0));
  EXPECT_NEAR(c.defocus_sigma_px(-2000.0), c.defocus_sigma_px(2000.0), 1e-12);
  cfg.depth_of_field_um = std::numeric_limits<double>::infinity();
  EXPECT_EQ(Camera(cfg).defocus_sigma_px(1e5), 0.0);
}

TEST(SimCamera, ParametersCheckedOnConstruction) {
  CameraConfig cfg;
  cfg.magnification = 0.69;
  try {
    Camera c(cfg);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("magnification must be in [0.7, 4.5]"), std::string::npos)
        << e.what();
  }
  cfg = CameraConfig{};
  cfg.downscale = 0.5;
  EXPECT_THROW(Camera{cfg}, std::invalid_argument);
  cfg = CameraConfig{};
  cfg.depth_of_field_um = 0.0;
  EXPECT_THROW(Camera{cfg}, std::invalid_argument);
  cfg = CameraConfig{};
  cfg.look_at_um.x() = std::nan("");
  EXPECT_THROW(Camera{cfg}, std::invalid_argument);
}
