/// `neuroservo tune`: the teacher controllers' gains, one stage per part of the gains file, each
/// rewriting only the keys it owns and its own '# <stage>:' provenance lines of one file
/// (control/gains_update.hpp), so no stage undoes another:
///  - repulsion: K_rs, K_rd (eqs. 13–15), Nelder–Mead on eq. 7 over seeded random intrusions on
///    the axis model (control/tuning.hpp);
///  - baseline: the ref. [6] spring-damper's k_s, k_d, the same way on the same intrusions;
///  - attraction: K_ap, K_ai (eq. 16), Ziegler–Nichols PI on the axis model;
///  - predictive: K_ar = k·I (eq. 17), a closed-loop sweep of k over seeded scenarios run in
///    lockstep in this process (evaluation::run_episode, exact features, the deployment files of
///    `neuroservo eval` with the gains of --out), as `neuroservo eval avoidance` runs them;
///  - all: the four in that order (predictive last: its loop runs the gains the others wrote).
/// The stages read the control period dt and the detachment ε from the file; s_T and τ_max are
/// the task's (options here, the rig config's task in the predictive stage's loop).
#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

#include "command.hpp"
#include "neuroservo/control/gains.hpp"
#include "neuroservo/control/gains_update.hpp"
#include "neuroservo/control/tuning.hpp"
#include "neuroservo/evaluation/closed_loop.hpp"
#include "neuroservo/evaluation/config.hpp"
#include "neuroservo/evaluation/report.hpp"
#include "neuroservo/regions/planning.hpp"
#include "neuroservo/sim/scenario.hpp"
#include "neuroservo/sim/truth_distance.hpp"
#include "neuroservo/task/task.hpp"
#include <opencv2/core.hpp>

