#include "neuroservo/control/planner.hpp"

#include "checks.hpp"
#include "neuroservo/control/saturation.hpp"

namespace neuroservo::control {

const io::Table<PlannerParams>& PlannerParams::table() {
  static const io::Table<PlannerParams> t{
      "PlannerParams",
      {{&PlannerParams::tau_max, {"tau_max", io::positive(), "",
                                  "drive norm bound (eq. 19; µm/s and rad/s mixed)"}}}};
  return t;
}

Planner::Planner(const PlannerParams& params)
    : params_(params), attraction_(params.attraction), predictive_(params.predictive) {
  PlannerParams::table().check(params);
}

void Planner::set_params(const PlannerParams& p) {
  PlannerParams::table().check(p);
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
