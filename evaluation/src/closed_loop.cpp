#include "neuroservo/evaluation/closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#include <neuroservo/geometry/spherical.hpp>
#include <neuroservo/regions/backends.hpp>
#include <neuroservo/sim/truth_distance.hpp>

namespace neuroservo::evaluation {

std::string to_string(Controller c) {
  switch (c) {
    case Controller::predictive: return "predictive";
    case Controller::baseline: return "baseline";
    case Controller::attraction_cerebellum: return "attraction_cerebellum";
  }
  return "?";
}
std::string to_string(Perception p) {
  switch (p) {
    case Perception::vision: return "vision";
    case Perception::features: return "features";
    case Perception::truth: return "truth";
  }
  return "?";
}

Controller controller_from_string(const std::string& s) {
  if (s == "predictive") return Controller::predictive;
  if (s == "baseline") return Controller::baseline;
  if (s == "attraction_cerebellum") return Controller::attraction_cerebellum;
  throw std::invalid_argument("controller '" + s +
                              "': allowed values are predictive, baseline, attraction_cerebellum");
}

Perception perception_from_string(const std::string& s) {
  if (s == "vision") return Perception::vision;
  if (s == "features") return Perception::features;
  if (s == "truth") return Perception::truth;
  throw std::invalid_argument("perception '" + s + "': allowed values are vision, features, truth");
}

namespace {

void require(bool ok, const std::string& field, const std::string& allowed) {
  if (!ok) throw std::invalid_argument("LoopConfig." + field + ": must be " + allowed);
}

}  // namespace

void LoopConfig::validate() const {
  require(std::isfinite(period_s) && period_s > 0, "period_s", "finite and > 0");
  task.validate("LoopConfig.task");
  require(axis_max.allFinite() && (axis_max.array() > 0).all(), "axis_max", "10 finite values > 0");
  require(summary.expected_members >= 1 && summary.expected_members <= 1000,
          "summary.expected_members", "in [1, 1000]");
  require(predictor.horizon == summary.horizon, "predictor.horizon",
          "equal to summary.horizon (" + std::to_string(summary.horizon) + ")");
  episode.validate();
  calibration.validate();
}

// ---- InProcessLoop -------------------------------------------------------------------------

InProcessLoop::InProcessLoop(const LoopConfig& config, Controller controller,
                             Perception perception)
    : cfg_(config), controller_(controller), perception_(perception), rig_(config.rig) {
  cfg_.validate();
  rig_.set_closest_distance(sim::certified_closest_distance());
  if (perception_ == Perception::vision) renderer_.emplace(cfg_.rig.render);
  make_regions();
}

InProcessLoop::~InProcessLoop() = default;

void InProcessLoop::make_regions() {
  // Every region from regions/backends.hpp, with the configs its service reads.
  const auto& b = cfg_.backends;
  if (perception_ == Perception::vision)
    v1_ = regions::make_primary_visual_cortex(
        {b.v1, cfg_.calibration, cfg_.v1, b.v1_model, b.v1_stages, b.v1_snn});
  vh_ = regions::make_high_visual_cortex({b.vh, cfg_.calibration, cfg_.vh, b.vh_model});
  members_.clear();
  for (int m = 0; m < cfg_.summary.expected_members; ++m) {
    regions::PredictionMemberConfig mc{b.predictor, cfg_.predictor, b.predictor_model};
    mc.params.member = m;  // as the launch starts pfc_predict --member m
    members_.push_back(regions::make_predictor(mc));
  }
  summariser_ = regions::make_prediction_summariser({b.summary, cfg_.summary, b.summary_model});
  regions::PlanningServiceConfig pc;  // deadline_s is the service's (lockstep here: unused)
  pc.backend = b.planner;
  pc.calibration = cfg_.calibration;
  pc.params = cfg_.planner;
  pc.model = b.planner_model;
  pc.params.gains = cfg_.gains;
  planner_ = regions::make_planning(pc, cfg_.task);
  cerebellum_ =
      regions::make_cerebellum({b.cerebellum, cfg_.gains, b.cerebellum_model}, cfg_.task);
  control::BaselineParams bp = cfg_.gains.baseline_params(cfg_.task);
  bp.dt = cfg_.period_s;
  baseline_.emplace(bp);
  gateway::GatewayParams gp;
  gp.tau_max = cfg_.task.tau_max;
  gp.axis_max = cfg_.axis_max;
  gp.deadline_s = 1e9;  // lockstep in one process: no input can be late
  gp.inputs = {{"pfc", "pfc/torque", true},
               {controller_ == Controller::baseline ? "baseline" : "cerebellum", "-", true}};
  gateway_.emplace(gp);
}

template <class Self, class F>
void InProcessLoop::for_each_region(Self& self, F&& f) {
  f(regions::PrimaryVisualCortex::kName, self.v1_.get());
  f(regions::HighVisualCortex::kName, self.vh_.get());
  for (const auto& m : self.members_) f(regions::Predictor::kName, m.get());
  f(regions::PredictionSummariser::kName, self.summariser_.get());
  f(regions::Planning::kName, self.planner_.get());
  f(regions::Cerebellum::kName, self.cerebellum_.get());
}

regions::ShadowByRegion InProcessLoop::shadow_stats() const {
  regions::ShadowByRegion out;
  for_each_region(*this, [&](std::string_view name, const auto* region) {
    if (const auto* s = dynamic_cast<const regions::Shadowed*>(region))
      regions::add_shadow(out, name, s->shadow_stats());
  });
  return out;
}

void InProcessLoop::record_spikes(bool on) {
  for_each_region(*this, [&](std::string_view, auto* region) {
    if (auto* s = dynamic_cast<regions::SpikeSource*>(region)) s->record_spikes(on);
  });
}

std::vector<regions::NetworkSpikes> InProcessLoop::spikes() const {
  std::vector<regions::NetworkSpikes> out;
  for_each_region(*this, [&](std::string_view, const auto* region) {
    if (const auto* s = dynamic_cast<const regions::SpikeSource*>(region))
      out.insert(out.end(), s->last_spikes().begin(), s->last_spikes().end());
  });
  return out;
}

void InProcessLoop::start(const sim::Scenario& scenario) {
  rig_.reset(scenario.goal);
  x_d_ = rig_.state_x();  // what the rig publishes on task/goal
  rig_.reset(scenario.start);
  k_ = 0;
  make_regions();
}

const LoopStep& InProcessLoop::decide() {
  LoopStep& st = step_;
  st = LoopStep{};
  st.k = k_;
  st.truth = rig_.truth();
  const sim::Truth& t = st.truth;

  // v1/state.
  if (v1_) {
    const cv::Mat f1 = renderer_->render(rig_, 0, cfg_.render_seed * 1000003u + k_);
    const cv::Mat f2 = renderer_->render(rig_, 1, cfg_.render_seed * 1000003u + k_);
    st.seen = v1_->step(k_, f1, f2);
  } else {  // the exact features, valid where defined
    st.seen.x = t.x;
    for (int o = 0; o < task::kObjects; ++o)
      for (int c = 0; c < task::kCameras; ++c)
        st.seen.valid[task::view(o, c)] = std::isfinite(t.x.u(o, c)) && t.alpha_defined[o][c];
  }
  const task::StateX& x = st.seen.x;

  // vh/distance.
  if (perception_ == Perception::truth) {
    st.distance.valid = t.closest.has_value();
    if (t.closest) {
      st.distance.s = t.closest->s;
      st.distance.sph = geometry::to_spherical(t.closest->s);
      st.distance.sph.r = t.closest->r;
      st.distance.overlap = t.closest->overlap;
    }
  } else {
    st.distance = vh_->step(k_, x);
  }
  const regions::DistanceEstimate& d = st.distance;

  // pfc/prediction/member, pfc/prediction.
  if (controller_ != Controller::baseline) {
    std::vector<std::vector<Eigen::Vector3d>> preds;
    std::vector<int> who;  // member indices, for a summary with member slots
    for (auto& m : members_) {
      auto p = m->step(k_, d.s, d.valid);
      if (p.empty()) continue;
      preds.push_back(std::move(p));
      who.push_back(m->member());
    }
    st.summary = summariser_->summarise_members(k_, who, preds);
  }

  // pfc/torque: pfc_plan answers a non-finite state with a zero drive.
  if (x.allFinite()) {
    st.plan = planner_->step(k_, x, x_d_, st.summary, st.seen.valid);
    st.planned = true;
    st.tau_plan = controller_ == Controller::attraction_cerebellum ? st.plan.tau_p1 : st.plan.tau_p;
  }

  // cerebellum/torque (or the baseline's spring-damper in its place).
  if (controller_ == Controller::baseline) {
    if (d.valid) st.tau_reactive = baseline_->step(d.s);
  } else {
    st.cerebellum = cerebellum_->step(k_, d.s, d.valid);
    st.tau_reactive = st.cerebellum.tau;
  }

  // gateway/command: both inputs of step k, then the command.
  const auto now = gateway::Clock::now();
  gateway_->on_input(0, k_, st.tau_plan, now);
  const std::optional<gateway::CommandOut> cmd = gateway_->on_input(1, k_, st.tau_reactive, now);
  if (!cmd) throw std::logic_error("InProcessLoop: the gateway did not answer a complete step");
  st.command = *cmd;
  return st;
}

void InProcessLoop::advance() {
  // As the rig service: a safe stop halts the stages (no coasting), then steps with no drive.
  if (step_.command.mode == gateway::Mode::SafeStop) rig_.halt();
  rig_.step(step_.command.tau, cfg_.period_s);
  ++k_;
}

void InProcessLoop::advance_with(const task::Drive& tau) {
  rig_.step(gateway::bound(tau, cfg_.axis_max, cfg_.task.tau_max).tau, cfg_.period_s);
  ++k_;
}

// ---- run_episode ---------------------------------------------------------------------------

EpisodeResult run_episode(const LoopConfig& cfg, const sim::Scenario& scenario, int episode,
                          Controller controller, Perception perception) {
  InProcessLoop loop(cfg, controller, perception);
  loop.start(scenario);
  const bool spikes = cfg.record_trace && cfg.record_spikes;
  if (spikes) loop.record_spikes(true);
  const task::StateX& x_d = loop.goal();
  EpisodeResult res;
  res.episode = episode;
  res.controller = controller;
  res.perception = perception;
  res.crossing = scenario.crossing;
  res.straight_path_gap_um = scenario.min_path_gap_um;

  int in_tol = 0;
  for (int step = 0; step < cfg.episode.max_steps; ++step) {
    const LoopStep& st = loop.decide();
    const sim::Truth& t = st.truth;
    StepRecord rec;
    rec.k = st.k;
    if (t.closest) {
      rec.r = t.closest->r;
      rec.s = t.closest->s;
      rec.overlap = t.closest->overlap || t.closest->r <= 0.0;
    } else {
      rec.r = NAN;  // truth could not certify this step (never seen; counted as unknown)
    }
    std::tie(rec.goal_error_px, rec.goal_error_rad) = loop::goal_error(t.x, x_d);
    rec.views_valid = st.seen.valid;
    if (!st.seen.all_valid()) ++res.blind_steps;
    rec.x_est = st.seen.x;
    rec.x_true = t.x;
    if (st.distance.valid) rec.r_est = st.distance.sph.r;
    if (st.summary && st.summary->members > 0) {
      rec.r_pred = st.summary->mean[0].norm();
      rec.sigma_pred = st.summary->sigma[0];
    }
    if (st.planned) {
      rec.tau_attraction = st.plan.tau_p1.norm();
      rec.tau_predictive = st.plan.tau_p2.norm();
    }
    rec.tau_reactive = st.tau_reactive.norm();
    rec.tau = st.command.tau;
    rec.safe_stop = st.command.mode == gateway::Mode::SafeStop;
    if (rec.safe_stop) ++res.safe_stops;

    // Scoring (truth, like the episode monitor).
    ++res.steps;
    if (std::isfinite(rec.r)) {
      if (std::isnan(res.r_start)) res.r_start = rec.r;
      res.r_min = std::isnan(res.r_min) ? rec.r : std::min(res.r_min, rec.r);
      if (rec.r <= cfg.task.s_T) ++res.steps_inside;
    }
    if (rec.overlap) ++res.collision_steps;
    if (std::isnan(res.goal_error_px_start)) res.goal_error_px_start = rec.goal_error_px;
    res.goal_error_px = rec.goal_error_px;
    res.goal_error_rad = rec.goal_error_rad;
    in_tol = cfg.episode.within_tolerance(rec.goal_error_px, rec.goal_error_rad) ? in_tol + 1 : 0;
    if (spikes) rec.spikes = loop.spikes();
    if (cfg.record_trace) res.trace.push_back(std::move(rec));
    if (in_tol >= cfg.episode.settle_steps) {
      res.goal_reached = true;
      res.steps_to_goal = step - cfg.episode.settle_steps + 1;
      break;
    }
    loop.advance();
  }
  res.deepest_intrusion_um = std::isnan(res.r_min) ? 0.0 : std::max(0.0, cfg.task.s_T - res.r_min);
  res.shadow = loop.shadow_stats();
  return res;
}

}  // namespace neuroservo::evaluation
