#pragma once
// Private: the cylinder projection templated on the scalar, so that Ceres can autodiff through
// it (Jets compare by their value part, which picks the active piece of the clamp).
#include <Eigen/Core>

#include <cmath>

#include "neuroservo/geometry/cylinder.hpp"

namespace neuroservo::geometry::detail {

template <typename T>
Eigen::Matrix<T, 3, 1> project(const Cylinder& c, const Eigen::Matrix<T, 3, 1>& x) {
  using std::sqrt;
  const Eigen::Matrix<T, 3, 1> p = c.p.cast<T>();
  const Eigen::Matrix<T, 3, 1> d = c.d.cast<T>();
  const Eigen::Matrix<T, 3, 1> rel = x - p;
  const T t = rel.dot(d);
  Eigen::Matrix<T, 3, 1> w = rel - t * d;
  T tc = t;
  if (tc < T(0.0)) {
    tc = T(0.0);
  } else if (std::isfinite(c.length) && tc > T(c.length)) {
    tc = T(c.length);
  }
  const T rho2 = w.squaredNorm();
  if (rho2 > T(c.radius * c.radius)) w *= T(c.radius) / sqrt(rho2);
  return p + tc * d + w;
}

}  // namespace neuroservo::geometry::detail
