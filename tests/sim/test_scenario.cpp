#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <limits>
#include <numbers>

#include "neuroservo/sim/camera.hpp"
#include "neuroservo/sim/scenario.hpp"

using namespace neuroservo::sim;

namespace {
bool same(const Pose& a, const Pose& b) {
  return a.position_um == b.position_um && a.yaw_rad == b.yaw_rad && a.pitch_rad == b.pitch_rad;
}
}  // namespace

TEST(SimScenario, SameSeedSameSequence) {
  const RigConfig rig;
  SamplerConfig c;
  c.seed = 42;
  ScenarioSampler s1(rig, c), s2(rig, c);
  c.seed = 43;
  ScenarioSampler s3(rig, c);
  bool any_diff = false;
  for (int i = 0; i < 5; ++i) {
    const Scenario a = s1.sample(), b = s2.sample(), d = s3.sample();
    for (int o = 0; o < 2; ++o) {
      EXPECT_TRUE(same(a.start[o], b.start[o]));
      EXPECT_TRUE(same(a.goal[o], b.goal[o]));
      any_diff = any_diff || !same(a.start[o], d.start[o]);
    }
  }
  EXPECT_TRUE(any_diff);
}

TEST(SimScenario, SamplesAreValidAndMostlyCrossing) {
  const RigConfig rig;
  SamplerConfig c;
  c.seed = 7;
  ScenarioSampler s(rig, c);
  const Camera cams[2] = {Camera(rig.cameras[0]), Camera(rig.cameras[1])};
  const int n = 60;
  int crossing = 0;
  for (int i = 0; i < n; ++i) {
    const Scenario sc = s.sample();
    crossing += sc.crossing;
    EXPECT_EQ(sc.crossing, sc.min_path_gap_um < c.s_T_um);
    EXPECT_GE(s.gap(sc.start[0], sc.start[1]), c.min_clearance_um);
    EXPECT_GE(s.gap(sc.goal[0], sc.goal[1]), c.min_clearance_um);
    for (int o = 0; o < 2; ++o) {
      for (const Pose* p : {&sc.start[o], &sc.goal[o]}) {
        EXPECT_TRUE(s.in_view(o, *p));
        EXPECT_TRUE(s.in_limits(*p));
        // Independent check: both ends of the axis project inside both images, α is defined.
        for (const Camera& cam : cams) {
          EXPECT_TRUE(cam.in_image(cam.project(p->position_um)));
          EXPECT_TRUE(cam.in_image(cam.project(p->position_um + 6000.0 * p->direction())));
          EXPECT_TRUE(cam.alpha(p->direction()).has_value());
        }
        EXPECT_NO_THROW(Rig(rig).set_pose(o, *p));
      }
      EXPECT_GE((sc.goal[o].position_um - sc.start[o].position_um).norm(), c.min_travel_um);
    }
  }
  EXPECT_GE(crossing, int(0.65 * n));  // crossing_fraction 0.8 (plus chance crossings)
}

TEST(SimScenario, CrossingFractionControlsIntrusion) {
  const RigConfig rig;
  SamplerConfig c;
  c.crossing_fraction = 1.0;
  ScenarioSampler all(rig, c);
  for (int i = 0; i < 20; ++i) EXPECT_TRUE(all.sample().crossing);
}

TEST(SimScenario, CapsuleGapIsConservative) {
  const RigConfig rig;
  ScenarioSampler s(rig);
  Pose a, b;
  a.position_um = {0, 0, 0};
  a.yaw_rad = 0.0;  // along +x
  b.position_um = {1000, 0, 2000};
  b.yaw_rad = 0.5;
  // Parallel-offset case with a known cylinder distance: b above a by 2000 µm, both horizontal.
  EXPECT_NEAR(s.gap(a, b), 2000 - 2 * 492.5, 1e-9);
  // Hook replaces the bound.
  s.set_closest_distance([](const auto&, const auto&) {
    ClosestDistance d;
    d.r = 1234.0;
    return std::optional<ClosestDistance>(d);
  });
  EXPECT_EQ(s.gap(a, b), 1234.0);
}

TEST(SimScenario, ConfigChecked) {
  const RigConfig rig;
  SamplerConfig c;
  c.crossing_fraction = 1.5;
  try {
    ScenarioSampler s(rig, c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("crossing_fraction must be in [0, 1]"), std::string::npos)
        << e.what();
  }
  c = SamplerConfig{};
  c.pitch_max_rad = 1.45;  // beyond the pitch travel
  EXPECT_THROW(ScenarioSampler(rig, c), std::invalid_argument);
  c = SamplerConfig{};
  c.max_attempts = 3;
  c.workspace_half_extent_um = Eigen::Vector3d(1, 1, 1);  // no room for two objects
  ScenarioSampler s(rig, c);
  EXPECT_THROW(s.sample(), std::runtime_error);
}

