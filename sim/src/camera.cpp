#include "neuroservo/sim/camera.hpp"

#include <cmath>

namespace neuroservo::sim {

Camera::Camera(const CameraConfig& cfg) : cfg_(cfg) {
  validate(cfg_, "CameraConfig");
  width_ = std::max(1, static_cast<int>(std::lround(cfg_.sensor_width_px / cfg_.downscale)));
  height_ = std::max(1, static_cast<int>(std::lround(cfg_.sensor_height_px / cfg_.downscale)));
  k_ = cfg_.magnification / (cfg_.pixel_pitch_um * cfg_.downscale);
  const double az = cfg_.view_azimuth_rad;
  w_ = Eigen::Vector3d(std::cos(az), std::sin(az), 0.0);
  r_ = w_.cross(Eigen::Vector3d::UnitZ());  // = [sin az, −cos az, 0]
  pp_ = cfg_.principal_point_px.value_or(Eigen::Vector2d(0.5 * (width_ - 1), 0.5 * (height_ - 1)));
  J_.row(0) = k_ * r_.transpose();
  J_.row(1) = -k_ * Eigen::Vector3d::UnitZ().transpose();
}

Eigen::Vector2d Camera::project(const Eigen::Vector3d& x) const {
  return pp_ + J_ * (x - cfg_.look_at_um);
}

std::optional<double> Camera::alpha(const Eigen::Vector3d& d, double min_sin) const {
  const Eigen::Vector2d q = J_ * d;
  const double n = d.norm();
  if (!(n > 0.0) || !(q.norm() > min_sin * k_ * n)) return std::nullopt;
  double a = std::atan2(q.y(), q.x());
  if (a == -std::numbers::pi) a = std::numbers::pi;  // keep (−π, π]
  return a;
}

Eigen::RowVector3d Camera::alpha_gradient(const Eigen::Vector3d& d) const {
  // α = atan2(qv, qu), q = J d:  dα = (qu dqv − qv dqu) / |q|².
  const Eigen::Vector2d q = J_ * d;
  const double n2 = q.squaredNorm();
  if (!(n2 > 0.0)) return Eigen::RowVector3d::Zero();
  return (q.x() * J_.row(1) - q.y() * J_.row(0)) / n2;
}

double Camera::depth(const Eigen::Vector3d& x) const {
  return w_.dot(x - cfg_.look_at_um) - cfg_.focal_offset_um;
}

double Camera::defocus_sigma_px(double depth_um) const {
  if (std::isinf(cfg_.depth_of_field_um)) return 0.0;
  return 2.0 * std::abs(depth_um) / cfg_.depth_of_field_um / cfg_.downscale;
}

bool Camera::in_image(const Eigen::Vector2d& uv, double m) const {
  return uv.x() >= -0.5 + m && uv.x() <= width_ - 0.5 - m && uv.y() >= -0.5 + m &&
         uv.y() <= height_ - 0.5 - m;
}

}  // namespace neuroservo::sim
