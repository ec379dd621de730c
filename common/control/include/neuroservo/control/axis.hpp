#pragma once
/// @file axis.hpp
/// Manipulator axis model of the paper (§III-B), shared by the simulated rig (sim/) and the gain
/// tuning (tuning.hpp): a stepper-motor axis as a first-order inertial
/// element followed by an integrator. The drive u of an axis is a commanded rate (µm/s or rad/s);
/// the axis rate v follows it with time constant τ_m, the position q integrates v:
///   τ_m dv/dt = −v + u,   dq/dt = v.
/// Stepped exactly under zero-order hold of u over dt, so the result does not depend on how a
/// control period is subdivided.
#include <cmath>
#include <stdexcept>
#include <string>

namespace neuroservo::control {

struct AxisParams {
  double time_constant_s = 0.05;  ///< τ_m > 0 [s]
};

struct AxisState {
  double q = 0.0;  ///< position [µm] or [rad]
  double v = 0.0;  ///< rate [µm/s] or [rad/s]
};

/// Advances one axis by dt under constant drive u (exact solution of the ODE).
inline AxisState step_axis(const AxisParams& p, AxisState s, double u, double dt) {
  if (!(p.time_constant_s > 0.0)) {
    throw std::invalid_argument("AxisParams.time_constant_s must be > 0, got " +
                                std::to_string(p.time_constant_s));
  }
  if (!(dt >= 0.0)) throw std::invalid_argument("dt must be >= 0, got " + std::to_string(dt));
  const double tau = p.time_constant_s;
  const double e = std::exp(-dt / tau);
  const double dv = s.v - u;
  AxisState n;
  n.v = u + dv * e;
  n.q = s.q + u * dt + dv * tau * (1.0 - e);
  return n;
}

}  // namespace neuroservo::control
