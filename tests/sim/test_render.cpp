#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "neuroservo/sim/render.hpp"

using namespace neuroservo::sim;
using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

/// A rig with object a lying along +x (edges horizontal in camera 1) through the look-at point
/// and b parked high up, out of a's way. Sharp, noise-free optics unless changed.
RigConfig test_config(double downscale = 1.0) {
  RigConfig cfg;
  for (auto& c : cfg.cameras) {
    c.downscale = downscale;
    c.depth_of_field_um = std::numeric_limits<double>::infinity();
  }
  cfg.objects[0].initial.position_um = Vector3d(-2000.0, 0.0, 0.0);
  cfg.objects[0].initial.yaw_rad = 0.0;
  cfg.objects[0].length_um = 4000.0;
  cfg.objects[1].initial.position_um = Vector3d(-2000.0, 0.0, 3000.0);
  cfg.objects[1].initial.yaw_rad = 0.0;
  cfg.render.noise_sigma_dn = 0.0;
  cfg.render.psf_sigma_px = 0.0;
  cfg.render.draw_end_faces = false;
  return cfg;
}

/// Coverage of pixel (x, y) recovered from the frame: I = bg·(1 − (1 − t)·c).
/// Pixels that read exactly round(bg) or round(bg·t) count as 0 and 1 (the 8-bit rounding of an
/// uncovered pixel would otherwise bias sums over many rows).
double coverage(const cv::Mat& img, const cv::Mat& bg, double t_body, int x, int y) {
  const double b = bg.at<float>(y, x);
  const int i = img.at<uchar>(y, x);
  if (i == int(std::lround(b))) return 0.0;
  if (i == int(std::lround(b * t_body))) return 1.0;
  return (b - i) / (b * (1.0 - t_body));
}

/// Sub-pixel position of the upper edge in column x, assuming rows [y_out, y_in] run from
/// uncovered to fully covered: the covered length of the column is (y_in + ½) − edge.
double upper_edge(const cv::Mat& img, const cv::Mat& bg, double t, int x, int y_out, int y_in) {
  double s = 0;
  for (int y = y_out; y <= y_in; ++y) s += coverage(img, bg, t, x, y);
  return (y_in + 0.5) - s;
}
double lower_edge(const cv::Mat& img, const cv::Mat& bg, double t, int x, int y_in, int y_out) {
  double s = 0;
  for (int y = y_in; y <= y_out; ++y) s += coverage(img, bg, t, x, y);
  return (y_in - 0.5) + s;
}

/// Pixels of column x in [y0, y1] whose coverage is strictly between 10 % and 90 %.
int edge_width(const cv::Mat& img, const cv::Mat& bg, double t, int x, int y0, int y1) {
  int n = 0;
  for (int y = y0; y <= y1; ++y) {
    const double c = coverage(img, bg, t, x, y);
    n += (c > 0.1 && c < 0.9);
  }
  return n;
}

}  // namespace

TEST(SimRender, FrameHasCameraSizeAndIsDeterministic) {
  RigConfig cfg;
  cfg.cameras[1].downscale = 4.0;
  Rig rig(cfg);
  Renderer r(cfg.render);
  const cv::Mat a = r.render(rig, 0, 7), b = r.render(rig, 0, 7), c = r.render(rig, 0, 8);
  EXPECT_EQ(a.type(), CV_8UC1);
  EXPECT_EQ(a.cols, 2448);
  EXPECT_EQ(a.rows, 2050);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a, c, cv::NORM_L1), 0.0);
  const cv::Mat d = render(rig, 1, 7);
  EXPECT_EQ(d.cols, 612);
  EXPECT_EQ(d.rows, 513);
  EXPECT_THROW(r.render(rig, 2, 0), std::out_of_range);
}

TEST(SimRender, BackgroundIsBrightAndUnevenObjectsDark) {
  Rig rig;  // defaults: noise, vignetting, gradient on
  const cv::Mat img = render(rig, 0, 1);
  // Corner darker than the centre (vignetting), objects far darker than the background.
  const double centre = img.at<uchar>(1025, 1224 + 0), corner = img.at<uchar>(5, 5);
  EXPECT_GT(centre, 150);
  EXPECT_LT(corner, centre - 10);
  const Vector2d pa = rig.camera(0).project(rig.pose(0).position_um +
                                            1000.0 * rig.pose(0).direction());
  EXPECT_LT(img.at<uchar>(int(std::lround(pa.y())), int(std::lround(pa.x()))), 60);
}

