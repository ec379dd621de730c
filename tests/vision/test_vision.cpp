// Tests of vision::FeatureExtractor on frames of the simulated rig, against rig.truth().
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <opencv2/core.hpp>

#include "neuroservo/sim/render.hpp"
#include "neuroservo/sim/scenario.hpp"
#include "neuroservo/vision/features.hpp"

using namespace neuroservo;
using vision::FeatureExtractor;
using vision::Features;

namespace {

sim::RigConfig rig_config(double downscale) {
  sim::RigConfig cfg;
  for (auto& c : cfg.cameras) c.downscale = downscale;
  return cfg;
}

struct Err {
  double u = 0, v = 0, alpha = 0, radius = 0;  // u, v, radius in full-resolution px
};

Err error(const sim::Truth& t, const Features& f, int object, int camera, double downscale) {
  const auto& o = f.object[object];
  Err e;
  e.u = (o.uv.x() - t.x[4 * object + 2 * camera]) * downscale;
  e.v = (o.uv.y() - t.x[4 * object + 2 * camera + 1]) * downscale;
  e.alpha = std::remainder(o.alpha_rad - t.x[8 + 2 * object + camera], 2 * std::numbers::pi);
  e.radius = (o.radius_px - t.radius_px(object, camera)) * downscale;
  return e;
}

void expect_accurate(const sim::Truth& t, const Features& f, int object, int camera, double ds,
                     double uv_px, double alpha_rad, double radius_px, const std::string& what) {
  const Err e = error(t, f, object, camera, ds);
  EXPECT_LT(std::abs(e.u), uv_px) << what;
  EXPECT_LT(std::abs(e.v), uv_px) << what;
  EXPECT_LT(std::abs(e.alpha), alpha_rad) << what;
  EXPECT_LT(std::abs(e.radius), radius_px) << what;
}

/// A previous result as a tracker would hold it, here taken from the truth.
Features hint_from_truth(const sim::Truth& t, int camera) {
  Features h;
  for (int o = 0; o < 2; ++o) {
    h.object[o].reliable = true;
    h.object[o].uv = Eigen::Vector2d(t.x[4 * o + 2 * camera], t.x[4 * o + 2 * camera + 1]);
    h.object[o].alpha_rad = t.x[8 + 2 * o + camera];
    h.object[o].radius_px = t.radius_px(o, camera);
  }
  return h;
}

/// Known geometry of the default objects in camera `camera` of rig (radius and length in px).
FeatureExtractor::Params known_geometry(const sim::Rig& rig, int camera) {
  FeatureExtractor::Params p;
  for (int o = 0; o < 2; ++o) {
    const double k = rig.camera(camera).px_per_um();
    p.expected_radius_px[o] = rig.object(o).radius_um * k;
    p.max_length_px[o] = 1.05 * rig.object(o).length_um * k;
  }
  return p;
}

vision::VerticalCalibration calibration(const sim::Rig& rig) {
  vision::VerticalCalibration cal;
  for (int c = 0; c < 2; ++c) {
    cal.v0_px[c] = rig.camera(c).principal_point().y();
    cal.px_per_um[c] = rig.camera(c).px_per_um();
  }
  return cal;
}

/// Both views of the rig, identities settled with the other view where one view alone cannot.
std::array<Features, 2> extract_both(const FeatureExtractor& fx, const sim::Rig& rig,
                                     sim::Renderer& renderer, std::uint64_t seed) {
  std::array<Features, 2> f;
  for (int c = 0; c < 2; ++c) f[c] = fx.extract(renderer.render(rig, c, seed));
  vision::resolve_identities(f[0], f[1], calibration(rig));
  return f;
}

std::string label(int scene, int object, int camera) {
  return "scene " + std::to_string(scene) + " object " + "ab"[object] + " camera " +
         std::to_string(camera + 1);
}

/// Separated objects from the scenario sampler (start poses: >= 500 µm apart).
void separated_scenes(double ds, double uv_px, double alpha_rad, double radius_px) {
  const sim::RigConfig cfg = rig_config(ds);
  sim::Rig rig(cfg);
  sim::SamplerConfig sc;
  sc.seed = 11;
  sim::ScenarioSampler sampler(cfg, sc);
  sim::Renderer renderer(cfg.render);
  FeatureExtractor fx;
  int ambiguous = 0, flagged = 0;
  for (int s = 0; s < 6; ++s) {
    const sim::Scenario sn = sampler.sample();
    rig.set_pose(0, sn.start[0]);
    rig.set_pose(1, sn.start[1]);
    const sim::Truth t = rig.truth();
    const std::array<Features, 2> both = extract_both(fx, rig, renderer, 100 + s);
    for (int c = 0; c < 2; ++c) {
      Features f = both[c];
      if (f.identity_ambiguous) {
        // Same height of both ends in both views: only tracking can tell a from b. With the
        // previous result as a hint both must be found.
        ++ambiguous;
        const Features h = hint_from_truth(t, c);
        f = fx.extract(renderer.render(rig, c, 100 + s), &h);
      }
      for (int o = 0; o < 2; ++o) {
        if (!f.object[o].reliable) {
          // 3-D separation does not keep the silhouettes apart in every view; a partly hidden
          // end must be flagged, and the rest found.
          ++flagged;
          EXPECT_NE(f.object[o].reason.find("hidden"), std::string::npos)
              << label(s, o, c) << ": " << f.object[o].reason;
          continue;
        }
        expect_accurate(t, f, o, c, ds, uv_px, alpha_rad, radius_px, label(s, o, c));
      }
    }
  }
  EXPECT_LE(ambiguous, 6);  // of 12 views (random poses: ends often passed in a view)
  EXPECT_LE(flagged, 2);    // of 24 (object, view) results
}

}  // namespace

