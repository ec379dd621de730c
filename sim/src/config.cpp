#include "neuroservo/sim/config.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>
#include <vector>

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

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

[[noreturn]] void fail(const std::string& name, const std::string& what, const std::string& got) {
  throw std::invalid_argument(name + " must be " + what + ", got " + got);
}

void finite(double v, const std::string& name) {
  if (!std::isfinite(v)) fail(name, "finite", num(v));
}
void in_range(double v, double lo, double hi, const std::string& name) {
  if (!(v >= lo && v <= hi)) fail(name, "in [" + num(lo) + ", " + num(hi) + "]", num(v));
}
/// "[i]" built by appending: GCC 12 warns falsely (-Wrestrict, PR 105329) on "[" + to_string(i).
std::string idx_of(int i) {
  std::string s(1, '[');
  s += std::to_string(i);
  s += ']';
  return s;
}
void positive(double v, const std::string& name) {
  if (!(v > 0.0)) fail(name, "> 0", num(v));
}

}  // namespace

void validate(const CameraConfig& c, const std::string& n) {
  finite(c.view_azimuth_rad, n + ".view_azimuth_rad");
  in_range(c.magnification, kMinMagnification, kMaxMagnification, n + ".magnification");
  positive(c.pixel_pitch_um, n + ".pixel_pitch_um");
  finite(c.pixel_pitch_um, n + ".pixel_pitch_um");
  in_range(c.sensor_width_px, 1, 65536, n + ".sensor_width_px");
  in_range(c.sensor_height_px, 1, 65536, n + ".sensor_height_px");
  in_range(c.downscale, 1.0, 64.0, n + ".downscale");
  for (int i = 0; i < 3; ++i) finite(c.look_at_um[i], n + ".look_at_um[" + std::to_string(i) + "]");
  if (c.principal_point_px) {
    for (int i = 0; i < 2; ++i) {
      finite((*c.principal_point_px)[i], n + ".principal_point_px[" + std::to_string(i) + "]");
    }
  }
  finite(c.focal_offset_um, n + ".focal_offset_um");
  if (!(c.depth_of_field_um > 0.0)) {
    fail(n + ".depth_of_field_um", "> 0 (or .inf for no defocus)", num(c.depth_of_field_um));
  }
}

void validate(const AxesConfig& a, const std::string& n) {
  positive(a.translation_time_constant_s, n + ".translation_time_constant_s");
  finite(a.translation_time_constant_s, n + ".translation_time_constant_s");
  positive(a.rotation_time_constant_s, n + ".rotation_time_constant_s");
  finite(a.rotation_time_constant_s, n + ".rotation_time_constant_s");
  for (int i = 0; i < 3; ++i) {
    const std::string idx = idx_of(i);
    finite(a.translation_min_um[i], n + ".translation_min_um" + idx);
    finite(a.translation_max_um[i], n + ".translation_max_um" + idx);
    if (!(a.translation_min_um[i] < a.translation_max_um[i])) {
      fail(n + ".translation_min_um" + idx, "< translation_max_um" + idx + " (" +
           num(a.translation_max_um[i]) + ")", num(a.translation_min_um[i]));
    }
  }
  finite(a.yaw_min_rad, n + ".yaw_min_rad");
  finite(a.yaw_max_rad, n + ".yaw_max_rad");
  if (!(a.yaw_min_rad < a.yaw_max_rad)) {
    fail(n + ".yaw_min_rad", "< yaw_max_rad (" + num(a.yaw_max_rad) + ")", num(a.yaw_min_rad));
  }
  in_range(a.pitch_min_rad, -std::numbers::pi / 2, std::numbers::pi / 2, n + ".pitch_min_rad");
  in_range(a.pitch_max_rad, -std::numbers::pi / 2, std::numbers::pi / 2, n + ".pitch_max_rad");
  if (!(a.pitch_min_rad < a.pitch_max_rad)) {
    fail(n + ".pitch_min_rad", "< pitch_max_rad (" + num(a.pitch_max_rad) + ")",
         num(a.pitch_min_rad));
  }
}

void validate(const ObjectConfig& o, const AxesConfig& axes, const std::string& n) {
  positive(o.radius_um, n + ".radius_um");
  finite(o.radius_um, n + ".radius_um");
  positive(o.length_um, n + ".length_um");
  if (o.held == HeldEnd::end_face && !std::isfinite(o.length_um)) {
    fail(n + ".held", "far_end for a semi-infinite object (length_um = inf)", "end_face");
  }
  const auto& p = o.initial;
  for (int i = 0; i < 3; ++i) {
    in_range(p.position_um[i], axes.translation_min_um[i], axes.translation_max_um[i],
             n + ".initial.position_um[" + std::to_string(i) + "]");
  }
  in_range(p.yaw_rad, axes.yaw_min_rad, axes.yaw_max_rad, n + ".initial.yaw_rad");
  in_range(p.pitch_rad, axes.pitch_min_rad, axes.pitch_max_rad, n + ".initial.pitch_rad");
}

