#include "neuroservo/sim/config.hpp"

#include <cmath>
#include <stdexcept>

namespace neuroservo::sim {

Eigen::Vector3d Pose::direction() const {
  const double cp = std::cos(pitch_rad);
  return {cp * std::cos(yaw_rad), cp * std::sin(yaw_rad), std::sin(pitch_rad)};
}

std::array<CameraConfig, 2> RigConfig::default_cameras() {
  std::array<CameraConfig, 2> c;
  c[0].view_azimuth_rad = std::numbers::pi / 2;  // camera 1 looks along +y
  c[1].view_azimuth_rad = std::numbers::pi;      // camera 2 looks along −x
  return c;
}

std::array<ObjectConfig, 2> RigConfig::default_objects() {
  std::array<ObjectConfig, 2> o;
  o[0].initial.position_um = Eigen::Vector3d(-700.0, -700.0, 0.0);
  o[0].initial.yaw_rad = -0.75 * std::numbers::pi;
  o[1].initial.position_um = Eigen::Vector3d(700.0, 700.0, 0.0);
  o[1].initial.yaw_rad = 0.25 * std::numbers::pi;
  return o;
}

namespace {

using io::format_number;
constexpr double kPi = std::numbers::pi;

[[noreturn]] void fail(const std::string& name, const std::string& what, const std::string& got) {
  throw io::ParamError(name, "must be " + what + ", got " + got);
}

std::string idx_of(int i) {
  std::string s(1, '[');
  s += std::to_string(i);
  s += ']';
  return s;
}

}  // namespace

const io::Table<CameraConfig>& CameraConfig::table() {
  using C = CameraConfig;
  static const io::Table<C> t{
      "CameraConfig",
      {{&C::view_azimuth_rad, {"view_azimuth_rad", io::finite(), "rad",
                               "azimuth of the viewing direction, from +x towards +y"}},
       {&C::magnification, {"magnification", io::in(kMinMagnification, kMaxMagnification), "",
                            "optical magnification M (Navitar Zoom 6000)"}},
       {&C::pixel_pitch_um, {"pixel_pitch_um", io::positive(), "µm", "sensor pixel pitch"}},
       {&C::sensor_width_px, {"sensor_width_px", io::in(1, 65536), "px", "full-resolution width"}},
       {&C::sensor_height_px, {"sensor_height_px", io::in(1, 65536), "px",
                               "full-resolution height"}},
       {&C::downscale, {"downscale", io::in(1, 64), "", "binning: output pixel width in sensor pixels"}},
       {&C::look_at_um, {"look_at_um", io::finite(), "µm",
                         "world point at the principal point [x, y, z]"}},
       {&C::principal_point_px, {"principal_point_px", io::finite(), "px",
                                 "principal point [u, v] in output pixels (unset: image centre)"}},
       {&C::focal_offset_um, {"focal_offset_um", io::finite(), "µm",
                              "depth of the focal plane along the view axis from look_at_um"}},
       {&C::depth_of_field_um, {"depth_of_field_um", io::positive().or_infinite(), "µm",
                                "depth of field (.inf: no defocus)"}}}};
  return t;
}

const io::Table<ObjectConfig>& ObjectConfig::table() {
  using O = ObjectConfig;
  static const io::Table<O> t{
      "ObjectConfig",
      {{&O::radius_um, {"radius_um", io::positive(), "µm", "cylinder radius R"}},
       {&O::length_um, {"length_um", io::positive().or_infinite(), "µm",
                        "cylinder length L (.inf: the paper's semi-infinite model)"}},
       {&O::held, {"held", {"far_end", "end_face"},
                   "which end the manipulator holds (end_face needs a finite length)"}},
       {[](O& o) -> Eigen::Vector3d& { return o.initial.position_um; },
        {"position_um", io::finite(), "µm", "start position of the end-face centre [x, y, z]"},
        "initial"},
       {[](O& o) -> double& { return o.initial.yaw_rad; },
        {"yaw_rad", io::finite(), "rad", "start yaw of the axis (within the yaw travel)"}, "initial"},
       {[](O& o) -> double& { return o.initial.pitch_rad; },
        {"pitch_rad", io::finite(), "rad", "start pitch of the axis (within the pitch travel)"},
        "initial"}}};
  return t;
}

const io::Table<AxesConfig>& AxesConfig::table() {
  using A = AxesConfig;
  const io::Range pitch = io::in(-kPi / 2, kPi / 2);
  static const io::Table<A> t{
      "AxesConfig",
      {{&A::translation_time_constant_s, {"translation_time_constant_s", io::positive(), "s",
                                          "time constant of the translation stages"}},
       {&A::rotation_time_constant_s, {"rotation_time_constant_s", io::positive(), "s",
                                       "time constant of the rotation stages"}},
       {&A::translation_min_um, {"translation_min_um", io::finite(), "µm",
                                 "travel of the end-face centre, lower limit [x, y, z]"}},
       {&A::translation_max_um, {"translation_max_um", io::finite(), "µm",
                                 "travel of the end-face centre, upper limit [x, y, z]"}},
       {&A::yaw_min_rad, {"yaw_min_rad", io::finite(), "rad", "yaw travel, lower limit"}},
       {&A::yaw_max_rad, {"yaw_max_rad", io::finite(), "rad", "yaw travel, upper limit"}},
       {&A::pitch_min_rad, {"pitch_min_rad", pitch, "rad", "pitch travel, lower limit"}},
       {&A::pitch_max_rad, {"pitch_max_rad", pitch, "rad", "pitch travel, upper limit"}}}};
  return t;
}

const io::Table<RenderConfig>& RenderConfig::table() {
  using R = RenderConfig;
  static const io::Table<R> t{
      "RenderConfig",
      {{&R::supersample, {"supersample", io::in(1, 16), "", "supersampling factor of the silhouettes"}},
       {&R::background_dn, {"background_dn", io::in(0, 255, true), "DN",
                            "backlight level at the image centre"}},
       {&R::vignetting, {"vignetting", io::in(0, 1, false, true), "",
                         "relative darkening at the image corners"}},
       {&R::gradient, {"gradient", io::finite(), "",
                       "illumination gradient to the right and bottom edges [gx, gy]"}},
       {&R::body_transmission, {"body_transmission", io::in(0, 1), "",
                                "fraction of the backlight passing the body"}},
       {&R::end_face_transmission, {"end_face_transmission", io::in(0, 1), "",
                                    "fraction passing where an end face is seen"}},
       {&R::draw_end_faces, {"draw_end_faces", "draw visible end faces in their own grey"}},
       {&R::noise_sigma_dn, {"noise_sigma_dn", io::non_negative(), "DN", "Gaussian sensor noise σ"}},
       {&R::psf_sigma_px, {"psf_sigma_px", io::non_negative(), "px",
                           "in-focus optical blur σ in sensor pixels"}},
       {&R::max_blur_levels, {"max_blur_levels", io::in(1, 16), "",
                              "blur levels a body's depth range is split into"}}}};
  return t;
}

void validate(const CameraConfig& c, const std::string& n) { CameraConfig::table().check(c, n); }

void validate(const AxesConfig& a, const std::string& n) {
  AxesConfig::table().check(a, n);
  for (int i = 0; i < 3; ++i) {
    const std::string idx = idx_of(i);
    if (!(a.translation_min_um[i] < a.translation_max_um[i])) {
      fail(n + ".translation_min_um" + idx, "< translation_max_um" + idx + " (" +
           format_number(a.translation_max_um[i]) + ")", format_number(a.translation_min_um[i]));
    }
  }
  if (!(a.yaw_min_rad < a.yaw_max_rad)) {
    fail(n + ".yaw_min_rad", "< yaw_max_rad (" + format_number(a.yaw_max_rad) + ")",
         format_number(a.yaw_min_rad));
  }
  if (!(a.pitch_min_rad < a.pitch_max_rad)) {
    fail(n + ".pitch_min_rad", "< pitch_max_rad (" + format_number(a.pitch_max_rad) + ")",
         format_number(a.pitch_min_rad));
  }
}

void validate(const ObjectConfig& o, const AxesConfig& axes, const std::string& n) {
  ObjectConfig::table().check(o, n);
  if (o.held == HeldEnd::end_face && !std::isfinite(o.length_um)) {
    fail(n + ".held", "far_end for a semi-infinite object (length_um = inf)", "end_face");
  }
  // Within the travel: ranges that depend on the axes, so not part of the declaration.
  const auto& p = o.initial;
  for (int i = 0; i < 3; ++i) {
    const io::Range travel = io::in(axes.translation_min_um[i], axes.translation_max_um[i]);
    if (!travel.contains(p.position_um[i]))
      throw io::ParamError(n + ".initial.position_um" + idx_of(i), travel.violation(p.position_um[i]));
  }
  const io::Range yaw = io::in(axes.yaw_min_rad, axes.yaw_max_rad);
  if (!yaw.contains(p.yaw_rad)) throw io::ParamError(n + ".initial.yaw_rad", yaw.violation(p.yaw_rad));
  const io::Range pitch = io::in(axes.pitch_min_rad, axes.pitch_max_rad);
  if (!pitch.contains(p.pitch_rad))
    throw io::ParamError(n + ".initial.pitch_rad", pitch.violation(p.pitch_rad));
}

void validate(const RenderConfig& r, const std::string& n) {
  RenderConfig::table().check(r, n);
  if (!(std::abs(r.gradient.x()) + std::abs(r.gradient.y()) + r.vignetting < 1.0)) {
    fail(n + ".gradient", "such that |gx| + |gy| + vignetting < 1",
         "[" + format_number(r.gradient.x()) + ", " + format_number(r.gradient.y()) + "]");
  }
}

void validate(const RigConfig& r, const std::string& prefix) {
  validate(r.axes, io::join_key(prefix, "axes"));
  for (int i = 0; i < 2; ++i) {
    validate(r.cameras[i], io::join_key(prefix, "cameras" + idx_of(i)));
    validate(r.objects[i], r.axes, io::join_key(prefix, "objects" + idx_of(i)));
  }
  validate(r.render, io::join_key(prefix, "render"));
}

RigConfig read_rig_config(io::ConfigReader& cfg) {
  RigConfig r;
  auto cameras = cfg.list("cameras", true, 2);
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    CameraConfig::table().read(cameras[i], r.cameras[i]);
    cameras[i].finish();
  }
  auto objects = cfg.list("objects", true, 2);
  for (std::size_t i = 0; i < objects.size(); ++i) {
    ObjectConfig::table().read(objects[i], r.objects[i]);
    objects[i].finish();
  }
  auto axes = cfg.section("axes");
  AxesConfig::table().read(axes, r.axes);
  axes.finish();
  auto render = cfg.section("render");
  RenderConfig::table().read(render, r.render);
  render.finish();
  cfg.finish();
  cfg.check([&](const std::string& owner) { validate(r, owner); });
  return r;
}

}  // namespace neuroservo::sim
