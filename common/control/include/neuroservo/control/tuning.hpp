#pragma once
/// @file tuning.hpp
/// Reproducible, seeded gain tuning on the manipulator axis model of control/axis.hpp
/// (first-order lag + integrator per axis).
///  (a) Repulsion K_rs, K_rd (eqs. 13–15) and the baseline's k_s, k_d: minimise Σ_t L_c,
///      L_c = (s_T − r_t)² + γ_c τ_rᵀτ_r (eq. 7), summed over the steps with r_t ≤ s_T, over a
///      fixed seeded set of random intrusion episodes (two points, each moved by three axes).
///      Derivative-free Nelder–Mead on log-gains: the loss has kinks (the r ≤ s_T gate, the norm
///      saturation), so finite-difference gradients are unreliable, and Ceres has no
///      derivative-free solver; log-gains keep every gain positive.
///  (b) Attraction PI (eq. 16) by Ziegler–Nichols: with a proportional-only loop (positional
///      form u_q = K e; the stage gets the rate (u_q,t − u_q,t−1)/Δt) the gain is raised until the
///      step response neither grows nor decays (bisection on the late/early amplitude ratio): the
///      ultimate gain K_u; T_u is the mean period of that oscillation. ZN's PI rule gives
///      K_p = 0.45 K_u, T_i = T_u/1.2; in the incremental form of eq. 16 (rate drive, integrating
///      stage) that is K_ap = K_p/Δt, K_ai = K_p/T_i.
/// `neuroservo tune` (tools/neuroservo/cmd_tune.cpp) runs these as its repulsion, baseline and
/// attraction stages; K_ar (eq. 17) is its predictive stage, a closed-loop sweep.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "neuroservo/control/gains.hpp"
#include <neuroservo/control/axis.hpp>

namespace neuroservo::control {

struct RepulsionTuningOptions {
  std::uint64_t seed = 1;
  int episodes = 256;          ///< random intrusions per loss evaluation (fixed for the run)
  int steps = 60;              ///< control steps per episode (3 s at Δt = 0.05 s)
  int max_evaluations = 400;   ///< Nelder–Mead budget (loss evaluations) per tuned controller
  double gamma_c = 0.01;       ///< γ_c [s²]: torque weight of eq. 7 (µm² vs (µm/s)²)
  double dt = 0.05;            ///< control period [s]
  double s_T = 400.0;          ///< [µm], the task's
  double epsilon = 800.0;      ///< collision detachment [µm]
  double tau_max = 2000.0;     ///< drive norm bound applied to τ_r as the gateway does (the task's)
  double max_approach_speed = 400.0;  ///< initial closing speed drawn in [0, this] [µm/s]
  AxisParams axis;        ///< translation axis model
  /// Starting point of the search (isotropic), deliberately not the result: K_rs = k_s0 I [1/s],
  /// K_rd = k_d0 I; the baseline starts from (k_s0, k_d0) too.
  double k_s0 = 1.0;
  double k_d0 = 0.1;
};

struct RepulsionTuningResult {
  Eigen::Matrix3d K_rs, K_rd;  ///< diagonal (the episodes are isotropic)
  double loss_initial = 0.0;   ///< mean Σ_t L_c per episode at the starting gains
  double loss = 0.0;           ///< mean Σ_t L_c per episode at the result
  int evaluations = 0;
};

struct BaselineTuningResult {
  double k_s = 0.0, k_d = 0.0;
  double loss_initial = 0.0, loss = 0.0;
  int evaluations = 0;
};

/// Mean Σ_t L_c per episode of the spring-damper (13–15) with these gains on the seeded episodes.
double repulsion_loss(const Eigen::Matrix3d& K_rs, const Eigen::Matrix3d& K_rd,
                      const RepulsionTuningOptions& options);
/// The same for the baseline (ref. [6]) on the same episodes.
double baseline_loss(double k_s, double k_d, const RepulsionTuningOptions& options);

RepulsionTuningResult tune_repulsion(const RepulsionTuningOptions& options);
BaselineTuningResult tune_baseline(const RepulsionTuningOptions& options);

/// How a tuned reaction behaves on fresh random intrusions (same generator as the tuning
/// episodes, another seed): what gains.yaml's header reports.
struct ReactionStats {
  int episodes = 0;
  double mean_exit_steps = 0.0;  ///< steps until r ≥ s_T − 0.5 µm (the spring settles on s_T)
  int max_exit_steps = 0;        ///< worst case; −1 if some episode never left
  double mean_loss = 0.0;        ///< mean Σ_t L_c per episode (eq. 7)
  double final_r_min = 0.0, final_r_max = 0.0;  ///< r at the end of the episodes [µm]
};

/// Runs the repulsion controller (baseline = false) or the baseline on `options.episodes`
/// intrusions drawn with `options.seed`: the gains, dt and ε from `gains`, s_T and τ_max from
/// `options` (the task's: they are not the gains').
ReactionStats reaction_stats(const ControlGains& gains, bool baseline,
                             const RepulsionTuningOptions& options);

struct ZieglerNicholsOptions {
  AxisParams axis;  ///< the axis model of the tuned block
  double dt = 0.05;      ///< control period [s]
  int steps = 400;       ///< length of each P-only step response
};

struct ZieglerNicholsResult {
  double K_u = 0.0;   ///< ultimate (dimensionless) proportional gain of the positional loop
  double T_u = 0.0;   ///< ultimate period [s]
  double K_p = 0.0;   ///< 0.45 K_u
  double T_i = 0.0;   ///< T_u / 1.2 [s]
  double K_ap = 0.0;  ///< K_p / Δt [1/s] (eq. 16)
  double K_ai = 0.0;  ///< K_p / T_i [1/s] (eq. 16)
};

/// Step response of the positional P loop at gain K (e_t = 1 − q_t, t = 0..steps−1), the
/// experiment ZN repeats; exposed for tests and plots.
Eigen::VectorXd p_only_step_response(double K, const ZieglerNicholsOptions& options);

ZieglerNicholsResult ziegler_nichols(const ZieglerNicholsOptions& options);

/// One random intrusion of the repulsion stage's kind: two points inside s_T of each other
/// (r₀ uniform in [0.02, 1] s_T, direction uniform), closing at up to max_approach_speed with a
/// tangential drift. Public so that the cerebellum's evaluation runs any backend on the same
/// kind of episode the gains were tuned on.
struct IntrusionEpisode {
  Eigen::Vector3d p_a, p_b;  ///< [µm]
  Eigen::Vector3d v_a, v_b;  ///< initial axis velocities [µm/s]
};
/// `options.episodes` intrusions drawn with `options.seed` (options.s_T, max_approach_speed).
std::vector<IntrusionEpisode> random_intrusions(const RepulsionTuningOptions& options);

}  // namespace neuroservo::control
