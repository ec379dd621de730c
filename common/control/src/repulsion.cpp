#include "neuroservo/control/repulsion.hpp"

#include <cmath>
#include <stdexcept>

#include "checks.hpp"
#include "neuroservo/control/drive.hpp"

namespace neuroservo::control {

const io::Table<RepulsionParams>& RepulsionParams::table() {
  using P = RepulsionParams;
  static const io::Table<P> t{
      "RepulsionParams",
      {{&P::K_rs, {"K_rs", io::finite(), "1/s", "spring on s_T d_s - s~ (eq. 13)",
                   detail::positive_definite_rule(), true}},
       {&P::K_rd, {"K_rd", io::finite(), "-", "damper on the rate of s~ (eq. 13)",
                   detail::positive_semidefinite_rule(), true}},
       {&P::s_T, {"s_T", io::positive(), "µm", "region thickness: acts while r <= s_T"}},
       {&P::epsilon, {"epsilon", io::positive(), "µm", "collision-detachment target at r = 0 (eq. 15)"}},
       {&P::dt, {"dt", io::positive(), "s", "control period"}}}};
  return t;
}

RepulsionController::RepulsionController(const RepulsionParams& params) { set_params(params); }

void RepulsionController::set_params(const RepulsionParams& p) {
  RepulsionParams::table().check(p);
  detail::check_invertible("RepulsionParams.R_m", p.R_m);
  if (!p.fallback_direction.allFinite() || !(p.fallback_direction.norm() > 0.0)) {
    throw std::invalid_argument("RepulsionParams.fallback_direction must be finite and non-zero");
  }
  params_ = p;
  params_.fallback_direction.normalize();
  R_m_pinv_ = detail::pinv3(p.R_m);
}

Eigen::VectorXd RepulsionController::step(const Eigen::Vector3d& s) {
  if (!s.allFinite()) throw std::invalid_argument("RepulsionController::step: s must be finite");
  const double r = s.norm();
  return r > 0.0 ? step(r, s / r) : step(0.0, Eigen::Vector3d::Zero());
}

Eigen::VectorXd RepulsionController::step(double r, const Eigen::Vector3d& d_s) {
  if (!(std::isfinite(r) && r >= 0.0)) {
    throw std::invalid_argument("RepulsionController::step: r must be finite and >= 0, got " +
                                std::to_string(r));
  }
  if (r > 0.0 && (!d_s.allFinite() || std::abs(d_s.norm() - 1.0) > 1e-6)) {
    throw std::invalid_argument("RepulsionController::step: d_s must be a unit vector when r > 0");
  }
  const RepulsionParams& p = params_;
  if (r > p.s_T) {  // outside the region: no reaction, forget the inner state
    state_.s_tilde_prev.setZero();
    state_.d_prev = d_s;
    state_.has_direction = true;
    state_.inside = false;
    last_tau_tilde_.setZero();
    return Eigen::VectorXd::Zero(kDriveSize);
  }
  Eigen::Vector3d d;
  Eigen::Vector3d s_target;
  if (r > 0.0) {
    d = d_s;
    s_target = p.s_T * d;  // eq. 15, r ≠ 0
  } else {                 // collision detachment: push along the last known direction
    d = state_.has_direction ? state_.d_prev : p.fallback_direction;
    s_target = p.epsilon * d;
  }
  const Eigen::Vector3d s_tilde = r * d;  // eq. 14
  const bool entering = !state_.inside;
  const Eigen::Vector3d s_prev = entering ? Eigen::Vector3d(p.s_T * d) : state_.s_tilde_prev;
  const Eigen::Vector3d s_dot = (s_tilde - s_prev) / p.dt;
  Eigen::Vector3d cart = p.K_rs * (s_target - s_tilde) - p.K_rd * s_dot;  // eq. 13
  const double radial = cart.dot(d);
  if (p.never_attract && radial < 0.0) cart -= radial * d;
  last_tau_tilde_ = R_m_pinv_ * cart;
  state_.s_tilde_prev = s_tilde;
  state_.d_prev = d;
  state_.has_direction = true;
  state_.inside = true;
  return repulsion_drive(last_tau_tilde_);
}

}  // namespace neuroservo::control
