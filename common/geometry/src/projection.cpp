#include "neuroservo/geometry/projection.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "projection_impl.hpp"

namespace neuroservo::geometry {

void validate(const Cylinder& c, const std::string& name) {
  if (!c.p.allFinite()) throw std::invalid_argument(name + ".p: must be finite");
  if (!c.d.allFinite() || std::abs(c.d.norm() - 1.0) > 1e-9)
    throw std::invalid_argument(name + ".d: must be a unit vector (|d| = 1 within 1e-9), got |d| = " +
                                std::to_string(c.d.norm()));
  if (!(c.radius > 0.0) || !std::isfinite(c.radius))
    throw std::invalid_argument(name + ".radius: must be finite and > 0, got " +
                                std::to_string(c.radius));
  if (!(c.length > 0.0))
    throw std::invalid_argument(name + ".length: must be > 0 (finite, or infinity for "
                                "semi-infinite), got " + std::to_string(c.length));
}

Eigen::Vector3d project(const Cylinder& c, const Eigen::Vector3d& x) {
  return detail::project<double>(c, x);
}

double distance_to(const Cylinder& c, const Eigen::Vector3d& x) {
  return (x - project(c, x)).norm();
}

double support(const Cylinder& c, const Eigen::Vector3d& n) {
  const double nd = n.dot(c.d);
  double h = n.dot(c.p) + c.radius * (n - nd * c.d).norm();
  if (std::isfinite(c.length)) {
    if (nd > 0.0) h += c.length * nd;
  } else if (nd > kSupportDotRounding) {
    h = std::numeric_limits<double>::infinity();
  }
  return h;
}

Eigen::Vector2d axis_closest_parameters(const Cylinder& a, const Cylinder& b) {
  // Segment/ray closest points (Ericson, Real-Time Collision Detection §5.1.9) with unit axes;
  // std::clamp works with an infinite upper bound.
  const Eigen::Vector3d r = a.p - b.p;
  const double bb = a.d.dot(b.d), c = a.d.dot(r), f = b.d.dot(r);
  const double denom = 1.0 - bb * bb;
  double t = 0.0;
  if (denom > 1e-12) t = std::clamp((bb * f - c) / denom, 0.0, a.length);
  double u = bb * t + f;
  if (u < 0.0) {
    u = 0.0;
    t = std::clamp(-c, 0.0, a.length);
  } else if (u > b.length) {
    u = b.length;
    t = std::clamp(bb * u - c, 0.0, a.length);
  }
  return {t, u};
}

}  // namespace neuroservo::geometry
