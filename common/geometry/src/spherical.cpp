#include "neuroservo/geometry/spherical.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace neuroservo::geometry {

Spherical to_spherical(const Eigen::Vector3d& s) {
  if (!s.allFinite()) throw std::invalid_argument("s: must be finite");
  Spherical out;
  out.r = s.norm();
  if (out.r == 0.0) return out;
  out.theta = std::atan2(s.y(), s.x());
  if (out.theta <= -std::numbers::pi) out.theta = std::numbers::pi;  // (−π, π]
  out.phi = std::atan2(std::hypot(s.x(), s.y()), s.z());            // [0, π]
  return out;
}

Eigen::Vector3d direction(double theta, double phi) {
  if (!(theta > -std::numbers::pi && theta <= std::numbers::pi))
    throw std::invalid_argument("theta: must be in (-pi, pi], got " + std::to_string(theta));
  if (!(phi >= 0.0 && phi <= std::numbers::pi))
    throw std::invalid_argument("phi: must be in [0, pi], got " + std::to_string(phi));
  return {std::sin(phi) * std::cos(theta), std::sin(phi) * std::sin(theta), std::cos(phi)};
}

Eigen::Vector3d to_cartesian(const Spherical& sph) {
  if (!(sph.r >= 0.0 && std::isfinite(sph.r)))
    throw std::invalid_argument("r: must be finite and >= 0, got " + std::to_string(sph.r));
  return sph.r * direction(sph.theta, sph.phi);
}

}  // namespace neuroservo::geometry
