#pragma once
/// @file planner.hpp
/// The full PFC planning teacher (SPEC §3, eq. 19): τ_p = sat(τ_p1 + τ_p2, τ_max), attraction
/// plus predictive repulsion, saturated in norm. The gateway later adds the cerebellum's τ_r and
/// saturates again.
#include <Eigen/Core>
#include <vector>

#include "neuroservo/control/attraction.hpp"
#include "neuroservo/control/predictive.hpp"

namespace neuroservo::control {

struct PlannerParams {
  AttractionParams attraction;
  PredictiveParams predictive;
  double tau_max = 2000.0;  ///< drive norm bound τ_max > 0 (µm/s and rad/s mixed, as eq. 19)

  /// tau_max declared once (the check and the gains file's reader).
  static const io::Table<PlannerParams>& table();
};

/// Both parts of one planner step, before and after saturation (training labels need them).
struct PlannerOutput {
  Eigen::VectorXd tau_p1;  ///< attraction (eq. 16)
  Eigen::VectorXd tau_p2;  ///< predictive repulsion (eq. 17)
  Eigen::VectorXd tau_p;   ///< sat(τ_p1 + τ_p2) (eq. 19)
};

class Planner {
 public:
  explicit Planner(const PlannerParams& params);
  void set_params(const PlannerParams& params);
  const PlannerParams& params() const { return params_; }
  void reset() { attraction_.reset(); }

  PlannerOutput step(const Eigen::VectorXd& x, const Eigen::VectorXd& x_d,
                     const std::vector<PredictedDistance>& predictions);

 private:
  PlannerParams params_;
  AttractionPlanner attraction_;
  PredictiveRepulsion predictive_;
};

}  // namespace neuroservo::control
