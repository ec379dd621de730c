#pragma once
/// @file planner_output.hpp
/// The terms of one PFC planning step (SPEC §3), as regions::Planning returns them: training
/// labels need each term, not only their bounded sum. The planner itself (how eq. 19 bounds the
/// sum) is regions::PlanningTeacher, built from AttractionPlanner, PredictiveRepulsion and
/// saturate_norm.
#include <Eigen/Core>

namespace neuroservo::control {

struct PlannerOutput {
  Eigen::VectorXd tau_p1;  ///< attraction (eq. 16)
  Eigen::VectorXd tau_p2;  ///< predictive repulsion (eq. 17)
  Eigen::VectorXd tau_p;   ///< τ_p1 + τ_p2 bounded in norm by τ_max (eq. 19)
};

}  // namespace neuroservo::control