TEST(SimRender, SharpEdgesMatchAnalyticProjection) {
  for (double ds : {1.0, 3.0}) {
    const RigConfig cfg = test_config(ds);
    Rig rig(cfg);
    Renderer r(cfg.render);
    const cv::Mat img = r.render(rig, 0, 0);
    const cv::Mat bg = r.background(img.cols, img.rows);
    const Camera& cam = rig.camera(0);
    const Vector2d p = cam.project(rig.pose(0).position_um);
    const double Rk = 492.5 * cam.px_per_um();
    const int yc = int(std::lround(p.y()));
    const int margin = 6;
    double worst = 0;
    for (double f : {0.25, 0.5, 0.75}) {
      const int x = int(std::lround(p.x() + f * 4000.0 * cam.px_per_um()));
      const double top = upper_edge(img, bg, 0.1, x, int(p.y() - Rk) - margin, yc);
      const double bot = lower_edge(img, bg, 0.1, x, yc, int(p.y() + Rk) + margin);
      worst = std::max({worst, std::abs(top - (p.y() - Rk)), std::abs(bot - (p.y() + Rk))});
    }
    EXPECT_LT(worst, 0.25) << "downscale " << ds;
    // Supersampling k× quantises a horizontal edge to 1/k px: error at most 1/(2k).
    EXPECT_LT(worst, 0.5 / cfg.render.supersample + 0.01) << "downscale " << ds;
    // The end face (left end) is at u_p: the coverage of row yc crosses ½ there.
    const double c_left = coverage(img, bg, 0.1, int(std::floor(p.x())), yc);
    const double expect_left = std::clamp(std::floor(p.x()) + 0.5 - p.x(), 0.0, 1.0);
    EXPECT_NEAR(c_left, expect_left, 0.02);
  }
}

TEST(SimRender, TiltedEdgesMatchAnalyticProjection) {
  RigConfig cfg = test_config();
  cfg.objects[0].initial.yaw_rad = 0.3;
  cfg.objects[0].initial.pitch_rad = 0.2;
  Rig rig(cfg);
  Renderer r(cfg.render);
  const cv::Mat img = r.render(rig, 0, 0);
  const cv::Mat bg = r.background(img.cols, img.rows);
  const Camera& cam = rig.camera(0);
  const Vector2d p = cam.project(rig.pose(0).position_um);
  const Vector2d a = cam.jacobian() * rig.pose(0).direction();
  const double Rk = 492.5 * cam.px_per_um();
  const double off = Rk * a.norm() / a.x();  // vertical offset of the edges from the axis
  for (double f : {0.3, 0.6}) {
    const double u = std::round(p.x() + f * 4000.0 * a.x());
    const double vaxis = p.y() + (u - p.x()) * a.y() / a.x();
    const double top = upper_edge(img, bg, 0.1, int(u), int(vaxis - off) - 6, int(vaxis));
    const double bot = lower_edge(img, bg, 0.1, int(u), int(vaxis) + 1, int(vaxis + off) + 6);
    EXPECT_NEAR(top, vaxis - off, 0.25);
    EXPECT_NEAR(bot, vaxis + off, 0.25);
  }
}

TEST(SimRender, DefocusBlursEdgesOffTheFocalPlane) {
  RigConfig cfg = test_config();
  for (auto& c : cfg.cameras) c.depth_of_field_um = 1000.0;
  auto width_and_edge = [&](double focal_offset) {
    RigConfig c = cfg;
    c.cameras[0].focal_offset_um = focal_offset;
    Rig rig(c);
    Renderer r(c.render);
    const cv::Mat img = r.render(rig, 0, 0);
    const cv::Mat bg = r.background(img.cols, img.rows);
    const Vector2d p = rig.camera(0).project(rig.pose(0).position_um);
    const double Rk = 492.5 * rig.camera(0).px_per_um();
    const int x = int(p.x() + 400), yc = int(p.y());
    const int y0 = int(p.y() - Rk) - 40;
    return std::pair<int, double>(edge_width(img, bg, 0.1, x, y0, yc),
                                  upper_edge(img, bg, 0.1, x, y0, yc) - (p.y() - Rk));
  };
  const auto [w_in, e_in] = width_and_edge(0.0);     // a lies in the focal plane (y = 0)
  const auto [w_off, e_off] = width_and_edge(2500.0);  // σ = 2·2500/1000 = 5 px
  EXPECT_LE(w_in, 1);
  EXPECT_GE(w_off, w_in + 8);
  // A symmetric blur keeps the edge where it was.
  EXPECT_NEAR(e_in, 0.0, 0.25);
  EXPECT_NEAR(e_off, 0.0, 0.25);
}