TEST(VisionFeatures, SeparatedObjectsFullResolution) { separated_scenes(1.0, 1.0, 0.01, 1.0); }

TEST(VisionFeatures, SeparatedObjectsDownscale4) {
  // Bounds in full-resolution px: 1 output px of the binned camera is 4 of them.
  separated_scenes(4.0, 2.0, 0.01, 2.0);
}

TEST(VisionFeatures, StrongDefocusStaysUnbiased) {
  // Focal plane 3 mm in front of the objects: blur σ of ~6–14 px along the bodies; the 50 % level
  // keeps the edges in place.
  sim::RigConfig cfg = rig_config(1.0);
  for (auto& c : cfg.cameras) c.focal_offset_um = 3000.0;
  sim::Rig rig(cfg);
  sim::Renderer renderer(cfg.render);
  FeatureExtractor fx;
  const sim::Truth t = rig.truth();
  for (int c = 0; c < 2; ++c) {
    EXPECT_GT(rig.camera(c).defocus_sigma_px(rig.camera(c).depth(t.cylinder[0].p)), 4.0);
    const Features f = fx.extract(renderer.render(rig, c, 5));
    for (int o = 0; o < 2; ++o) {
      ASSERT_TRUE(f.object[o].reliable) << label(0, o, c) << ": " << f.object[o].reason;
      expect_accurate(t, f, o, c, 1.0, 1.5, 0.01, 1.5, label(0, o, c));
    }
  }
}

TEST(VisionFeatures, CrossingSilhouettesBothFound) {
  // Camera 1: b's body crosses a's body far from both end faces (different depths, no contact).
  sim::RigConfig cfg = rig_config(2.0);
  sim::Rig rig(cfg);
  sim::Pose pb;
  pb.position_um = Eigen::Vector3d(-2500.0, 1500.0, 1400.0);
  pb.yaw_rad = 0.25 * std::numbers::pi;
  pb.pitch_rad = -0.9;
  rig.set_pose(1, pb);
  sim::Renderer renderer(cfg.render);
  FeatureExtractor fx;
  const sim::Truth t = rig.truth();
  const Features f = extract_both(fx, rig, renderer, 9)[0];
  for (int o = 0; o < 2; ++o) {
    ASSERT_TRUE(f.object[o].reliable) << label(0, o, 0) << ": " << f.object[o].reason;
    expect_accurate(t, f, o, 0, 2.0, 2.0, 0.01, 2.0, label(0, o, 0));
  }
}