namespace {
SamplerConfig sampler_from_yaml(const std::string& yaml) {
  auto cfg = neuroservo::io::ConfigReader::from_string(yaml, "scenario.yaml");
  return read_sampler_config(cfg);
}
}  // namespace

TEST(SimScenario, ConfigFromYaml) {
  const SamplerConfig c =
      sampler_from_yaml("{seed: 99, crossing_fraction: 0.5, workspace_half_extent_um: [1, 2, 3]}");
  EXPECT_EQ(c.seed, 99u);
  EXPECT_EQ(c.crossing_fraction, 0.5);
  EXPECT_EQ(c.workspace_half_extent_um.z(), 3.0);
  EXPECT_EQ(c.min_clearance_um, 500.0);  // default kept
  auto error_of = [](const char* y) {
    try {
      sampler_from_yaml(y);
    } catch (const neuroservo::io::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error_of("{seeds: 1}").find("unknown key(s) 'seeds'; allowed keys: seed,"),
            std::string::npos);
  EXPECT_NE(error_of("{path_samples: 1}").find("scenario.yaml: key 'path_samples' must be in [2, 100000]"),
            std::string::npos);
  EXPECT_NE(error_of("{yaw_center_rad: [1]}").find("key 'yaw_center_rad' must be a list of 2 numbers"),
            std::string::npos);
}

// Two horizontal objects on one line along x, tips 500 µm apart (a's face at x = 0 looking +x,
// b's at x = −500 looking −x), 2000 µm apart in y. Camera 1 (along +y) sees both faces edge-on,
// 500 µm apart along u; camera 2 (along −x) sees the faces as discs 2000 µm apart: the clearance
// is 500 µm · k in camera 1.
TEST(SimScenario, EndFaceClearanceMeasuresTheHiddenFace) {
  const RigConfig rig;
  ScenarioSampler s(rig);
  const double k = Camera(rig.cameras[0]).px_per_um();
  Pose a, b;
  a.position_um = {0, 0, 0};
  a.yaw_rad = 0.0;
  b.position_um = {-500, 2000, 0};
  b.yaw_rad = std::numbers::pi;
  EXPECT_NEAR(s.end_face_clearance(a, b), 500.0 * k, 0.5);
  EXPECT_NEAR(s.end_face_clearance(b, a), 500.0 * k, 0.5) << "symmetric in the objects";
  b.position_um.x() = 100;  // b's body now covers a's end face in camera 1 (b in front of it)
  EXPECT_EQ(s.end_face_clearance(a, b), 0.0);
  b.position_um = {-500, 2000, 3000};  // far above: clear in both views
  EXPECT_GT(s.end_face_clearance(a, b), 2000.0 * k);
}

TEST(SimScenario, StartAndGoalEndFacesClearOfTheOtherSilhouette) {
  RigConfig rig;
  for (auto& cam : rig.cameras) cam.downscale = 4.0;  // the teacher loop's frames
  SamplerConfig c;
  c.seed = 11;
  ASSERT_GT(c.end_face_clear_px, 0.0) << "on by default";
  ScenarioSampler on(rig, c);
  for (int i = 0; i < 40; ++i) {
    const Scenario sc = on.sample();
    EXPECT_GE(on.end_face_clearance(sc.start[0], sc.start[1]), c.end_face_clear_px);
    EXPECT_GE(on.end_face_clearance(sc.goal[0], sc.goal[1]), c.end_face_clear_px);
  }
  // Off: the same draws include hidden or nearly hidden end faces, so the check does reject.
  c.end_face_clear_px = 0.0;
  ScenarioSampler off(rig, c);
  int close = 0;
  for (int i = 0; i < 40; ++i) {
    const Scenario sc = off.sample();
    close += off.end_face_clearance(sc.start[0], sc.start[1]) < 10.0 ||
             off.end_face_clearance(sc.goal[0], sc.goal[1]) < 10.0;
  }
  EXPECT_GT(close, 0);
}

TEST(SimScenario, EndFaceClearFromYamlAndChecked) {
  EXPECT_EQ(sampler_from_yaml("{end_face_clear_px: 0}").end_face_clear_px, 0.0);
  EXPECT_EQ(sampler_from_yaml("{end_face_clear_px: 12.5}").end_face_clear_px, 12.5);
  try {
    sampler_from_yaml("{end_face_clear_px: -1}");
    FAIL();
  } catch (const neuroservo::io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("key 'end_face_clear_px' must be >= 0"), std::string::npos)
        << e.what();
  }
}
