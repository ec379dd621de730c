#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "neuroservo/sim/config.hpp"
#include "../support/config_error.hpp"

using namespace neuroservo::sim;
namespace io = neuroservo::io;

namespace {
RigConfig from_yaml(const std::string& yaml) {
  return neuroservo::test::load(read_rig_config, yaml, "rig.yaml");
}
std::string error_of(const std::string& yaml) {
  return neuroservo::test::config_error([&] { from_yaml(yaml); });
}
}  // namespace

TEST(SimConfig, EmptyYamlGivesValidDefaults) {
  const RigConfig c = from_yaml("");
  EXPECT_NO_THROW(validate(c));
  EXPECT_EQ(c.objects[0].radius_um, 492.5);
  EXPECT_EQ(c.objects[0].length_um, 6000.0);
  EXPECT_EQ(c.cameras[0].magnification, 0.7);
}

TEST(SimConfig, ReadsEveryGroup) {
  const RigConfig c = from_yaml(R"(
cameras:
  - {magnification: 2.0, downscale: 4, look_at_um: [1, 2, 3], focal_offset_um: 50}
  - {view_azimuth_rad: 3.0, principal_point_px: [10, 20], depth_of_field_um: .inf}
objects:
  - {radius_um: 400, length_um: .inf, initial: {position_um: [0, 0, 100], yaw_rad: 0.1}}
  - {held: end_face, initial: {pitch_rad: -0.2}}
axes: {translation_time_constant_s: 0.1, translation_min_um: [-1000, -1000, -1000]}
render: {supersample: 8, noise_sigma_dn: 0, gradient: [0.1, 0.0], draw_end_faces: false}
)");
  EXPECT_EQ(c.cameras[0].magnification, 2.0);
  EXPECT_EQ(c.cameras[0].downscale, 4.0);
  EXPECT_EQ(c.cameras[0].look_at_um, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(c.cameras[0].focal_offset_um, 50.0);
  EXPECT_EQ(c.cameras[1].view_azimuth_rad, 3.0);
  ASSERT_TRUE(c.cameras[1].principal_point_px.has_value());
  EXPECT_EQ(c.cameras[1].principal_point_px->y(), 20.0);
  EXPECT_TRUE(std::isinf(c.cameras[1].depth_of_field_um));
  EXPECT_TRUE(std::isinf(c.objects[0].length_um));
  EXPECT_EQ(c.objects[0].initial.position_um.z(), 100.0);
  EXPECT_EQ(c.objects[0].initial.yaw_rad, 0.1);
  EXPECT_EQ(c.objects[1].held, HeldEnd::end_face);
  EXPECT_EQ(c.objects[1].initial.pitch_rad, -0.2);
  EXPECT_EQ(c.objects[1].initial.yaw_rad, 0.25 * std::numbers::pi);  // default kept
  EXPECT_EQ(c.axes.translation_time_constant_s, 0.1);
  EXPECT_EQ(c.axes.translation_min_um.x(), -1000.0);
  EXPECT_EQ(c.render.supersample, 8);
  EXPECT_FALSE(c.render.draw_end_faces);
}

TEST(SimConfig, UnknownKeysRejectedWithAllowedList) {
  const std::string e = error_of("cameras: [{zoom: 2}, {}]");
  EXPECT_NE(e.find("rig.yaml: unknown key(s) 'cameras[0].zoom'"), std::string::npos) << e;
  EXPECT_NE(e.find("allowed keys: view_azimuth_rad, magnification"), std::string::npos) << e;
  EXPECT_NE(error_of("lights: 1").find("unknown key(s) 'lights'"), std::string::npos);
  EXPECT_NE(error_of("objects: [{initial: {roll_rad: 1}}, {}]")
                .find("unknown key(s) 'objects[0].initial.roll_rad'"),
            std::string::npos);
}

TEST(SimConfig, BadValuesNameKeyAndRange) {
  std::string e = error_of("cameras: [{}, {magnification: 5}]");
  EXPECT_NE(e.find("rig.yaml: key 'cameras[1].magnification' must be in [0.7, 4.5], got 5"), std::string::npos) << e;
  e = error_of("render: {supersample: two}");
  EXPECT_NE(e.find("key 'render.supersample' must be an integer, got 'two'"), std::string::npos) << e;
  e = error_of("objects: [{held: middle}, {}]");
  EXPECT_NE(e.find("key 'objects[0].held' must be one of [far_end, end_face]"), std::string::npos) << e;
  e = error_of("objects: [{held: end_face, length_um: .inf}, {}]");
  EXPECT_NE(e.find("key 'objects[0].held' must be far_end for a semi-infinite object"), std::string::npos)
      << e;
  e = error_of("cameras: [{}]");
  EXPECT_NE(e.find("key 'cameras' must be a list of exactly 2 maps"), std::string::npos) << e;
  e = error_of("axes: {pitch_min_rad: 0.5, pitch_max_rad: 0.4}");
  EXPECT_NE(e.find("key 'axes.pitch_min_rad' must be < pitch_max_rad"), std::string::npos) << e;
  e = error_of("cameras: [{look_at_um: [1, 2]}, {}]");
  EXPECT_NE(e.find("key 'cameras[0].look_at_um' must be a list of 3 numbers"), std::string::npos) << e;
  e = error_of("render: {vignetting: 1.0}");
  EXPECT_NE(e.find("key 'render.vignetting' must be in [0, 1)"), std::string::npos) << e;
  e = error_of("objects: [{initial: {position_um: [20000, 0, 0]}}, {}]");
  EXPECT_NE(e.find("key 'objects[0].initial.position_um[0]' must be in [-12500, 12500]"),
            std::string::npos)
      << e;
}

TEST(SimConfig, ErrorsNameTheKeyPathUnderTheRigSection) {
  auto cfg = io::ConfigReader::from_string("rig: {render: {max_blur_levels: 17}}\n", "svc.yaml");
  auto rig = cfg.section("rig");
  try {
    read_rig_config(rig);
    FAIL();
  } catch (const io::ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), "svc.yaml: key 'rig.render.max_blur_levels' must be in [1, 16], got 17");
  }
}

// One declaration, two users: validate() refuses a value with the same range the reader names.
TEST(SimConfig, ValidateEnforcesTheDeclaredRanges) {
  auto problem_of = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const io::ParamError& e) {
      return e.problem();
    }
    return std::string();
  };
  CameraConfig cam;
  cam.magnification = 5;
  const auto& mag = CameraConfig::table().spec<double>("magnification");
  EXPECT_EQ(problem_of([&] { validate(cam); }), mag.range.violation(5));
  EXPECT_NE(error_of("cameras: [{magnification: 5}, {}]").find(mag.range.violation(5)), std::string::npos);
  RenderConfig r;
  r.supersample = 0;
  const auto& ss = RenderConfig::table().spec<int>("supersample");
  EXPECT_EQ(problem_of([&] { validate(r); }), ss.range.violation(0, true));
  EXPECT_NE(error_of("render: {supersample: 0}").find(ss.range.violation(0, true)), std::string::npos);
  AxesConfig a;
  a.pitch_max_rad = 2.0;
  const auto& pitch = AxesConfig::table().spec<double>("pitch_max_rad");
  EXPECT_EQ(problem_of([&] { validate(a); }), pitch.range.violation(2.0));
  ObjectConfig o;
  o.radius_um = -1;
  EXPECT_EQ(problem_of([&] { validate(o, AxesConfig{}); }),
            ObjectConfig::table().spec<double>("radius_um").range.violation(-1));
  EXPECT_NO_THROW(validate(RigConfig{}));
}
