#pragma once
/// @file baseline.hpp
/// The paper's comparison baseline (ref. [6], SPEC §3): spring-damper repulsion that acts only
/// once the region is intruded and has no prediction. It differs from RepulsionController
/// (eqs. 13–15) in that it
///  - works on the scalar distance along the current normal, τ̃ = R_m† n max(0, k_s (s_T − r) − k_d ṙ),
///    with scalar gains, instead of 3×3 gains on the vector state s̃ (so the attraction's tangential
///    motion of the normal is not damped);
///  - differentiates the raw distance, ṙ = (r_t − r_{t−1})/Δt, measured also outside the region;
///  - has no collision detachment: at r = 0 it keeps pushing along the last normal with k_s s_T;
///  - only pushes (the magnitude is clamped at 0), as a reactive safety layer does.
#include <Eigen/Core>
#include <optional>

#include <neuroservo/io/param.hpp>

namespace neuroservo::control {

struct BaselineParams {
  double k_s = 4.0;    ///< spring [1/s] > 0
  double k_d = 0.2;    ///< damper [-] ≥ 0
  Eigen::Matrix3d R_m = Eigen::Matrix3d::Identity();  ///< manipulator → Cartesian, invertible
  double s_T = 400.0;  ///< [µm] > 0
  double dt = 0.05;    ///< [s] > 0

  /// k_s, k_d, s_T, dt declared once (the check and the gains file's reader).
  static const io::Table<BaselineParams>& table();
};

struct BaselineState {
  std::optional<double> r_prev;                          ///< r_{t−1}, any side of s_T
  Eigen::Vector3d n_prev = Eigen::Vector3d::UnitZ();     ///< last normal seen with r > 0
};

class BaselineSpringDamper {
 public:
  explicit BaselineSpringDamper(const BaselineParams& params = {});
  void set_params(const BaselineParams& params);
  const BaselineParams& params() const { return params_; }
  const BaselineState& state() const { return state_; }
  void reset() { state_ = {}; }

  /// From the distance vector s = p_b* − p_a* [µm]; returns the 10-D drive, zero when r > s_T.
  Eigen::VectorXd step(const Eigen::Vector3d& s);
  const Eigen::Vector3d& last_tau_tilde() const { return last_tau_tilde_; }

 private:
  BaselineParams params_;
  Eigen::Matrix3d R_m_pinv_;
  BaselineState state_;
  Eigen::Vector3d last_tau_tilde_ = Eigen::Vector3d::Zero();
};

}  // namespace neuroservo::control
