#include "neuroservo/evaluation/closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#include <neuroservo/control/baseline.hpp>
#include <neuroservo/regions/cerebellum.hpp>
#include <neuroservo/regions/planning.hpp>
#include <neuroservo/regions/prediction.hpp>
#include <neuroservo/sim/render.hpp>
#include <neuroservo/sim/rig.hpp>
#include <neuroservo/sim/truth_distance.hpp>

namespace neuroservo::evaluation {

std::string to_string(Controller c) { return c == Controller::predictive ? "predictive" : "baseline"; }
std::string to_string(Perception p) { return p == Perception::vision ? "vision" : "features"; }

Controller controller_from_string(const std::string& s) {
  if (s == "predictive") return Controller::predictive;
  if (s == "baseline") return Controller::baseline;
  throw std::invalid_argument("controller '" + s + "': allowed values are predictive, baseline");
}

Perception perception_from_string(const std::string& s) {
  if (s == "vision") return Perception::vision;
  if (s == "features") return Perception::features;
  throw std::invalid_argument("perception '" + s + "': allowed values are vision, features");
}

namespace {

void require(bool ok, const std::string& field, const std::string& allowed) {
  if (!ok) throw std::invalid_argument("LoopConfig." + field + ": must be " + allowed);
}

using Vec12 = Eigen::Matrix<double, 12, 1>;

}  // namespace

void LoopConfig::validate() const {
  require(std::isfinite(period_s) && period_s > 0, "period_s", "finite and > 0");
  require(std::isfinite(s_T) && s_T > 0, "s_T", "finite and > 0 [um]");
  require(std::isfinite(tau_max) && tau_max > 0, "tau_max", "finite and > 0");
  require(axis_max.allFinite() && (axis_max.array() > 0).all(), "axis_max", "10 finite values > 0");
  require(summary.expected_members >= 1 && summary.expected_members <= 1000,
          "summary.expected_members", "in [1, 1000]");
  require(predictor.horizon == summary.horizon, "predictor.horizon",
          "equal to summary.horizon (" + std::to_string(summary.horizon) + ")");
  episode.validate();
  calibration.validate();
}

EpisodeResult run_episode(const LoopConfig& cfg, const sim::Scenario& scenario, int episode,
                          Controller controller, Perception perception) {
  cfg.validate();
  EpisodeResult res;
  res.episode = episode;
  res.controller = controller;
  res.perception = perception;
  res.crossing = scenario.crossing;
  res.straight_path_gap_um = scenario.min_path_gap_um;

  sim::Rig rig(cfg.rig);
  rig.set_closest_distance(sim::certified_closest_distance());
  rig.reset(scenario.goal);
  const Vec12 x_d = rig.state_x();  // what the rig publishes on task/goal
  rig.reset(scenario.start);

  // The regions, configured as the teacher services configure them.
  std::optional<sim::Renderer> renderer;
  std::optional<regions::VisualCortexTeacher> v1;
  if (perception == Perception::vision) {
    renderer.emplace(cfg.rig.render);
    v1.emplace(cfg.calibration, cfg.v1);
  }
  const regions::HighVisualCortexTeacher vh(cfg.calibration, cfg.vh);
  std::vector<regions::PredictionMember> members;
  for (int m = 0; m < cfg.summary.expected_members; ++m) {
    regions::PredictionMember::Params p = cfg.predictor;
    p.member = m;
    members.emplace_back(p);
  }
  regions::PlanningTeacher::Params pp = cfg.planner;
  pp.gains = cfg.gains;
  pp.s_T = cfg.s_T;
  pp.tau_max = cfg.tau_max;
  regions::PlanningTeacher planner(cfg.calibration, pp);
  regions::CerebellumTeacher::Params cp;
  cp.repulsion = cfg.gains.repulsion_params();
  cp.repulsion.s_T = cfg.s_T;
  regions::CerebellumTeacher cerebellum(cp);
  control::BaselineParams bp = cfg.gains.baseline_params();
  bp.s_T = cfg.s_T;
  bp.dt = cfg.period_s;
  control::BaselineSpringDamper baseline(bp);
  gateway::GatewayParams gp;
  gp.tau_max = cfg.tau_max;
  gp.axis_max = cfg.axis_max;
  gp.deadline_s = 1e9;  // lockstep in one process: no input can be late
  gp.inputs = {{"pfc", "pfc/torque", true},
               {controller == Controller::predictive ? "cerebellum" : "baseline", "-", true}};
  gateway::Gateway gate(gp);

  int in_tol = 0;
  for (int step = 0; step < cfg.episode.max_steps; ++step) {
    const std::uint64_t k = static_cast<std::uint64_t>(step);
    const sim::Truth t = rig.truth();
    StepRecord rec;
    rec.k = k;
    if (t.closest) {
      rec.r = t.closest->r;
      rec.s = t.closest->s;
      rec.overlap = t.closest->overlap || t.closest->r <= 0.0;
    } else {
      rec.r = NAN;  // truth could not certify this step (never seen; counted as unknown)
    }
    std::tie(rec.goal_error_px, rec.goal_error_rad) = goal_error(t.x, x_d);

    // Perception: what V1 would publish on v1/state.
    Vec12 x;
    if (v1) {
      const cv::Mat f1 = renderer->render(rig, 0, cfg.render_seed * 1000003u + k);
      const cv::Mat f2 = renderer->render(rig, 1, cfg.render_seed * 1000003u + k);
      const regions::VisualState st = v1->step(f1, f2);
      x = st.x;
      rec.views_valid = st.valid;
    } else {
      x = t.x;
      for (int o = 0; o < 2; ++o)
        for (int c = 0; c < 2; ++c)
          rec.views_valid[2 * o + c] = std::isfinite(x[4 * o + 2 * c]) && t.alpha_defined[o][c];
    }
    if (!rec.views_valid[0] || !rec.views_valid[1] || !rec.views_valid[2] || !rec.views_valid[3])
      ++res.blind_steps;
    rec.x_est = x;
    rec.x_true = t.x;

    // VH and the two controllers.
    const regions::DistanceEstimate d = vh.estimate(x);
    if (d.valid) rec.r_est = d.sph.r;
    Eigen::Matrix<double, 10, 1> tau_pfc = Eigen::Matrix<double, 10, 1>::Zero();
    Eigen::Matrix<double, 10, 1> tau_rep = Eigen::Matrix<double, 10, 1>::Zero();
    std::optional<regions::SummaryOut> summary;
    if (controller == Controller::predictive) {
      std::vector<std::vector<Eigen::Vector3d>> preds;
      for (auto& m : members) {
        auto p = m.step(k, d.s, d.valid);
        if (!p.empty()) preds.push_back(std::move(p));
      }
      summary = regions::PredictionSummary::summarise(k, preds, cfg.summary.horizon);
      if (summary->members > 0) {
        rec.r_pred = summary->mean[0].norm();
        rec.sigma_pred = summary->sigma[0];
      }
    }
    if (x.allFinite()) {  // pfc_plan answers a non-finite state with a zero drive
      const control::PlannerOutput out = planner.step(k, x, x_d, summary, rec.views_valid);
      tau_pfc = out.tau_p;
      rec.tau_attraction = out.tau_p1.norm();
      rec.tau_predictive = out.tau_p2.norm();
    }
    if (controller == Controller::predictive) {
      tau_rep = cerebellum.step(k, d.s, d.valid).tau;
    } else if (d.valid) {
      tau_rep = baseline.step(d.s);
    }
    rec.tau_reactive = tau_rep.norm();

    // Gateway rules: both inputs of step k, then the command.
    const auto now = gateway::Clock::now();
    gate.on_input(0, k, tau_pfc, now);
    const std::optional<gateway::CommandOut> cmd = gate.on_input(1, k, tau_rep, now);
    if (!cmd) throw std::logic_error("run_episode: the gateway did not answer a complete step");
    rec.tau = cmd->tau;
    rec.safe_stop = cmd->mode == gateway::Mode::SafeStop;
    if (rec.safe_stop) ++res.safe_stops;

    // Scoring (truth, like the episode monitor).
    ++res.steps;
    if (std::isfinite(rec.r)) {
      if (std::isnan(res.r_start)) res.r_start = rec.r;
      res.r_min = std::isnan(res.r_min) ? rec.r : std::min(res.r_min, rec.r);
      if (rec.r <= cfg.s_T) ++res.steps_inside;
    }
    if (rec.overlap) ++res.collision_steps;
    if (std::isnan(res.goal_error_px_start)) res.goal_error_px_start = rec.goal_error_px;
    res.goal_error_px = rec.goal_error_px;
    res.goal_error_rad = rec.goal_error_rad;
    in_tol = cfg.episode.within_tolerance(rec.goal_error_px, rec.goal_error_rad) ? in_tol + 1 : 0;
    if (cfg.record_trace) res.trace.push_back(rec);
    if (in_tol >= cfg.episode.settle_steps) {
      res.goal_reached = true;
      res.steps_to_goal = step - cfg.episode.settle_steps + 1;
      break;
    }
    rig.step(cmd->tau, cfg.period_s);
  }
  res.deepest_intrusion_um = std::isnan(res.r_min) ? 0.0 : std::max(0.0, cfg.s_T - res.r_min);
  return res;
}

}  // namespace neuroservo::evaluation