void validate(const RenderConfig& r, const std::string& n) {
  in_range(r.supersample, 1, 16, n + ".supersample");
  if (!(r.background_dn > 0.0 && r.background_dn <= 255.0)) {
    fail(n + ".background_dn", "in (0, 255]", num(r.background_dn));
  }
  if (!(r.vignetting >= 0.0 && r.vignetting < 1.0)) {
    fail(n + ".vignetting", "in [0, 1)", num(r.vignetting));
  }
  finite(r.gradient.x(), n + ".gradient[0]");
  finite(r.gradient.y(), n + ".gradient[1]");
  if (!(std::abs(r.gradient.x()) + std::abs(r.gradient.y()) + r.vignetting < 1.0)) {
    fail(n + ".gradient", "such that |gx| + |gy| + vignetting < 1",
         "[" + num(r.gradient.x()) + ", " + num(r.gradient.y()) + "]");
  }
  in_range(r.body_transmission, 0.0, 1.0, n + ".body_transmission");
  in_range(r.end_face_transmission, 0.0, 1.0, n + ".end_face_transmission");
  if (!(r.noise_sigma_dn >= 0.0) || !std::isfinite(r.noise_sigma_dn)) {
    fail(n + ".noise_sigma_dn", ">= 0 and finite", num(r.noise_sigma_dn));
  }
  if (!(r.psf_sigma_px >= 0.0) || !std::isfinite(r.psf_sigma_px)) {
    fail(n + ".psf_sigma_px", ">= 0 and finite", num(r.psf_sigma_px));
  }
  in_range(r.max_blur_levels, 1, 16, n + ".max_blur_levels");
}

void validate(const RigConfig& r) {
  validate(r.axes, "axes");
  for (int i = 0; i < 2; ++i) {
    validate(r.cameras[i], "cameras[" + std::to_string(i) + "]");
    validate(r.objects[i], r.axes, "objects[" + std::to_string(i) + "]");
  }
  validate(r.render, "render");
}

// ---------------------------------------------------------------------------------------------
// YAML

namespace {

/// Rejects keys not in `allowed`, naming the full path and the allowed set.
void check_keys(const YAML::Node& map, const std::string& path,
                const std::vector<std::string>& allowed) {
  if (!map.IsMap()) {
    throw std::invalid_argument((path.empty() ? std::string("rig config") : path) +
                                " must be a map");
  }
  for (const auto& kv : map) {
    const auto key = kv.first.as<std::string>();
    bool ok = false;
    for (const auto& a : allowed) ok = ok || a == key;
    if (!ok) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw std::invalid_argument("unknown key '" + (path.empty() ? "" : path + ".") + key +
                                  "'; allowed keys: " + list);
    }
  }
}