namespace {

using namespace neuroservo;
using control::TuningStage;
using Planner = regions::PlanningTeacher::Params;

/// Options of the repulsion and baseline stages (their Nelder–Mead searches).
struct ReactionOptions {
  std::uint64_t seed = 1;
  int episodes = 256;
  int evaluations = 400;
  double s_T = task::TaskParams{}.s_T;
  double tau_max = task::TaskParams{}.tau_max;
};

/// Options of the predictive stage. Empty / −1 planner values: the pfc_plan file's.
struct PredictiveOptions {
  std::uint64_t seed = 1001;  ///< training scenarios: not `neuroservo eval`'s seed 1
  int episodes = 100;
  std::vector<double> k{1.3, 2.5, 5, 10, 20, 40, 80, 160};
  double target_ratio = 0.25;
  int jobs = 0;
  std::string saturation, blind_policy, boundary_attraction;
  int stall_steps = -1;
};

struct Options {
  std::string out = "config/control/gains.yaml";
  ReactionOptions reaction;
  PredictiveOptions predictive;
};

/// A finite number > 0 (CLI::PositiveNumber's message quotes the range up to DBL_MAX).
const CLI::Validator kPositive(
    [](std::string& v) -> std::string {
      char* end = nullptr;
      const double x = std::strtod(v.c_str(), &end);
      if (v.empty() || *end != '\0' || !std::isfinite(x) || !(x > 0))
        return "must be a finite number > 0, got '" + v + "'";
      return "";
    },
    "POSITIVE");

/// An option's value as a command line gives it back exactly (shortest round trip).
std::string arg(double v) {
  char buf[32];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
}

std::string num(double v) {
  std::ostringstream s;
  s << std::setprecision(6) << v;
  return s.str();
}

/// The file a stage updates: it must exist and be a valid gains file (its other keys are kept).
control::ControlGains read_out(const std::string& out) {
  if (!std::ifstream(out))
    throw std::runtime_error("--out: cannot read '" + out + "': a stage rewrites its own keys of "
                             "an existing gains file (start from a copy of "
                             "config/control/gains.yaml)");
  return control::load_gains(out);
}

void write_stage(const std::string& out, TuningStage stage, const control::ControlGains& g,
                 const std::vector<std::string>& provenance) {
  control::update_gains_file(out, stage, g, provenance);
  for (const auto& l : provenance) std::cout << to_string(stage) << ": " << l << "\n";
  std::cout << "updated " << out << ":";
  for (const auto& k : control::owned_keys(stage)) std::cout << " " << k;
  std::cout << "\n";
}

control::RepulsionTuningOptions reaction_tuning(const ReactionOptions& r,
                                                const control::ControlGains& g) {
  control::RepulsionTuningOptions o;
  o.seed = r.seed;
  o.episodes = r.episodes;
  o.max_evaluations = r.evaluations;
  o.s_T = r.s_T;
  o.tau_max = r.tau_max;
  o.dt = g.dt;  // the gains are for the file's control period and detachment
  o.epsilon = g.epsilon;
  return o;
}

std::string reaction_command(TuningStage stage, const ReactionOptions& r) {
  return "neuroservo tune " + to_string(stage) + " --seed " + std::to_string(r.seed) +
         " --episodes " + std::to_string(r.episodes) + " --evaluations " +
         std::to_string(r.evaluations) + " --s-T " + arg(r.s_T) + " --tau-max " +
         arg(r.tau_max);
}

std::string episodes_text(const control::RepulsionTuningOptions& o) {
  return "episodes: " + std::to_string(o.episodes) + " random intrusions (seed " +
         std::to_string(o.seed) +
         ") x " + std::to_string(o.steps) + " steps of " + num(o.dt) + " s, gamma_c = " +
         num(o.gamma_c) + " s^2, axis time constant " + num(o.axis.time_constant_s) +
         " s, s_T = " + num(o.s_T) + " um, tau_max = " + num(o.tau_max) + ", epsilon = " +
         num(o.epsilon) + " um";
}

/// 1000 fresh intrusions of the next seed: how the tuned reaction behaves on episodes it was not
/// tuned on.
std::string check_text(const control::ControlGains& g, bool baseline,
                       const control::RepulsionTuningOptions& o) {
  control::RepulsionTuningOptions fresh = o;
  fresh.seed = o.seed + 1;
  fresh.episodes = 1000;
  const control::ReactionStats s = control::reaction_stats(g, baseline, fresh);
  return "check, " + std::to_string(s.episodes) + " fresh intrusions (seed " +
         std::to_string(fresh.seed) + "): mean sum_t L_c " + num(s.mean_loss) +
         ", steps to r >= s_T - 0.5 um mean " + num(s.mean_exit_steps) + " max " +
         std::to_string(s.max_exit_steps) + ", final r [" + num(s.final_r_min) + ", " +
         num(s.final_r_max) + "] um";
}

void tune_repulsion(const Options& opt) {
  control::ControlGains g = read_out(opt.out);
  const control::RepulsionTuningOptions o = reaction_tuning(opt.reaction, g);
  const control::RepulsionTuningResult r = control::tune_repulsion(o);
  g.K_rs = r.K_rs;
  g.K_rd = r.K_rd;
  write_stage(opt.out, TuningStage::repulsion, g,
              {reaction_command(TuningStage::repulsion, opt.reaction), episodes_text(o),
               "K_rs, K_rd (eqs. 13-15): Nelder-Mead on log-gains, mean sum_t L_c per episode "
               "(eq. 7) " + num(r.loss_initial) + " -> " + num(r.loss) + " (" +
                   std::to_string(r.evaluations) + " evaluations)",
               check_text(g, false, o)});
}

void tune_baseline(const Options& opt) {
  control::ControlGains g = read_out(opt.out);
  const control::RepulsionTuningOptions o = reaction_tuning(opt.reaction, g);
  const control::BaselineTuningResult r = control::tune_baseline(o);
  g.baseline_k_s = r.k_s;
  g.baseline_k_d = r.k_d;
  write_stage(opt.out, TuningStage::baseline, g,
              {reaction_command(TuningStage::baseline, opt.reaction), episodes_text(o),
               "k_s, k_d (ref. [6]): Nelder-Mead on log-gains, mean sum_t L_c per episode "
               "(eq. 7) " + num(r.loss_initial) + " -> " + num(r.loss) + " (" +
                   std::to_string(r.evaluations) + " evaluations)",
               check_text(g, true, o)});
}

void tune_attraction(const Options& opt) {
  control::ControlGains g = read_out(opt.out);
  // Translation blocks (u_a, u_b) and rotation blocks (α_a, α_b), each on its axis model.
  const control::AxisParams translation_axis, rotation_axis;
  const auto t = control::ziegler_nichols({translation_axis, g.dt, 400});
  const auto r = control::ziegler_nichols({rotation_axis, g.dt, 400});
  g.K_ap = {t.K_ap, t.K_ap, r.K_ap, r.K_ap};
  g.K_ai = {t.K_ai, t.K_ai, r.K_ai, r.K_ai};
  write_stage(opt.out, TuningStage::attraction, g,
              {"neuroservo tune attraction",
               "K_ap, K_ai (eq. 16): Ziegler-Nichols PI on the axis model at dt = " + num(g.dt) +
                   " s: translation (time constant " + num(translation_axis.time_constant_s) +
                   " s) K_u = " + num(t.K_u) + ", T_u = " + num(t.T_u) +
                   " s; rotation (time constant " + num(rotation_axis.time_constant_s) +
                   " s) K_u = " + num(r.K_u) + ", T_u = " + num(r.T_u) + " s"});
}

void tune_predictive(const Options& opt) {
  const PredictiveOptions& po = opt.predictive;
  read_out(opt.out);
  evaluation::LoopFiles files;  // `neuroservo eval`'s defaults, with the gains being tuned
  files.gains = opt.out;
  evaluation::DeploymentConfig dc = evaluation::load_deployment(files);
  evaluation::LoopConfig lc = dc.loop;
  sim::SamplerConfig sc = dc.scenario;
  sc.seed = po.seed;
  if (!po.saturation.empty()) lc.planner.saturation = po.saturation;
  if (!po.blind_policy.empty()) lc.planner.blind_policy = po.blind_policy;
  if (po.stall_steps >= 0) lc.planner.stall_steps = po.stall_steps;
  if (!po.boundary_attraction.empty()) lc.planner.boundary_attraction = po.boundary_attraction;
  lc.record_trace = false;
  lc.validate();

  std::vector<double> ks = po.k;
  std::sort(ks.begin(), ks.end());
  ks.erase(std::unique(ks.begin(), ks.end()), ks.end());
  // configs[0]: the baseline (K_ar plays no part in it); configs[1 + i]: K_ar = ks[i]·I.
  std::vector<evaluation::LoopConfig> configs{lc};
  for (double k : ks) {
    configs.push_back(lc);
    configs.back().gains.K_ar = k * Eigen::Matrix3d::Identity();
  }
  sim::ScenarioSampler sampler(lc.rig, sc);
  sampler.set_closest_distance(sim::certified_closest_distance());
  std::vector<sim::Scenario> scenarios;
  for (int e = 0; e < po.episodes; ++e) scenarios.push_back(sampler.sample());

  const std::size_t runs = configs.size() * scenarios.size();
  std::vector<evaluation::EpisodeResult> results(runs);
  const int cores = static_cast<int>(std::thread::hardware_concurrency());
  const int jobs =
      std::max(1, std::min<int>(po.jobs > 0 ? po.jobs : cores, static_cast<int>(runs)));
  std::cerr << "tune predictive: " << ks.size() << " gains x " << po.episodes
            << " episodes (seed " << po.seed << ") + the baseline, exact features, " << jobs
            << " threads\n";
  if (jobs > 1) cv::setNumThreads(1);  // parallel over runs, as `neuroservo eval`
  std::atomic<std::size_t> next{0};
  std::size_t done = 0;
  const bool tty = ::isatty(STDERR_FILENO);  // progress for a terminal, not for a log
  std::mutex mutex;
  std::string error;
  auto worker = [&] {
    for (;;) {
      const std::size_t i = next++;
      if (i >= runs) return;
      const std::size_t c = i / scenarios.size(), e = i % scenarios.size();
      try {
        results[i] = evaluation::run_episode(
            configs[c], scenarios[e], static_cast<int>(e),
            c == 0 ? evaluation::Controller::baseline : evaluation::Controller::predictive,
            evaluation::Perception::features);
      } catch (const std::exception& ex) {
        std::lock_guard lock(mutex);
        if (error.empty()) error = ex.what();
        next = runs;
      }
      std::lock_guard lock(mutex);
      if (tty && (++done % std::max<std::size_t>(1, runs / 20) == 0 || done == runs))
        std::cerr << "\rtune predictive: " << done << "/" << runs << " runs" << std::flush;
    }
  };
  std::vector<std::thread> pool;
  for (int j = 0; j < jobs; ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (tty) std::cerr << "\n";
  if (!error.empty()) throw std::runtime_error(error);

  auto runs_of = [&](std::size_t c) {
    return std::vector<evaluation::EpisodeResult>(
        results.begin() + static_cast<std::ptrdiff_t>(c * scenarios.size()),
        results.begin() + static_cast<std::ptrdiff_t>((c + 1) * scenarios.size()));
  };
  const std::vector<evaluation::EpisodeResult> base = runs_of(0);
  const evaluation::ControllerSummary bs = evaluation::summarise(base);
  std::vector<std::string> table;
  std::optional<double> chosen;
  for (std::size_t i = 0; i < ks.size(); ++i) {
    const auto pred = runs_of(1 + i);
    const evaluation::ControllerSummary ps = evaluation::summarise(pred);
    const evaluation::Comparison cmp = evaluation::compare(pred, base);
    const bool ok = ps.episodes_with_collision == 0 && ps.goals_reached >= bs.goals_reached &&
                    std::isfinite(cmp.ratio) && cmp.ratio <= po.target_ratio;
    if (ok && !chosen) chosen = ks[i];
    std::ostringstream l;
    l << "  k " << num(ks[i]) << ": ratio " << std::fixed << std::setprecision(3) << cmp.ratio
      << std::setprecision(1) << " (" << cmp.predictive_mean_intrusion_um << " vs "
      << cmp.baseline_mean_intrusion_um << " um over " << cmp.episodes_either_intrudes
      << " episodes), collisions " << ps.episodes_with_collision << ", goals " << ps.goals_reached
      << "/" << ps.episodes << " (baseline " << bs.goals_reached << "), mean steps to goal "
      << ps.mean_steps_to_goal << " (baseline " << bs.mean_steps_to_goal << ")";
    table.push_back(l.str());
  }
  if (!chosen)
    throw std::runtime_error("predictive: no k of --k met the criteria (0 collisions, goal reach "
                             ">= the baseline's, ratio <= " + num(po.target_ratio) +
                             "): try larger values; " + opt.out + " is unchanged");

  std::string command = "neuroservo tune predictive --seed " + std::to_string(po.seed) +
                        " --episodes " + std::to_string(po.episodes) + " --k ";
  for (std::size_t i = 0; i < ks.size(); ++i) command += (i ? "," : "") + arg(ks[i]);
  command += " --target-ratio " + arg(po.target_ratio);
  if (!po.saturation.empty()) command += " --planner-saturation " + po.saturation;
  if (!po.blind_policy.empty()) command += " --blind-policy " + po.blind_policy;
  if (po.stall_steps >= 0) command += " --stall-steps " + std::to_string(po.stall_steps);
  if (!po.boundary_attraction.empty())
    command += " --boundary-attraction " + po.boundary_attraction;
  std::vector<std::string> provenance{
      command,
      "episodes: " + std::to_string(po.episodes) + " closed-loop scenarios (seed " +
          std::to_string(po.seed) + "), exact features, neuroservo eval's deployment files; "
          "pfc_plan saturation " + lc.planner.saturation + ", blind_policy " +
          lc.planner.blind_policy + ", stall_steps " + std::to_string(lc.planner.stall_steps) +
          ", boundary_attraction " + lc.planner.boundary_attraction,
      "K_ar = k I (eq. 17), the smallest k with 0 collisions, goal reach >= the baseline's and a "
      "ratio of mean deepest intrusions (over the episodes where either intrudes) <= " +
          num(po.target_ratio) + ": k = " + num(*chosen)};
  provenance.insert(provenance.end(), table.begin(), table.end());
  control::ControlGains g = read_out(opt.out);
  g.K_ar = *chosen * Eigen::Matrix3d::Identity();
  write_stage(opt.out, TuningStage::predictive, g, provenance);
}

void add_out(CLI::App* app, Options& o) {
  app->add_option("--out", o.out,
                  "Gains file to update (it must exist: the stage rewrites only its own keys and "
                  "'# <stage>:' lines, and keeps the rest byte for byte)")
      ->capture_default_str();
}

void add_reaction(CLI::App* app, ReactionOptions& r, bool all) {
  app->add_option("--seed", r.seed,
                  all ? "Seed of the repulsion and baseline stages' random intrusion episodes"
                      : "Seed of the random intrusion episodes")
      ->capture_default_str();
  if (all) return;  // `all` runs the stages' defaults otherwise
  app->add_option("--episodes", r.episodes, "Random intrusions per loss evaluation")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  app->add_option("--evaluations", r.evaluations, "Nelder-Mead budget (loss evaluations)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  app->add_option("--s-T", r.s_T, "The task's s_T, region thickness [um]")
      ->capture_default_str()
      ->check(kPositive);
  app->add_option("--tau-max", r.tau_max, "The task's tau_max, the drive norm bound (eq. 19)")
      ->capture_default_str()
      ->check(kPositive);
}

void add_predictive(CLI::App* app, PredictiveOptions& p, bool all) {
  if (all) {
    app->add_option("--predictive-seed", p.seed, "Scenario seed of the predictive stage")
        ->capture_default_str();
  } else {
    app->add_option("--seed", p.seed,
                    "Scenario seed (training scenarios: not neuroservo eval's default 1)")
        ->capture_default_str();
    app->add_option("--episodes", p.episodes, "Scenarios, each run with every k and the baseline")
        ->capture_default_str()
        ->check(CLI::Range(1, 1000000));
  }
  app->add_option("--k", p.k, "Gains k to try, K_ar = k I [1/s], comma-separated")
      ->delimiter(',')
      ->capture_default_str()
      ->check(kPositive);
  app->add_option("--target-ratio", p.target_ratio,
                  "Largest ratio of the predictive to the baseline mean deepest intrusion")
      ->capture_default_str()
      ->check(kPositive);
  app->add_option("--jobs,-j", p.jobs,
                  "Threads (0: one per core); the result does not depend on it")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  app->add_option("--planner-saturation", p.saturation,
                  "pfc_plan's saturation (eq. 19). Default: the pfc_plan file's")
      ->check(CLI::IsMember(Planner::kSaturationValues));
  app->add_option("--blind-policy", p.blind_policy,
                  "pfc_plan's blind_policy. Default: the pfc_plan file's")
      ->check(CLI::IsMember(Planner::kBlindPolicyValues));
  app->add_option("--stall-steps", p.stall_steps,
                  "pfc_plan's stall_steps (0: never retreat). Default: the pfc_plan file's")
      ->check(CLI::Range(0, 10000));
  app->add_option("--boundary-attraction", p.boundary_attraction,
                  "pfc_plan's boundary_attraction. Default: the pfc_plan file's")
      ->check(CLI::IsMember(Planner::kBoundaryAttractionValues));
}

}  // namespace

static neuroservo::cli::Registration reg{
    "tune",
    "Tune the teacher controllers' gains, one stage at a time, into one gains file (a stage "
    "rewrites only its own keys)",
    [](CLI::App& app) -> neuroservo::cli::Run {
      auto opt = std::make_shared<Options>();
      app.require_subcommand(0, 1);  // none: a message naming the stages (below)
      CLI::App* rep = app.add_subcommand(
          "repulsion", "repulsion.K_rs, K_rd (eqs. 13-15): Nelder-Mead on eq. 7 over seeded "
                       "random intrusions on the axis model (dt, epsilon: the file's)");
      CLI::App* base = app.add_subcommand(
          "baseline", "baseline.k_s, k_d (ref. [6]): as the repulsion stage, same intrusions");
      CLI::App* att = app.add_subcommand(
          "attraction", "attraction.K_ap, K_ai (eq. 16): Ziegler-Nichols PI on the axis model "
                        "(dt: the file's)");
      CLI::App* pred = app.add_subcommand(
          "predictive",
          "predictive.K_ar = k I (eq. 17): seeded closed-loop episodes (exact features, neuroservo "
          "eval's deployment files, run from the repository root) with each k and the "
          "baseline; the smallest k with no collision, goal reach >= the baseline's and mean "
          "deepest intrusion <= --target-ratio of the baseline's");
      CLI::App* all = app.add_subcommand(
          "all", "repulsion, baseline, attraction, then predictive (on the gains the others "
                 "wrote), each with its defaults but for the options below");
      for (CLI::App* s : {rep, base, att, pred, all}) add_out(s, *opt);
      add_reaction(rep, opt->reaction, false);
      add_reaction(base, opt->reaction, false);
      add_predictive(pred, opt->predictive, false);
      add_reaction(all, opt->reaction, true);
      add_predictive(all, opt->predictive, true);
      return [opt, rep, base, att, pred, all] {
        if (!rep->parsed() && !base->parsed() && !att->parsed() && !pred->parsed() &&
            !all->parsed()) {
          std::cerr << "neuroservo tune: name a stage: repulsion, baseline, attraction, "
                       "predictive or all (neuroservo tune --help)\n";
          return 2;
        }
        if (rep->parsed()) tune_repulsion(*opt);
        if (base->parsed()) tune_baseline(*opt);
        if (att->parsed()) tune_attraction(*opt);
        if (pred->parsed()) tune_predictive(*opt);
        if (all->parsed()) {
          tune_repulsion(*opt);
          tune_baseline(*opt);
          tune_attraction(*opt);
          tune_predictive(*opt);
        }
        return 0;
      };
    }};
