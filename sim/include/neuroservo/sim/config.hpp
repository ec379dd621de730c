#pragma once
/// @file config.hpp
/// Every parameter of the simulated rig (cameras, objects, manipulator axes, renderer), with its
/// default; each struct's table() declares every field's range, unit and doc once (io/param.hpp).
/// Read from a config section with `read_rig_config`; validated by `validate` (called by the
/// constructors of Camera and Rig as well), which throws std::invalid_argument (io::ParamError)
/// naming the parameter and the allowed values. Both use the tables.
#include <Eigen/Core>
#include <array>
#include <numbers>
#include <optional>
#include <string>

#include <neuroservo/io/param.hpp>

namespace neuroservo::sim {

/// GC2450 sensor of the paper's rig (§V): 2448×2050 px, 3.45 µm pixels.
inline constexpr int kSensorWidthPx = 2448;
inline constexpr int kSensorHeightPx = 2050;
inline constexpr double kPixelPitchUm = 3.45;
/// Navitar Zoom 6000 range of the paper's rig.
inline constexpr double kMinMagnification = 0.7;
inline constexpr double kMaxMagnification = 4.5;

/// One horizontal, orthographic microscope camera (see camera.hpp for the projection).
struct CameraConfig {
  /// Azimuth of the viewing direction in the xy plane, from +x towards +y [rad], any finite value.
  /// Camera 1 looks along +y (π/2), camera 2 along −x (π): orthogonal views.
  double view_azimuth_rad = std::numbers::pi / 2;
  /// Optical magnification M, in [0.7, 4.5] (Navitar Zoom 6000). Default 0.7: the widest view,
  /// 12.1 × 10.1 mm, so that two 6 mm objects facing each other fit in both views with margin.
  double magnification = 0.7;
  double pixel_pitch_um = kPixelPitchUm;   ///< sensor pixel pitch > 0 [µm]
  int sensor_width_px = kSensorWidthPx;    ///< full-resolution width, 1..65536
  int sensor_height_px = kSensorHeightPx;  ///< full-resolution height, 1..65536
  /// Output pixels are `downscale` sensor pixels wide (binning), real, in [1, 64]. The image is
  /// round(sensor/downscale) pixels; the pixel pitch becomes downscale × pixel_pitch_um.
  double downscale = 1.0;
  /// World point that maps to the principal point [µm] (the point the microscope is centred on).
  Eigen::Vector3d look_at_um = Eigen::Vector3d::Zero();
  /// Principal point [px] in output pixels; unset = image centre ((w−1)/2, (h−1)/2).
  std::optional<Eigen::Vector2d> principal_point_px;
  /// Depth of the focal plane along the view axis, measured from look_at_um [µm], finite.
  double focal_offset_um = 0.0;
  /// Depth of field [µm], > 0 (infinity = no defocus): within ±DoF/2 of the focal plane the defocus
  /// blur σ stays under one sensor pixel; it grows linearly with |depth − focal plane| beyond.
  /// Default 1000 µm (a low-NA zoom lens at M = 0.7 holds a few hundred µm to a few mm).
  double depth_of_field_um = 1000.0;

  static const io::Table<CameraConfig>& table();  ///< every field's range, unit, doc
};

/// Which end of an object its manipulator holds. SPEC §1: the axis d points from the free end face
/// (whose centre p is the tracked feature) into the body, towards the holder. Recorded for the
/// consumers of the model (which end a gripper may hide); it changes neither the kinematics
/// (rotations are about p either way, see rig.hpp) nor the rendering (no gripper is drawn).
enum class HeldEnd {
  far_end,   ///< the holder grips the end at p + L·d (SPEC convention; the only choice for L = ∞)
  end_face,  ///< the holder grips the end face at p itself (p is then hidden behind the holder)
};

/// Pose of one object as set by its manipulator: position of the end-face centre and the axis
/// direction as yaw (azimuth of d about +z, from +x) and pitch (elevation of d above the xy plane).
struct Pose {
  Eigen::Vector3d position_um = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
  double pitch_rad = 0.0;
  /// d = [cos(pitch) cos(yaw), cos(pitch) sin(yaw), sin(pitch)].
  Eigen::Vector3d direction() const;
};

/// One object: a solid cylinder (geometry::Cylinder) with its holder and start pose.
struct ObjectConfig {
  double radius_um = 492.5;   ///< R > 0 [µm] (paper: diameter 985 µm)
  double length_um = 6000.0;  ///< L > 0 [µm]; infinity = the paper's semi-infinite model
  HeldEnd held = HeldEnd::far_end;  ///< end_face requires a finite length
  Pose initial;                     ///< pose at construction / reset (section `initial`)

