#include "neuroservo/control/baseline.hpp"

#include <algorithm>
#include <stdexcept>

#include "checks.hpp"
#include "neuroservo/control/drive.hpp"

namespace neuroservo::control {

const io::Table<BaselineParams>& BaselineParams::table() {
  using P = BaselineParams;
  static const io::Table<P> t{
      "BaselineParams",
      {{&P::k_s, {"k_s", io::positive(), "1/s", "spring along the normal (ref. [6])"}},
       {&P::k_d, {"k_d", io::non_negative(), "-", "damper on the distance rate (ref. [6])"}},
       {&P::s_T, {"s_T", io::positive(), "µm", "region thickness"}},
       {&P::dt, {"dt", io::positive(), "s", "control period"}}}};
  return t;
}

BaselineSpringDamper::BaselineSpringDamper(const BaselineParams& params) { set_params(params); }

void BaselineSpringDamper::set_params(const BaselineParams& p) {
  BaselineParams::table().check(p);
  detail::check_invertible("BaselineParams.R_m", p.R_m);
  params_ = p;
  R_m_pinv_ = detail::pinv3(p.R_m);
}

Eigen::VectorXd BaselineSpringDamper::step(const Eigen::Vector3d& s) {
  if (!s.allFinite()) throw std::invalid_argument("BaselineSpringDamper::step: s must be finite");
  const double r = s.norm();
  if (r > 0.0) state_.n_prev = s / r;
  const double r_dot = state_.r_prev ? (r - *state_.r_prev) / params_.dt : 0.0;
  state_.r_prev = r;
  if (r > params_.s_T) {
    last_tau_tilde_.setZero();
    return Eigen::VectorXd::Zero(kDriveSize);
  }
  const double mag = std::max(0.0, params_.k_s * (params_.s_T - r) - params_.k_d * r_dot);
  last_tau_tilde_ = R_m_pinv_ * (mag * state_.n_prev);
  return repulsion_drive(last_tau_tilde_);
}

}  // namespace neuroservo::control
