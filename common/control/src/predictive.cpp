#include "neuroservo/control/predictive.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "checks.hpp"
#include "neuroservo/control/drive.hpp"

namespace neuroservo::control {

PredictedDistance PredictedDistance::from_vector(const Eigen::Vector3d& mean, double sigma) {
  PredictedDistance p;
  p.r = mean.norm();
  p.direction = p.r > 0.0 ? Eigen::Vector3d(mean / p.r) : Eigen::Vector3d::UnitZ();
  p.sigma = sigma;
  return p;
}

PredictedDistance PredictedDistance::from_spherical(double r, double theta, double phi,
                                                    double sigma) {
  return {r, direction_from_angles(theta, phi), sigma};
}

double prediction_confidence(double sigma, double sigma0) {
  io::check(sigma0, PredictiveParams::table().spec<double>("sigma0"), "PredictiveParams");
  if (!(sigma >= 0.0)) {  // also rejects NaN
    throw std::invalid_argument("prediction sigma must be >= 0, got " + std::to_string(sigma));
  }
  if (sigma == 0.0) return 1.0;
  if (std::isinf(sigma)) return 0.0;
  // P(|N(0, σ)| ≤ σ₀) / P(|N(0, σ₀)| ≤ σ₀)
  return std::min(std::erf(sigma0 / (sigma * M_SQRT2)) / std::erf(M_SQRT1_2), 1.0);
}

const io::Table<PredictiveParams>& PredictiveParams::table() {
  using P = PredictiveParams;
  static const io::Table<P> t{
      "PredictiveParams",
      {{&P::K_ar, {"K_ar", io::finite(), "1/s", "spring on each predicted intrusion (eq. 17)",
                   detail::positive_definite_rule(), true}},
       {&P::s_T, {"s_T", io::positive(), "µm", "region thickness"}},
       {&P::sigma0, {"sigma0", io::positive(), "µm",
                     "prediction std that is fully trusted (eq. 18)"}}}};
  return t;
}

PredictiveRepulsion::PredictiveRepulsion(const PredictiveParams& params) { set_params(params); }

void PredictiveRepulsion::set_params(const PredictiveParams& p) {
  PredictiveParams::table().check(p);
  detail::check_invertible("PredictiveParams.R_m", p.R_m);
  params_ = p;
  R_m_pinv_ = detail::pinv3(p.R_m);
}

Eigen::Vector3d PredictiveRepulsion::tau_tilde(
    const std::vector<PredictedDistance>& predictions) const {
  Eigen::Vector3d cart = Eigen::Vector3d::Zero();
  for (std::size_t j = 0; j < predictions.size(); ++j) {
    const PredictedDistance& pr = predictions[j];
    const std::string where = "PredictiveRepulsion: prediction " + std::to_string(j);
    if (!(std::isfinite(pr.r) && pr.r >= 0.0)) {
      throw std::invalid_argument(where + ": r must be finite and >= 0");
    }
    if (!pr.direction.allFinite() || std::abs(pr.direction.norm() - 1.0) > 1e-6) {
      throw std::invalid_argument(where + ": direction must be a unit vector");
    }
    if (!(pr.sigma >= 0.0)) throw std::invalid_argument(where + ": sigma must be >= 0");
    if (pr.r > params_.s_T) continue;  // gated: no predicted intrusion at this step
    const double gamma = prediction_confidence(pr.sigma, params_.sigma0);
    cart += gamma * (params_.s_T - pr.r) * pr.direction;
  }
  return R_m_pinv_ * (params_.K_ar * cart);  // eq. 17 (K_ar, R_m† are linear: factored out)
}

Eigen::VectorXd PredictiveRepulsion::drive(const std::vector<PredictedDistance>& predictions) const {
  return repulsion_drive(tau_tilde(predictions));
}

}  // namespace neuroservo::control