  static const io::Table<ObjectConfig>& table();  ///< every field's range, unit, doc
};

/// The ten manipulator axes (SPEC order of τ: a trans xyz, b trans xyz, a yaw/pitch, b yaw/pitch).
struct AxesConfig {
  double translation_time_constant_s = 0.05;  ///< τ_m of the translation stages, > 0 [s]
  double rotation_time_constant_s = 0.05;     ///< τ_m of the rotation stages, > 0 [s]
  /// Travel limits of the end-face centre in world coordinates [µm], min < max per axis.
  Eigen::Vector3d translation_min_um = Eigen::Vector3d::Constant(-12500.0);
  Eigen::Vector3d translation_max_um = Eigen::Vector3d::Constant(12500.0);
  double yaw_min_rad = -std::numbers::pi;  ///< yaw travel, min < max, finite
  double yaw_max_rad = std::numbers::pi;
  double pitch_min_rad = -1.4;  ///< pitch travel, within [−π/2, π/2], min < max
  double pitch_max_rad = 1.4;

  static const io::Table<AxesConfig>& table();  ///< every field's range, unit, doc
};

/// Look of the rendered frames (render.hpp). Grey levels in DN of the 8-bit output.
struct RenderConfig {
  /// Supersampling factor of the object silhouettes, integer in [1, 16]. A straight edge lands
  /// within 1/(2k) px of its true position (sampling quantises it across the edge); 8 keeps that
  /// under 0.07 px for ~10 % more render time than 4 (bench_sim).
  int supersample = 8;
  double background_dn = 200.0;  ///< backlight level at the image centre, in (0, 255]
  /// Relative darkening at the image corners (smooth quadratic vignetting), in [0, 1).
  double vignetting = 0.15;
  /// Linear illumination gradient: relative change from the centre to the right edge (x) and to
  /// the bottom edge (y); |gx| + |gy| + vignetting < 1 keeps the background positive.
  Eigen::Vector2d gradient = Eigen::Vector2d(0.04, -0.03);
  double body_transmission = 0.10;  ///< fraction of the backlight passing the body, in [0, 1]
  /// Fraction passing where an end face is seen (drawn when draw_end_faces), in [0, 1].
  double end_face_transmission = 0.18;
  bool draw_end_faces = true;  ///< draw visible end faces in their own grey
  double noise_sigma_dn = 2.0;  ///< Gaussian sensor noise σ, >= 0 [DN]
  /// In-focus optical blur σ in sensor pixels, >= 0 (added in quadrature to the defocus blur).
  double psf_sigma_px = 0.5;
  /// Number of blur levels a body's depth range is split into, integer in [1, 16].
  int max_blur_levels = 6;

  static const io::Table<RenderConfig>& table();  ///< every field's range, unit, doc
};

/// Everything the simulated rig needs. Index 0 = camera "1" / object "a", index 1 = camera "2" /
/// object "b".
struct RigConfig {
  std::array<CameraConfig, 2> cameras = default_cameras();
  std::array<ObjectConfig, 2> objects = default_objects();
  AxesConfig axes;
  RenderConfig render;

  static std::array<CameraConfig, 2> default_cameras();
  /// a: end face at (−700, −700, 0), axis towards (−x, −y); b mirrored: tips facing each other.
  static std::array<ObjectConfig, 2> default_objects();
};

/// Validators: each field against its table() declaration, then what relates fields (min < max,
/// the initial pose within the travel, ...); throw io::ParamError (std::invalid_argument)
/// "<name>.<field> must be ..., got ...".
void validate(const CameraConfig& c, const std::string& name = "CameraConfig");
void validate(const ObjectConfig& o, const AxesConfig& axes, const std::string& name = "ObjectConfig");
void validate(const AxesConfig& a, const std::string& name = "AxesConfig");
void validate(const RenderConfig& r, const std::string& name = "RenderConfig");
/// `prefix`: key path of the rig section, prepended to the names ("axes", "cameras[0]", ...).
void validate(const RigConfig& r, const std::string& prefix = "");

/// Reads a RigConfig from a config section (every key optional: missing keys keep their
/// defaults) and finishes it: unknown keys, wrong types and out-of-range values throw
/// io::ConfigError naming the file, the key path (e.g. "rig.cameras[1].magnification") and the
/// allowed keys or values. Layout:
///   cameras: [ {CameraConfig keys}, {...} ]                              (exactly two)
///   objects: [ {radius_um, length_um (.inf allowed), held: far_end|end_face,
///               initial: {position_um: [x,y,z], yaw_rad, pitch_rad}}, {...} ]  (exactly two)
///   axes:    {AxesConfig keys}
///   render:  {RenderConfig keys}
/// (the tables above list each key with its range; io::format_docs prints them).
RigConfig read_rig_config(io::ConfigReader& cfg);

}  // namespace neuroservo::sim