TEST(VisionFeatures, OverlapIsFlaggedOrAccurate) {
  // b approaches a in camera 1 at several heights (depth differs: no contact in 3-D). Whenever an
  // object is reported reliable its features must be accurate; when the end faces are covered it
  // must say so.
  // Known radius and length: a collinear overlap merges both bodies into one longer band, which
  // nothing else in one frame can tell from a single longer object.
  sim::RigConfig cfg = rig_config(4.0);
  sim::Rig rig(cfg);
  sim::Renderer renderer(cfg.render);
  FeatureExtractor fx(known_geometry(rig, 0));
  int reliable = 0, flagged = 0, n = 0;
  for (double z : {0.0, 300.0, 700.0, 1300.0}) {
    for (double x : {-900.0, -1500.0, -2200.0}) {
      sim::Pose pb = cfg.objects[1].initial;
      pb.position_um = Eigen::Vector3d(x, 1500.0, z);
      rig.set_pose(1, pb);
      const sim::Truth t = rig.truth();
      const Features f = extract_both(fx, rig, renderer, std::uint64_t(x + z))[0];
      for (int o = 0; o < 2; ++o, ++n) {
        const std::string what = "b at x " + std::to_string(x) + " z " + std::to_string(z) +
                                 " object " + "ab"[o];
        if (!f.object[o].reliable) {
          EXPECT_FALSE(f.object[o].reason.empty()) << what;
          ++flagged;
          continue;
        }
        ++reliable;
        expect_accurate(t, f, o, 0, 4.0, 3.0, 0.015, 3.0, what);
      }
      if (z >= 1300.0) {  // bands apart (1300 µm > 985 µm diameter): both must be found
        EXPECT_TRUE(f.object[0].reliable && f.object[1].reliable) << "z " << z << " x " << x;
      }
    }
  }
  EXPECT_GT(flagged, n / 2);  // b's body over a's end face cannot pass unnoticed
  EXPECT_GE(reliable, 6);     // at least the separated heights
}

TEST(VisionFeatures, OtherViewSettlesIdentity) {
  // Without holders in view: b's end face left of a's in camera 1 (passed, 600 µm higher):
  // ambiguous there alone; camera 2 sees the ends facing each other, and the heights pick camera
  // 1's assignment.
  sim::RigConfig cfg = rig_config(4.0);
  sim::Rig rig(cfg);
  sim::Pose pb = cfg.objects[1].initial;
  pb.position_um = Eigen::Vector3d(-1800.0, 1500.0, 1200.0);
  rig.set_pose(1, pb);
  sim::Renderer renderer(cfg.render);
  renderer.set_holders({false});
  FeatureExtractor::Params no_holders;
  no_holders.holders_visible = false;
  FeatureExtractor fx(no_holders);
  std::array<Features, 2> f;
  for (int c = 0; c < 2; ++c) f[c] = fx.extract(renderer.render(rig, c, 4));
  ASSERT_TRUE(f[0].identity_ambiguous);
  EXPECT_FALSE(f[0].object[0].reliable);
  EXPECT_NE(f[0].object[0].reason.find("identity ambiguous"), std::string::npos);
  EXPECT_FALSE(f[1].identity_ambiguous);
  EXPECT_EQ(vision::resolve_identities(f[0], f[1], calibration(rig)), 1);
  const sim::Truth t = rig.truth();
  for (int o = 0; o < 2; ++o) {
    ASSERT_TRUE(f[0].object[o].reliable) << f[0].object[o].reason;
    expect_accurate(t, f[0], o, 0, 4.0, 2.0, 0.01, 2.0, label(0, o, 0));
  }
  vision::VerticalCalibration bad = calibration(rig);
  bad.px_per_um[1] = 0.0;
  f[0].identity_ambiguous = true;
  EXPECT_THROW(vision::resolve_identities(f[0], f[1], bad), std::invalid_argument);
}

TEST(VisionFeatures, EmptyFrameFlagsBoth) {
  cv::Mat img(2050, 2448, CV_8UC1);
  cv::randn(img, 200, 2);
  FeatureExtractor fx;
  const Features f = fx.extract(img);
  for (const auto& o : f.object) {
    EXPECT_FALSE(o.reliable);
    EXPECT_NE(o.reason.find("no dark silhouette"), std::string::npos) << o.reason;
  }
  // A rendered frame with both objects out of view (uneven background) reads the same.
  sim::RigConfig cfg = rig_config(4.0);
  sim::Rig rig(cfg);
  for (int o = 0; o < 2; ++o) {
    sim::Pose p = cfg.objects[o].initial;
    p.position_um.z() = 12000.0;
    rig.set_pose(o, p);
  }
  const Features g = fx.extract(sim::Renderer(cfg.render).render(rig, 0, 1));
  EXPECT_FALSE(g.object[0].reliable);
  EXPECT_FALSE(g.object[1].reliable);
}

