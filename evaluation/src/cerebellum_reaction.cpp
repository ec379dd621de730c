#include "neuroservo/evaluation/cerebellum_reaction.hpp"

#include <algorithm>
#include <cmath>

#include <neuroservo/control/axis.hpp>
#include <neuroservo/control/saturation.hpp>

namespace neuroservo::evaluation {

ReactionEpisode run_reaction(regions::Cerebellum& c, regions::Cerebellum* reference,
                             const control::IntrusionEpisode& ep, double s_T,
                             const ReactionOptions& o) {
  c.reset();
  if (reference) reference->reset();
  control::AxisState ax[6];
  for (int i = 0; i < 3; ++i) {
    ax[i] = {ep.p_a(i), ep.v_a(i)};
    ax[3 + i] = {ep.p_b(i), ep.v_b(i)};
  }
  auto s_now = [&] {
    return Eigen::Vector3d(ax[3].q - ax[0].q, ax[4].q - ax[1].q, ax[5].q - ax[2].q);
  };
  ReactionEpisode out;
  out.r0 = out.r_min = s_now().norm();
  for (int t = 0; t <= o.steps; ++t) {
    const Eigen::Vector3d s = s_now();
    const double r = s.norm();
    out.s.push_back(s);
    out.r_min = std::min(out.r_min, r);
    out.r_final = r;
    if (out.exit_step < 0 && r >= s_T - o.exit_tolerance) out.exit_step = t;
    if (t == o.steps) break;
    const auto k = static_cast<std::uint64_t>(t);
    const regions::CerebellumOut a = c.step(k, s, true);
    if (reference) {
      const regions::CerebellumOut b = reference->step(k, s, true);
      if (a.active || b.active) {
        const Eigen::Vector3d d = a.tau_tilde * (a.active ? 1.0 : 0.0) -
                                  b.tau_tilde * (b.active ? 1.0 : 0.0);
        out.torque_error.push_back(d.norm());
        out.torque_error_vec.push_back(d);
      }
    }
    const Eigen::VectorXd tau = control::saturate_norm(Eigen::VectorXd(a.tau), o.tau_max);
    for (int i = 0; i < 6; ++i) ax[i] = control::step_axis(o.axis, ax[i], tau(i), o.dt);
  }
  return out;
}

ReactionSummary summarise(const std::vector<ReactionEpisode>& eps) {
  ReactionSummary r;
  r.episodes = int(eps.size());
  long exit_sum = 0;
  double sq = 0;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sum2 = Eigen::Vector3d::Zero();
  r.final_r_min = eps.empty() ? 0 : eps.front().r_final;
  r.final_r_max = r.final_r_min;
  for (const ReactionEpisode& e : eps) {
    if (e.exit_step >= 0) {
      ++r.exited;
      exit_sum += e.exit_step;
      r.max_exit_steps = std::max(r.max_exit_steps, e.exit_step);
    }
    if (e.r_min >= e.r0) ++r.never_deeper;
    r.final_r_min = std::min(r.final_r_min, e.r_final);
    r.final_r_max = std::max(r.final_r_max, e.r_final);
    for (size_t i = 0; i < e.torque_error.size(); ++i) {
      sq += e.torque_error[i] * e.torque_error[i];
      sum += e.torque_error_vec[i];
      sum2 += e.torque_error_vec[i].cwiseProduct(e.torque_error_vec[i]);
      ++r.compared_steps;
    }
  }
  if (r.exited > 0) r.mean_exit_steps = double(exit_sum) / r.exited;
  if (r.compared_steps > 0) {
    const double n = double(r.compared_steps);
    r.torque_error_rms = std::sqrt(sq / n);
    r.torque_error_mean = sum / n;
    r.torque_error_std = (sum2 / n - r.torque_error_mean.cwiseProduct(r.torque_error_mean))
                             .cwiseMax(0.0)
                             .cwiseSqrt();
  }
  return r;
}

}  // namespace neuroservo::evaluation
