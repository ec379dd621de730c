#include "neuroservo/control/attraction.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "checks.hpp"

namespace neuroservo::control {

const io::Spec<std::array<double, 4>>& AttractionParams::block_gains_spec() {
  static const io::Spec<std::array<double, 4>> s{
      "block_gains", io::non_negative(), "1/s", "one gain per block [u_a, u_b, alpha_a, alpha_b]"};
  return s;
}

Eigen::MatrixXd AttractionParams::block_diagonal(const std::array<double, 4>& k) {
  Eigen::VectorXd d(kStateSize);
  io::check(k, block_gains_spec(), "AttractionParams");
  d << Eigen::VectorXd::Constant(4, k[0]), Eigen::VectorXd::Constant(4, k[1]),
      Eigen::VectorXd::Constant(2, k[2]), Eigen::VectorXd::Constant(2, k[3]);
  return d.asDiagonal();
}

AttractionPlanner::AttractionPlanner(const AttractionParams& params) { set_params(params); }

void AttractionPlanner::set_params(const AttractionParams& p) {
  for (auto [name, m] : {std::pair{"AttractionParams.K_ap", &p.K_ap},
                         std::pair{"AttractionParams.K_ai", &p.K_ai}}) {
    if (m->rows() != kStateSize || m->cols() != kStateSize) {
      throw std::invalid_argument(std::string(name) + " must be 12x12, got " +
                                  std::to_string(m->rows()) + "x" + std::to_string(m->cols()));
    }
    detail::check_positive_semidefinite(name, *m);
  }
  J_pinv_ = stacked_pseudo_inverse(p.jacobians);  // throws naming the Jacobian
  params_ = p;
}

Eigen::VectorXd AttractionPlanner::evaluate(const Eigen::VectorXd& x_prev, const Eigen::VectorXd& x,
                                            const Eigen::VectorXd& x_d) const {
  for (auto [name, v] : {std::pair{"x_prev", &x_prev}, std::pair{"x", &x},
                         std::pair{"x_d", &x_d}}) {
    if (v->size() != kStateSize || !v->allFinite()) {
      throw std::invalid_argument(std::string("AttractionPlanner: ") + name +
                                  " must be 12-D and finite, got size " +
                                  std::to_string(v->size()));
    }
  }
  // Angle differences wrapped to (−π, π]: α is reported in (−π, π], and a goal just across the
  // cut must not turn the object the long way round.
  Eigen::VectorXd dp = x_prev - x, de = x_d - x;
  for (int i = 8; i < kStateSize; ++i) {
    dp(i) = std::remainder(dp(i), 2.0 * M_PI);
    de(i) = std::remainder(de(i), 2.0 * M_PI);
  }
  return J_pinv_ * (params_.K_ap * dp + params_.K_ai * de);  // eq. 16
}

Eigen::VectorXd AttractionPlanner::step(const Eigen::VectorXd& x, const Eigen::VectorXd& x_d) {
  const Eigen::VectorXd tau = evaluate(state_.x_prev.value_or(x), x, x_d);
  state_.x_prev = x;
  return tau;
}

}  // namespace neuroservo::control
