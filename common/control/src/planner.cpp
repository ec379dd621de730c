#include "neuroservo/control/planner.hpp"

#include "checks.hpp"
#include "neuroservo/control/saturation.hpp"

namespace neuroservo::control {

Planner::Planner(const PlannerParams& params)
    : params_(params), attraction_(params.attraction), predictive_(params.predictive) {
  detail::check_positive("PlannerParams.tau_max", params.tau_max);
}

void Planner::set_params(const PlannerParams& p) {
  detail::check_positive("PlannerParams.tau_max", p.tau_max);
  const AttractionPlanner check(p.attraction);  // validate both before changing anything
  const PredictiveRepulsion r(p.predictive);
  attraction_.set_params(p.attraction);  // keeps x_{t−1} across a parameter change
  predictive_ = r;
  params_ = p;
}

PlannerOutput Planner::step(const Eigen::VectorXd& x, const Eigen::VectorXd& x_d,
                            const std::vector<PredictedDistance>& predictions) {
  PlannerOutput out;
  out.tau_p2 = predictive_.drive(predictions);  // validates before the attraction state moves
  out.tau_p1 = attraction_.step(x, x_d);
  out.tau_p = saturate_norm(out.tau_p1 + out.tau_p2, params_.tau_max);
  return out;
}

}  // namespace neuroservo::control
