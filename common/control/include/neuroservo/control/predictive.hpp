#pragma once
/// @file predictive.hpp
/// Predictive repulsion, the PFC planning network's teacher for potential intrusions (SPEC §3,
/// eqs. 17–18): a spring on each predicted intrusion, discounted by the prediction's confidence,
///   τ̃_p2 = Σ_{j: r̄_{t+j} ≤ s_T} γ_j R_m† K_ar (s_T − r̄_{t+j}) d̄_{s,t+j},
///   γ_j = min(erf(σ₀/(σ_j √2)) / erf(1/√2), 1),
/// and τ_p2 = [−τ̃_p2; +τ̃_p2; 0₄]. Stateless: the PFC ensemble carries the history.
#include <Eigen/Core>
#include <vector>

#include <neuroservo/io/param.hpp>

namespace neuroservo::control {

/// One predicted step: mean distance r̄ [µm] ≥ 0, its unit direction d̄_s, std σ [µm] ≥ 0.
struct PredictedDistance {
  double r = 0.0;
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();
  double sigma = 0.0;

  /// From a predicted mean vector s̄ (direction s̄/|s̄|; +z if s̄ = 0).
  static PredictedDistance from_vector(const Eigen::Vector3d& mean, double sigma);
  /// From spherical [r, θ, φ] (direction by eq. 12).
  static PredictedDistance from_spherical(double r, double theta, double phi, double sigma);
};

struct PredictiveParams {
  /// K_ar [1/s]; symmetric part positive definite, so each term pushes along d̄_s.
  Eigen::Matrix3d K_ar = Eigen::Matrix3d::Identity() * 1.0;
  Eigen::Matrix3d R_m = Eigen::Matrix3d::Identity();  ///< manipulator → Cartesian, invertible
  double s_T = 400.0;   ///< [µm] > 0
  /// σ₀ [µm] > 0: the std at which a prediction is fully trusted (γ = 1 for σ ≤ σ₀). Default: the
  /// paper's prediction error std, 13.6 µm (SPEC §6).
  double sigma0 = 13.6;

  /// K_ar, s_T, sigma0 declared once (the check and the gains file's reader).
  static const io::Table<PredictiveParams>& table();
};

/// Eq. 18. σ = 0 gives 1; σ = ∞ gives 0. Throws std::invalid_argument for σ < 0 / NaN or
/// σ₀ ≤ 0.
double prediction_confidence(double sigma, double sigma0);

class PredictiveRepulsion {
 public:
  explicit PredictiveRepulsion(const PredictiveParams& params = {});
  void set_params(const PredictiveParams& params);
  const PredictiveParams& params() const { return params_; }

  /// τ̃_p2 (3-D, manipulator coords) from the q predictions (any q ≥ 0; zero when every
  /// r̄ > s_T). Throws std::invalid_argument naming the bad prediction index.
  Eigen::Vector3d tau_tilde(const std::vector<PredictedDistance>& predictions) const;
  /// The 10-D drive [−τ̃_p2; +τ̃_p2; 0₄].
  Eigen::VectorXd drive(const std::vector<PredictedDistance>& predictions) const;

 private:
  PredictiveParams params_;
  Eigen::Matrix3d R_m_pinv_;
};

}  // namespace neuroservo::control