TEST(VisionFeatures, FlattenedBackgroundIsOne) {
  sim::RigConfig cfg = rig_config(2.0);
  cfg.render.vignetting = 0.3;
  cfg.render.gradient = Eigen::Vector2d(0.1, -0.08);
  sim::Rig rig(cfg);
  for (int o = 0; o < 2; ++o) {
    sim::Pose p = cfg.objects[o].initial;
    p.position_um.z() = 12000.0;
    rig.set_pose(o, p);
  }
  const cv::Mat img = sim::Renderer(cfg.render).render(rig, 0, 3);
  double lo, hi;
  cv::minMaxLoc(img, &lo, &hi);
  EXPECT_GT(hi - lo, 40.0);  // the raw background is uneven
  FeatureExtractor fx;
  const cv::Mat n = fx.flatten(img);
  ASSERT_EQ(n.type(), CV_32FC1);
  cv::minMaxLoc(n, &lo, &hi);
  EXPECT_GT(lo, 0.97);
  EXPECT_LT(hi, 1.03);
}

TEST(VisionFeatures, HintFixesIdentity) {
  // Without holders in view the hint alone decides (with holders they do: HoldersDecide...).
  sim::RigConfig cfg = rig_config(4.0);
  sim::Rig rig(cfg);
  const sim::Truth t = rig.truth();
  FeatureExtractor::Params no_holders;
  no_holders.holders_visible = false;
  FeatureExtractor fx(no_holders);
  sim::Renderer renderer(cfg.render);
  renderer.set_holders({false});
  const cv::Mat img = renderer.render(rig, 1, 2);
  const Features f = fx.extract(img);
  ASSERT_TRUE(f.object[0].reliable && f.object[1].reliable);
  EXPECT_LT(f.object[0].uv.x(), f.object[1].uv.x());  // a on the left without a hint
  const Features same = fx.extract(img, &f);
  expect_accurate(t, same, 0, 1, 4.0, 2.0, 0.01, 2.0, "hint = last result, a");
  expect_accurate(t, same, 1, 1, 4.0, 2.0, 0.01, 2.0, "hint = last result, b");
  Features swapped = f;
  std::swap(swapped.object[0], swapped.object[1]);
  const Features g = fx.extract(img, &swapped);
  EXPECT_NEAR(g.object[0].uv.x(), f.object[1].uv.x(), 0.5);
  EXPECT_NEAR(g.object[1].uv.x(), f.object[0].uv.x(), 0.5);
  // A hint whose direction is reversed picks the other end of the body as the end face.
  Features flipped = f;
  flipped.object[0].alpha_rad = std::remainder(f.object[0].alpha_rad + std::numbers::pi,
                                               2 * std::numbers::pi);
  flipped.object[1].reliable = false;
  const Features h = fx.extract(img, &flipped);
  EXPECT_LT(std::cos(h.object[0].alpha_rad - f.object[0].alpha_rad), -0.99);
}

TEST(VisionFeatures, HoldersDecideIdentityWhereTheEndsPassed) {
  // The scene of OtherViewSettlesIdentity with holders drawn: camera 1 alone now tells a from b
  // (the free ends passed each other there, so the silhouettes alone could not), and a swapped
  // hint does not carry its swap along.
  sim::RigConfig cfg = rig_config(4.0);
  sim::Rig rig(cfg);
  sim::Pose pb = cfg.objects[1].initial;
  pb.position_um = Eigen::Vector3d(-1800.0, 1500.0, 1200.0);
  rig.set_pose(1, pb);
  const sim::Truth t = rig.truth();
  sim::Renderer renderer(cfg.render);
  ASSERT_TRUE(renderer.holders().draw) << "drawn by default";
  const cv::Mat img = renderer.render(rig, 0, 4);
  FeatureExtractor fx;
  const Features f = fx.extract(img);
  EXPECT_FALSE(f.identity_ambiguous);
  for (int o = 0; o < 2; ++o) {
    ASSERT_TRUE(f.object[o].reliable) << label(0, o, 0) << ": " << f.object[o].reason;
    expect_accurate(t, f, o, 0, 4.0, 2.0, 0.01, 2.0, label(0, o, 0));
  }
  Features swapped = f;
  std::swap(swapped.object[0], swapped.object[1]);
  const Features g = fx.extract(img, &swapped);
  for (int o = 0; o < 2; ++o) expect_accurate(t, g, o, 0, 4.0, 2.0, 0.01, 2.0, "swapped hint");
  // Without holders the same view is ambiguous (the test's premise).
  renderer.set_holders({false});
  FeatureExtractor::Params no_holders;
  no_holders.holders_visible = false;
  EXPECT_TRUE(FeatureExtractor(no_holders).extract(renderer.render(rig, 0, 4)).identity_ambiguous);
  EXPECT_THROW(renderer.set_holders({true, 0.0}), std::invalid_argument);
  no_holders.holder_max_radius_rel = 1.5;
  EXPECT_THROW(FeatureExtractor{no_holders}, std::invalid_argument);
}

