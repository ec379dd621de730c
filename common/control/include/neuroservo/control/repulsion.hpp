#pragma once
/// @file repulsion.hpp
/// Repulsion controller, the cerebellum's teacher (SPEC §3, eqs. 13–15): a spring-damper on the
/// gated repulsion state s̃. Parameters and state are kept apart (as NEST neuron models do), so one
/// Params can drive many controllers and the state can be inspected, saved or reset.
#include <Eigen/Core>

#include <neuroservo/io/param.hpp>

namespace neuroservo::control {

/// Defaults are plausible starting values only; the tuned gains live in
/// config/control/gains.yaml (load_gains(...).repulsion_params(task)).
struct RepulsionParams {
  /// Spring K_rs [1/s] (Cartesian µm → µm/s). Symmetric part positive definite, so the spring
  /// always pushes the pair apart.
  Eigen::Matrix3d K_rs = Eigen::Matrix3d::Identity() * 4.0;
  /// Damper K_rd [-] acting on ṡ̃ [µm/s]. Symmetric part positive semidefinite (a damper that
  /// feeds energy in would make the reaction oscillate).
  Eigen::Matrix3d K_rd = Eigen::Matrix3d::Identity() * 0.2;
  /// R_m: maps manipulator translation to Cartesian motion (identity for stages aligned with the
  /// world). Must be invertible; the drive is R_m† times the Cartesian command.
  Eigen::Matrix3d R_m = Eigen::Matrix3d::Identity();
  double s_T = 400.0;      ///< region thickness s_T [µm] > 0: acts while r ≤ s_T
  double epsilon = 800.0;  ///< collision-detachment target ε [µm] > 0, used when r = 0 (eq. 15)
  double dt = 0.05;        ///< control period Δt [s] > 0 (T = 50 SNN steps of 1 ms)
  /// When true (default), a Cartesian command with a component towards the other object (the
  /// damper braking a fast exit can outweigh the spring near s_T) loses that component; the
  /// tangential part is kept. So the reaction never pulls the pair together, as SPEC §1 asks of
  /// every repulsion term. false gives the literal eq. 13.
  bool never_attract = true;
  /// Direction used at r = 0 when no earlier direction is known (a start in contact); unit norm
  /// after normalisation, must be non-zero.
  Eigen::Vector3d fallback_direction = Eigen::Vector3d::UnitZ();

  /// Range, unit and doc of K_rs, K_rd, s_T, epsilon and dt, declared once: the controller's
  /// check and the gains file's reader (gains.hpp) use them.
  static const io::Table<RepulsionParams>& table();
};

/// Everything the controller remembers between steps (eq. 14's s̃_{t−1} and eq. 15's d_{s,t−1}).
struct RepulsionState {
  Eigen::Vector3d s_tilde_prev = Eigen::Vector3d::Zero();  ///< s̃_{t−1} [µm]; 0 when outside
  Eigen::Vector3d d_prev = Eigen::Vector3d::Zero();        ///< last known d_s (unit) or 0
  bool has_direction = false;                              ///< d_prev is valid
  bool inside = false;  ///< the last step had r ≤ s_T (s̃_{t−1} is then meaningful, even at r = 0)
};

class RepulsionController {
 public:
  /// Throws std::invalid_argument naming the bad field (see RepulsionParams).
  explicit RepulsionController(const RepulsionParams& params = {});

  void set_params(const RepulsionParams& params);
  const RepulsionParams& params() const { return params_; }
  const RepulsionState& state() const { return state_; }
  void set_state(const RepulsionState& state) { state_ = state; }
  void reset() { state_ = {}; }

  /// One control step from the distance r ≥ 0 [µm] and unit direction d_s of s = p_b* − p_a*
  /// (d_s is ignored when r = 0, where it is undefined). Returns the 10-D drive
  /// [−τ̃_r; +τ̃_r; 0₄] [µm/s], zero when r > s_T.
  ///  - s̃_t = r d_s (eq. 14), s̃_T = s_T d_s, or ε d_{s,t−1} when r = 0 (eq. 15);
  ///  - τ̃_r = R_m† (K_rs (s̃_T − s̃_t) − K_rd (s̃_t − s̃_{t−1})/Δt) (eq. 13), without its
  ///    component towards the other object when never_attract.
  /// Entering the region (s̃_{t−1} = 0 because the pair was outside) the literal eq. 14 would give
  /// ṡ̃ = r d_s/Δt, a damper kick *towards* the other object; we take s̃_{t−1} = s_T d_s instead
  /// (the pair crossed the boundary during the last period), so the damper resists the approach.
  /// Throws std::invalid_argument for negative/non-finite r or a non-unit d_s while r > 0.
  Eigen::VectorXd step(double r, const Eigen::Vector3d& d_s);

  /// Same from the Cartesian distance vector s [µm] (r = |s|; s = 0 means contact/overlap).
  Eigen::VectorXd step(const Eigen::Vector3d& s);

  /// The Cartesian-to-manipulator τ̃_r of the last step (the cerebellum's 3-axis output).
  const Eigen::Vector3d& last_tau_tilde() const { return last_tau_tilde_; }

 private:
  RepulsionParams params_;
  Eigen::Matrix3d R_m_pinv_;
  RepulsionState state_;
  Eigen::Vector3d last_tau_tilde_ = Eigen::Vector3d::Zero();
};

}  // namespace neuroservo::control