TEST(SimRender, BlurFollowsDepthAlongTheBody) {
  RigConfig cfg = test_config();
  cfg.objects[0].initial.yaw_rad = 0.5;  // body recedes from camera 1 (w·d = sin 0.5)
  cfg.objects[0].length_um = 6000.0;
  cfg.objects[0].initial.position_um = Vector3d(-2500, -1500, 0);
  cfg.cameras[0].depth_of_field_um = 1000.0;
  cfg.cameras[0].focal_offset_um = -1500.0;  // focal plane through the end face
  Rig rig(cfg);
  Renderer r(cfg.render);
  const cv::Mat img = r.render(rig, 0, 0);
  const cv::Mat bg = r.background(img.cols, img.rows);
  const Camera& cam = rig.camera(0);
  const Vector2d p = cam.project(rig.pose(0).position_um);
  const Vector2d a = cam.jacobian() * rig.pose(0).direction();
  const double Rk = 492.5 * cam.px_per_um();
  const int yc = int(p.y());
  const int near_x = int(p.x() + 400 * a.x()), far_x = int(p.x() + 5500 * a.x());
  const int w_near = edge_width(img, bg, 0.1, near_x, int(p.y() - Rk) - 40, yc);
  const int w_far = edge_width(img, bg, 0.1, far_x, int(p.y() - Rk) - 40, yc);
  EXPECT_LE(w_near, 2);
  EXPECT_GE(w_far, w_near + 6);  // σ ≈ 2·5500·sin(0.5)/1000 ≈ 5.3 px there
}

TEST(SimRender, VisibleEndFaceHasItsOwnGrey) {
  RigConfig cfg = test_config();
  cfg.objects[0].initial.yaw_rad = 0.5;  // d·w > 0: camera 1 sees the end face at p
  cfg.render.draw_end_faces = true;
  Rig rig(cfg);
  const cv::Mat img = render(rig, 0, 0);
  const Camera& cam = rig.camera(0);
  const Vector2d p = cam.project(rig.pose(0).position_um);
  const Vector2d mid = cam.project(rig.pose(0).position_um + 2000 * rig.pose(0).direction());
  const double face = img.at<uchar>(int(p.y()), int(p.x()));
  const double body = img.at<uchar>(int(mid.y()), int(mid.x()));
  EXPECT_NEAR(body / face, 0.10 / 0.18, 0.1);
  EXPECT_GT(face - body, 8);
}

TEST(SimRender, SemiInfiniteBodyRunsOffTheImage) {
  RigConfig cfg = test_config();
  cfg.objects[0].length_um = std::numeric_limits<double>::infinity();
  cfg.objects[0].initial.position_um = Vector3d(0, 0, 0);
  Rig rig(cfg);
  const cv::Mat img = render(rig, 0, 0);
  const int yc = (img.rows - 1) / 2;
  EXPECT_LT(img.at<uchar>(yc, img.cols - 1), 40);  // still dark at the right border
  EXPECT_GT(img.at<uchar>(yc, img.cols / 2 - 20), 150);  // bright left of the end face
}

TEST(SimRender, ReusedRendererMatchesFreshOne) {
  // The work frame is restored from the background only inside the last frame's object boxes:
  // a moved object must leave no trace.
  RigConfig cfg;
  Rig rig(cfg);
  Renderer reused(cfg.render);
  cv::Mat out;
  reused.render(rig, 0, 5, out);
  reused.render(rig, 1, 5, out);
  Pose p = rig.pose(0);
  p.position_um += Vector3d(-800, 300, 900);
  p.pitch_rad = 0.3;
  rig.set_pose(0, p);
  reused.render(rig, 0, 6, out);
  Renderer fresh(cfg.render);
  const cv::Mat ref = fresh.render(rig, 0, 6);
  EXPECT_EQ(cv::norm(out, ref, cv::NORM_INF), 0.0);
}

