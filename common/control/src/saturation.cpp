#include "neuroservo/control/saturation.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace neuroservo::control {

bool all_finite(const Eigen::VectorXd& v) { return v.allFinite(); }

Eigen::VectorXd saturate_norm(const Eigen::VectorXd& tau, double tau_max) {
  if (!(std::isfinite(tau_max) && tau_max > 0.0)) {
    throw std::invalid_argument("saturate_norm: tau_max must be finite and > 0, got " +
                                std::to_string(tau_max));
  }
  if (!all_finite(tau)) {
    throw std::invalid_argument("saturate_norm: tau must have only finite entries");
  }
  const double n = tau.norm();
  if (n <= tau_max) return tau;
  return tau * (tau_max / n);
}

Eigen::VectorXd clamp_axes(const Eigen::VectorXd& tau, const Eigen::VectorXd& axis_max) {
  if (tau.size() != axis_max.size()) {
    throw std::invalid_argument("clamp_axes: axis_max must have the size of tau (" +
                                std::to_string(tau.size()) + "), got " +
                                std::to_string(axis_max.size()));
  }
  for (Eigen::Index i = 0; i < axis_max.size(); ++i) {
    if (!(std::isfinite(axis_max(i)) && axis_max(i) > 0.0)) {
      throw std::invalid_argument("clamp_axes: axis_max(" + std::to_string(i) +
                                  ") must be finite and > 0, got " + std::to_string(axis_max(i)));
    }
  }
  if (!all_finite(tau)) {
    throw std::invalid_argument("clamp_axes: tau must have only finite entries");
  }
  return tau.cwiseMax(-axis_max).cwiseMin(axis_max);
}

}  // namespace neuroservo::control