std::string join(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

template <class T>
void read(const YAML::Node& map, const std::string& path, const std::string& key, T& out,
          const char* type) {
  const YAML::Node v = map[key];
  if (!v) return;
  try {
    out = v.as<T>();
  } catch (const YAML::Exception&) {
    throw std::invalid_argument(join(path, key) + " must be " + type);
  }
}

void read_double(const YAML::Node& m, const std::string& p, const std::string& k, double& out) {
  read(m, p, k, out, "a number");
}
void read_int(const YAML::Node& m, const std::string& p, const std::string& k, int& out) {
  read(m, p, k, out, "an integer");
}

template <int N>
void read_vec(const YAML::Node& map, const std::string& path, const std::string& key,
              Eigen::Matrix<double, N, 1>& out) {
  const YAML::Node v = map[key];
  if (!v) return;
  const std::string what = "a sequence of " + std::to_string(N) + " numbers";
  if (!v.IsSequence() || v.size() != static_cast<std::size_t>(N)) {
    throw std::invalid_argument(join(path, key) + " must be " + what);
  }
  for (int i = 0; i < N; ++i) {
    try {
      out[i] = v[i].as<double>();
    } catch (const YAML::Exception&) {
      throw std::invalid_argument(join(path, key) + " must be " + what);
    }
  }
}

void read_camera(const YAML::Node& n, const std::string& p, CameraConfig& c) {
  check_keys(n, p,
             {"view_azimuth_rad", "magnification", "pixel_pitch_um", "sensor_width_px",
              "sensor_height_px", "downscale", "look_at_um", "principal_point_px",
              "focal_offset_um", "depth_of_field_um"});
  read_double(n, p, "view_azimuth_rad", c.view_azimuth_rad);
  read_double(n, p, "magnification", c.magnification);
  read_double(n, p, "pixel_pitch_um", c.pixel_pitch_um);
  read_int(n, p, "sensor_width_px", c.sensor_width_px);
  read_int(n, p, "sensor_height_px", c.sensor_height_px);
  read_double(n, p, "downscale", c.downscale);
  read_vec<3>(n, p, "look_at_um", c.look_at_um);
  if (n["principal_point_px"]) {
    Eigen::Vector2d pp = Eigen::Vector2d::Zero();
    read_vec<2>(n, p, "principal_point_px", pp);
    c.principal_point_px = pp;
  }
  read_double(n, p, "focal_offset_um", c.focal_offset_um);
  read_double(n, p, "depth_of_field_um", c.depth_of_field_um);
}

void read_object(const YAML::Node& n, const std::string& p, ObjectConfig& o) {
  check_keys(n, p, {"radius_um", "length_um", "held", "initial"});
  read_double(n, p, "radius_um", o.radius_um);
  read_double(n, p, "length_um", o.length_um);
  if (n["held"]) {
    std::string h;
    read(n, p, "held", h, "a string");
    if (h == "far_end") {
      o.held = HeldEnd::far_end;
    } else if (h == "end_face") {
      o.held = HeldEnd::end_face;
    } else {
      throw std::invalid_argument(join(p, "held") + " must be one of far_end, end_face, got '" +
                                  h + "'");
    }
  }
  if (const YAML::Node init = n["initial"]) {
    const std::string ip = join(p, "initial");
    check_keys(init, ip, {"position_um", "yaw_rad", "pitch_rad"});
    read_vec<3>(init, ip, "position_um", o.initial.position_um);
    read_double(init, ip, "yaw_rad", o.initial.yaw_rad);
    read_double(init, ip, "pitch_rad", o.initial.pitch_rad);
  }
}

template <class T, class F>
void read_pair(const YAML::Node& root, const std::string& key, std::array<T, 2>& out, F&& each) {
  const YAML::Node s = root[key];
  if (!s) return;
  if (!s.IsSequence() || s.size() != 2) {
    throw std::invalid_argument(key + " must be a sequence of exactly 2 maps");
  }
  for (int i = 0; i < 2; ++i) each(s[i], key + idx_of(i), out[i]);
}

}  // namespace

RigConfig from_yaml(const YAML::Node& node) {
  RigConfig r;
  if (!node || node.IsNull()) {
    validate(r);
    return r;
  }
  check_keys(node, "", {"cameras", "objects", "axes", "render"});
  read_pair(node, "cameras", r.cameras, read_camera);
  read_pair(node, "objects", r.objects, read_object);
  if (const YAML::Node a = node["axes"]) {
    const std::string p = "axes";
    check_keys(a, p,
               {"translation_time_constant_s", "rotation_time_constant_s", "translation_min_um",
                "translation_max_um", "yaw_min_rad", "yaw_max_rad", "pitch_min_rad",
                "pitch_max_rad"});
    read_double(a, p, "translation_time_constant_s", r.axes.translation_time_constant_s);
    read_double(a, p, "rotation_time_constant_s", r.axes.rotation_time_constant_s);
    read_vec<3>(a, p, "translation_min_um", r.axes.translation_min_um);
    read_vec<3>(a, p, "translation_max_um", r.axes.translation_max_um);
    read_double(a, p, "yaw_min_rad", r.axes.yaw_min_rad);
    read_double(a, p, "yaw_max_rad", r.axes.yaw_max_rad);
    read_double(a, p, "pitch_min_rad", r.axes.pitch_min_rad);
    read_double(a, p, "pitch_max_rad", r.axes.pitch_max_rad);
  }
  if (const YAML::Node g = node["render"]) {
    const std::string p = "render";
    auto& c = r.render;
    check_keys(g, p,
               {"supersample", "background_dn", "vignetting", "gradient", "body_transmission",
                "end_face_transmission", "draw_end_faces", "noise_sigma_dn", "psf_sigma_px",
                "max_blur_levels"});
    read_int(g, p, "supersample", c.supersample);
    read_double(g, p, "background_dn", c.background_dn);
    read_double(g, p, "vignetting", c.vignetting);
    read_vec<2>(g, p, "gradient", c.gradient);
    read_double(g, p, "body_transmission", c.body_transmission);
    read_double(g, p, "end_face_transmission", c.end_face_transmission);
    read(g, p, "draw_end_faces", c.draw_end_faces, "a boolean");
    read_double(g, p, "noise_sigma_dn", c.noise_sigma_dn);
    read_double(g, p, "psf_sigma_px", c.psf_sigma_px);
    read_int(g, p, "max_blur_levels", c.max_blur_levels);
  }
  validate(r);
  return r;
}

}  // namespace neuroservo::sim
