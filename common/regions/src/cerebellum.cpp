#include "neuroservo/regions/cerebellum.hpp"

namespace neuroservo::regions {

CerebellumTeacher::CerebellumTeacher() : CerebellumTeacher(Params{}) {}

CerebellumTeacher::CerebellumTeacher(const Params& params) : controller_(params.repulsion) {
  params_ = params;
}

void CerebellumTeacher::set_params(const Params& params) {
  controller_.set_params(params.repulsion);  // validates
  params_ = params;
}

void CerebellumTeacher::set_task(const task::TaskParams& task) {
  task.validate("task/goal");
  Params p = params_;
  p.repulsion.s_T = task.s_T;
  set_params(p);
}

void CerebellumTeacher::reset() {
  controller_.reset();
  last_step_.reset();
}

CerebellumOut CerebellumTeacher::step(std::uint64_t k, const Eigen::Vector3d& s, bool valid) {
  CerebellumOut out;
  if (!valid || !s.allFinite()) return out;
  if (last_step_ && *last_step_ == k) {
    controller_.set_state(state_before_last_);
  } else {
    state_before_last_ = controller_.state();
  }
  last_step_ = k;
  const Eigen::VectorXd tau = controller_.step(s);
  out.tau = tau;
  out.tau_tilde = controller_.last_tau_tilde();
  out.active = s.norm() <= params_.repulsion.s_T;
  if (!out.active) out.tau.setZero();
  return out;
}

}  // namespace neuroservo::regions