TEST(VisionFeatures, HeldEndFoundBesideTheHolder) {
  // Separated start poses: where a held end is reported it is the far disc's centre p + L·d.
  const sim::RigConfig cfg = rig_config(4.0);
  sim::Rig rig(cfg);
  sim::SamplerConfig sc;
  sc.seed = 21;
  sim::ScenarioSampler sampler(cfg, sc);
  sim::Renderer renderer(cfg.render);
  int found = 0, n = 0;
  for (int s = 0; s < 4; ++s) {
    const sim::Scenario sn = sampler.sample();
    rig.set_pose(0, sn.start[0]);
    rig.set_pose(1, sn.start[1]);
    for (int c = 0; c < 2; ++c) {
      const FeatureExtractor fx(known_geometry(rig, c));
      const Features f = fx.extract(renderer.render(rig, c, 40 + s));
      for (int o = 0; o < 2; ++o, ++n) {
        if (!f.object[o].held_found) continue;
        ++found;
        const sim::Pose p = rig.pose(o);
        const Eigen::Vector2d far =
            rig.camera(c).project(p.position_um + rig.object(o).length_um * p.direction());
        // With the outline's depth b = R·k·|d·w| known (as V1 knows it from both views).
        const double bk = f.object[o].radius_px * std::abs(p.direction().dot(rig.camera(c).view_axis()));
        const Eigen::Vector2d dir(std::cos(f.object[o].alpha_rad), std::sin(f.object[o].alpha_rad));
        const Eigen::Vector2d held = f.object[o].held_mean_uv - bk * f.object[o].held_mean_g * dir;
        EXPECT_LT((held - far).norm(), 0.75) << label(s, o, c) << " 2-parameter fit off by "
                                            << (f.object[o].held_uv - far).norm();
      }
    }
  }
  EXPECT_GE(found, n / 2);
}

TEST(VisionFeatures, WrongFrameTypeThrows) {
  FeatureExtractor fx;
  const cv::Mat colour(100, 100, CV_8UC3, cv::Scalar(200, 200, 200));
  try {
    fx.extract(colour);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("CV_8UC1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(fx.extract(cv::Mat()), std::invalid_argument);
  EXPECT_THROW(fx.extract(cv::Mat(8, 8, CV_8UC1, cv::Scalar(0))), std::invalid_argument);
  EXPECT_THROW(fx.extract(cv::Mat(100, 100, CV_16UC1, cv::Scalar(0))), std::invalid_argument);
}

TEST(VisionFeatures, ParamsCheckedOnSet) {
  auto message = [](FeatureExtractor::Params p) {
    try {
      FeatureExtractor fx(p);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  FeatureExtractor::Params p;
  p.threshold_level = 0.9;
  EXPECT_NE(message(p).find("threshold_level must be in [0.2, 0.8]"), std::string::npos) << message(p);
  p = {};
  p.max_radius_px = 3.0;
  EXPECT_NE(message(p).find("max_radius_px"), std::string::npos) << message(p);
  p = {};
  p.line_inlier_px = 0.0;
  EXPECT_NE(message(p).find("line_inlier_px"), std::string::npos) << message(p);
  p = {};
  p.expected_radius_px[0] = 2000.0;
  EXPECT_NE(message(p).find("expected_radius_px[0]"), std::string::npos) << message(p);
  p = {};
  p.prior_alpha_rad[1] = std::nan("");
  EXPECT_NE(message(p).find("prior_alpha_rad[1]"), std::string::npos) << message(p);
  FeatureExtractor fx;
  p = {};
  p.ransac_iterations = 5;
  EXPECT_THROW(fx.set_params(p), std::invalid_argument);
  EXPECT_EQ(fx.params().ransac_iterations, FeatureExtractor::Params{}.ransac_iterations);
}
