#pragma once
/// @file saturation.hpp
/// Drive limits applied before a command reaches the rig (SPEC §3, eq. 19). The gateway calls
/// these on sat(τ_p + τ_r); the planner calls saturate_norm on τ_p. Pure functions, no state.
#include <Eigen/Core>

namespace neuroservo::control {

/// Eq. 19: returns tau unchanged when |tau| ≤ tau_max, else tau scaled to norm tau_max (direction
/// kept, so a saturated repulsion still points out of the region).
/// Throws std::invalid_argument if tau_max is not a finite value > 0 or tau has a non-finite entry.
Eigen::VectorXd saturate_norm(const Eigen::VectorXd& tau, double tau_max);

/// Per-axis limits: each entry clamped to [−axis_max(i), +axis_max(i)] (a stage's own rate limit).
/// Throws std::invalid_argument if the sizes differ, an axis_max entry is not finite and > 0, or
/// tau has a non-finite entry.
Eigen::VectorXd clamp_axes(const Eigen::VectorXd& tau, const Eigen::VectorXd& axis_max);

/// True when every entry is finite (no NaN/Inf); an empty vector is finite. The gateway uses it
/// to drop a corrupted command instead of passing it to the hardware.
bool all_finite(const Eigen::VectorXd& v);

}  // namespace neuroservo::control
