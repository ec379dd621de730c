#pragma once
/// @file camera.hpp
/// Horizontal orthographic microscope camera (SPEC §1).
///
/// Frames. The camera looks along the horizontal unit vector w = [cos az, sin az, 0]
/// (az = view_azimuth_rad). Image u runs to the right, along r = w × z = [sin az, −cos az, 0];
/// image v runs down, along −z (so v decreases when a point moves up). With k = M / (pitch ·
/// downscale) output pixels per µm and c = look_at_um:
///   u = u0 + k · r·(X − c),   v = v0 − k · (X_z − c_z).
/// Camera 1 (az = π/2, looks along +y): +x moves right, +y does not move the image, +z moves up.
/// Camera 2 (az = π, looks along −x): +y moves right, +x does not move the image, +z moves up.
/// Pixel convention (OpenCV's): output pixel (i, j) is centred at u = i, v = j and covers
/// [i − ½, i + ½] × [j − ½, j + ½]; the default principal point (u0, v0) = ((w−1)/2, (h−1)/2) is
/// the image centre.
///
/// Image angle. α(d) is the angle from the image's +u axis to the projection of the 3-D
/// direction d, atan2(dv, du) in (−π, π], measured in image coordinates (v down: positive α turns
/// from +u towards +v, i.e. clockwise on screen). When d is (nearly) along the view axis its
/// projection vanishes and α is undefined: alpha() returns std::nullopt then.
///
/// Depth. depth(X) = w·(X − c) − focal_offset_um, the signed distance from the focal plane along
/// the view axis; defocus blur grows with |depth| (see defocus_sigma_px).
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products
#include <optional>

#include "neuroservo/sim/config.hpp"

namespace neuroservo::sim {

class Camera {
 public:
  /// Validates cfg (std::invalid_argument naming the bad field).
  explicit Camera(const CameraConfig& cfg = {});

  const CameraConfig& config() const { return cfg_; }
  int width() const { return width_; }    ///< output width [px]
  int height() const { return height_; }  ///< output height [px]
  double px_per_um() const { return k_; }  ///< k = M / (pitch · downscale)
  const Eigen::Vector3d& view_axis() const { return w_; }   ///< w
  const Eigen::Vector3d& right_axis() const { return r_; }  ///< world direction of +u
  const Eigen::Vector2d& principal_point() const { return pp_; }

  /// Image position [px] of a world point [µm].
  Eigen::Vector2d project(const Eigen::Vector3d& x_um) const;
  /// d(u, v)/dX: exact and constant (orthographic): [k rᵀ; −k zᵀ].
  const Eigen::Matrix<double, 2, 3>& jacobian() const { return J_; }
  /// Image angle of direction d (see file comment); nullopt if the projected direction is shorter
  /// than min_sin · |d| (d within asin(min_sin) of the view axis) or d is zero.
  std::optional<double> alpha(const Eigen::Vector3d& d, double min_sin = 1e-9) const;
  /// d α / d d (row 1×3) at d, exact; zero where alpha() is undefined.
  Eigen::RowVector3d alpha_gradient(const Eigen::Vector3d& d) const;

  /// Signed depth of x from the focal plane along the view axis [µm].
  double depth(const Eigen::Vector3d& x_um) const;
  /// Defocus blur σ in output pixels at signed depth `depth_um`: 2|depth|/DoF sensor pixels
  /// (under one pixel within ±DoF/2), divided by downscale.
  double defocus_sigma_px(double depth_um) const;
  /// True when image point uv lies at least margin_px inside the image area.
  bool in_image(const Eigen::Vector2d& uv, double margin_px = 0.0) const;

 private:
  CameraConfig cfg_;
  int width_ = 0, height_ = 0;
  double k_ = 0.0;
  Eigen::Vector3d w_, r_;
  Eigen::Vector2d pp_;
  Eigen::Matrix<double, 2, 3> J_;
};

}  // namespace neuroservo::sim