TEST(SimRender, DefocusSigmaMatchesTheOpticsModel) {
  // σ measured from the edge's line-spread function (differences of the coverage down a column)
  // against 2|Δ|/DoF (camera.hpp), on the direct blur (σ 1.5) and the reduced-copy paths (5, 12).
  for (double sigma : {1.5, 5.0, 12.0}) {
    RigConfig cfg = test_config();
    cfg.cameras[0].depth_of_field_um = 1000.0;
    cfg.cameras[0].focal_offset_um = sigma * 1000.0 / 2.0;
    Rig rig(cfg);
    Renderer r(cfg.render);
    const cv::Mat img = r.render(rig, 0, 0);
    const cv::Mat bg = r.background(img.cols, img.rows);
    const Vector2d p = rig.camera(0).project(rig.pose(0).position_um);
    const double Rk = 492.5 * rig.camera(0).px_per_um();
    const int x = int(p.x() + 400), yc = int(p.y());
    double s0 = 0, s1 = 0, s2 = 0;
    for (int y = int(p.y() - Rk) - 60; y < yc; ++y) {
      const double w = coverage(img, bg, 0.1, x, y + 1) - coverage(img, bg, 0.1, x, y);
      const double c = y + 0.5;
      s0 += w;
      s1 += w * c;
      s2 += w * c * c;
    }
    const double mean = s1 / s0, var = s2 / s0 - mean * mean;
    const double measured = std::sqrt(std::max(0.0, var - 1.0 / 12.0));  // less pixel box
    EXPECT_NEAR(measured, sigma, 0.06 * sigma) << "sigma " << sigma;
    EXPECT_NEAR(mean, p.y() - Rk, 0.1) << "sigma " << sigma;
  }
}

TEST(SimRender, SensorNoiseHasTheConfiguredSigma) {
  RigConfig cfg;
  cfg.render.noise_sigma_dn = 3.0;
  Rig rig(cfg);
  Renderer r(cfg.render);
  const cv::Mat img = r.render(rig, 0, 11);
  const cv::Mat bg = r.background(img.cols, img.rows);
  // A 200×200 patch of bare background (top-left, away from the objects).
  const cv::Rect patch(50, 50, 200, 200);
  cv::Mat diff;
  img(patch).convertTo(diff, CV_32F);
  diff -= bg(patch);
  cv::Scalar mean, sd;
  cv::meanStdDev(diff, mean, sd);
  EXPECT_NEAR(mean[0], 0.0, 0.1);
  EXPECT_NEAR(sd[0], std::sqrt(9.0 + 1.0 / 12.0), 0.15);  // noise plus 8-bit rounding
  // Another seed gives other noise, the same seed the same.
  EXPECT_GT(cv::norm(img, r.render(rig, 0, 12), cv::NORM_L1), 0.0);
  EXPECT_EQ(cv::norm(img, r.render(rig, 0, 11), cv::NORM_INF), 0.0);
}

TEST(SimRender, HolderRodsAtTheHeldEnd) {
  // a along +x from x = −2000 to 2000 µm (held at its far end, x = 2000): with holders the axis
  // stays dark beyond the far end (radius 0.5 R: bright 0.8 R off the axis), the free end is
  // followed by background; without holders both ends are.
  const RigConfig cfg = test_config(4.0);
  Rig rig(cfg);
  const Camera& cam = rig.camera(0);
  const double R = rig.object(0).radius_um;
  const Vector3d p = rig.pose(0).position_um, d = rig.pose(0).direction();
  auto at = [&](const cv::Mat& img, const Vector3d& x) {
    const Vector2d q = cam.project(x);
    return double(img.at<uchar>(int(std::lround(q.y())), int(std::lround(q.x()))));
  };
  const Vector3d up(0, 0, 1);
  Renderer with(cfg.render);
  ASSERT_TRUE(with.holders().draw);
  const cv::Mat img = with.render(rig, 0, 0);
  const double bg = at(img, p - 3 * R * d + 2 * R * up);
  EXPECT_GT(bg, 150);
  const Vector3d far = p + rig.object(0).length_um * d;
  EXPECT_LT(at(img, far + 2 * R * d), 0.2 * bg) << "holder on the axis beyond the far end";
  EXPECT_LT(at(img, far + 2 * R * d + 0.3 * R * up), 0.2 * bg);
  EXPECT_GT(at(img, far + 2 * R * d + 0.8 * R * up), 0.9 * bg) << "holder narrower than the body";
  EXPECT_GT(at(img, p - 2 * R * d), 0.9 * bg) << "nothing beyond the free end";
  Renderer without(cfg.render);
  without.set_holders({false});
  const cv::Mat bare = without.render(rig, 0, 0);
  EXPECT_GT(at(bare, far + 2 * R * d), 0.9 * bg);
  EXPECT_GT(at(bare, p - 2 * R * d), 0.9 * bg);
  EXPECT_THROW(without.set_holders({true, 1.5}), std::invalid_argument);
}
