/// `neuroservo eval avoidance`: the paper's collision-avoidance comparison (Fig. 11) over seeded
/// episodes. Each episode is a sim::ScenarioSampler start/goal pair (the same sequence the rig
/// service plays with `scenario.episode: E`), run in lockstep in one process
/// (evaluation::run_episode) once with the predictive controller and once with the baseline; the
/// (episode, controller) runs are spread over --jobs threads. Writes DIR/summary.json and
/// DIR/traces/episode_EEEE_<controller>.csv; tools/plot/fig11.py draws the figure from them.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "command.hpp"
#include "eval_control.hpp"
#include "eval_faults.hpp"
#include "eval_perception.hpp"
#include "eval_report.hpp"
#include "neuroservo/control/gains.hpp"
#include "neuroservo/evaluation/closed_loop.hpp"
#include "neuroservo/evaluation/config.hpp"
#include "neuroservo/evaluation/report.hpp"
#include "neuroservo/io/home.hpp"
#include "neuroservo/io/runtime.hpp"
#include "neuroservo/loop/episode_rules.hpp"
#include "neuroservo/regions/calibration.hpp"
#include "neuroservo/regions/planning.hpp"
#include "neuroservo/regions/visual_cortex.hpp"
#include "neuroservo/sim/scenario.hpp"
#include "neuroservo/sim/truth_distance.hpp"
#include <opencv2/core.hpp>

namespace {

using namespace neuroservo;
namespace fs = std::filesystem;

using Planner = regions::PlanningTeacher::Params;
using V1 = regions::VisualCortexTeacher::Params;

constexpr const char* kGenerator = "neuroservo eval avoidance 1";

struct Options {
  int episodes = 20;
  int first_episode = 0;
  std::uint64_t seed = 1;
  std::string out;
  std::string perception = "vision";
  std::vector<std::string> controllers{"predictive", "baseline"};
  int jobs = 0;
  int max_steps = -1;  ///< −1: the episode monitor file's max_steps
  std::string backends = "teacher";  ///< the region files' folder (evaluation::kBackends)
  evaluation::LoopFiles files;  ///< the deployment's config files (defaults: the home's)
  // Overrides of the region files' values; empty / −1: as the file (files.pfc_plan, files.v1).
  std::string saturation;     ///< PlanningTeacher::Params::saturation
  int max_blind_steps = -1;   ///< PlanningTeacher::Params::max_blind_steps
  std::string blind_policy;   ///< PlanningTeacher::Params::blind_policy
  std::string hidden_partner;  ///< PlanningTeacher::Params::hidden_partner
  double hidden_partner_band_um = -1;  ///< PlanningTeacher::Params::hidden_partner_band_um
  int stall_steps = -1;       ///< PlanningTeacher::Params::stall_steps
  std::string retreat_along;  ///< PlanningTeacher::Params::retreat_along
  std::string boundary_attraction;  ///< PlanningTeacher::Params::boundary_attraction
  double boundary_band_um = -1;     ///< PlanningTeacher::Params::boundary_band_um
  std::string hidden_motion;  ///< VisualCortexTeacher::Params::hidden_motion
  double gate_px = -1;        ///< VisualCortexTeacher::Params::gate_px
  bool traces = true;
  bool spikes = false;  ///< also traces/episode_EEEE_<controller>_spikes.csv (Fig. 13's rasters)
  bool force = false;
};

/// Names the option of a file that cannot be read (load_deployment only knows the path) and, for
/// a default (`fallback`, the home's), where it was looked for.
void require_readable(const std::string& path, const std::string& fallback,
                      const std::string& option) {
  if (std::ifstream(path)) return;
  throw std::runtime_error(
      option + ": cannot read '" + path + "'" +
      (path == fallback ? " (" + io::default_hint("pass " + option + " FILE") + ")" : ""));
}

class Progress {
 public:
  explicit Progress(int total) : total_(total), t0_(std::chrono::steady_clock::now()) {}
  void done(const evaluation::EpisodeResult& r) {
    std::lock_guard lock(mutex_);
    ++done_;
    if (r.collision_steps > 0) ++collisions_[r.controller == evaluation::Controller::predictive];
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    const double eta = done_ ? el / done_ * (total_ - done_) : 0.0;
    std::cerr << "\reval: " << done_ << "/" << total_ << " runs, " << std::fixed
              << std::setprecision(0) << el << " s elapsed, ~" << eta << " s left; runs with a "
              << "collision: predictive " << collisions_[1] << ", baseline " << collisions_[0]
              << "   " << std::flush;
  }
  void finish() { std::cerr << "\n"; }

 private:
  std::mutex mutex_;
  int total_, done_ = 0;
  int collisions_[2] = {0, 0};
  std::chrono::steady_clock::time_point t0_;
};

int run_avoidance(const Options& o) {
  io::install_signal_handlers();  // Ctrl-C: finish the runs in flight, write nothing partial
  const fs::path out(o.out);
  if (fs::exists(out / "summary.json") && !o.force)
    throw std::runtime_error("--out: '" + (out / "summary.json").string() +
                             "' exists; pass --force to overwrite it or choose another --out");
  const evaluation::LoopFiles home(o.backends);  // the defaults
  require_readable(o.files.rig, home.rig, "--rig");
  require_readable(o.files.gateway, home.gateway, "--gateway");
  require_readable(o.files.calibration, home.calibration, "--calibration");
  require_readable(o.files.gains, home.gains, "--gains");
  require_readable(o.files.v1, home.v1, "--v1");
  require_readable(o.files.vh, home.vh, "--vh");
  require_readable(o.files.pfc_plan, home.pfc_plan, "--pfc-plan");
  require_readable(o.files.pfc_predict, home.pfc_predict, "--pfc-predict");
  require_readable(o.files.pfc_summary, home.pfc_summary, "--pfc-summary");
  require_readable(o.files.cerebellum, home.cerebellum, "--cerebellum");
  require_readable(o.files.episode_monitor, home.episode_monitor, "--episode-monitor");
  evaluation::DeploymentConfig dc = evaluation::load_deployment(o.files);
  evaluation::LoopConfig& lc = dc.loop;
  sim::SamplerConfig& sc = dc.scenario;
  sc.seed = o.seed;  // scenario.episode of the rig config is replaced by the episode range
  if (o.max_steps > 0) lc.episode.max_steps = o.max_steps;
  if (!o.saturation.empty()) lc.planner.saturation = o.saturation;
  if (o.max_blind_steps >= 0) lc.planner.max_blind_steps = o.max_blind_steps;
  if (!o.blind_policy.empty()) lc.planner.blind_policy = o.blind_policy;
  if (!o.hidden_partner.empty()) lc.planner.hidden_partner = o.hidden_partner;
  if (o.hidden_partner_band_um >= 0) lc.planner.hidden_partner_band_um = o.hidden_partner_band_um;
  if (o.stall_steps >= 0) lc.planner.stall_steps = o.stall_steps;
  if (!o.retreat_along.empty()) lc.planner.retreat_along = o.retreat_along;
  if (!o.boundary_attraction.empty()) lc.planner.boundary_attraction = o.boundary_attraction;
  if (o.boundary_band_um >= 0) lc.planner.boundary_band_um = o.boundary_band_um;
  if (!o.hidden_motion.empty()) lc.v1.hidden_motion = o.hidden_motion;
  if (o.gate_px >= 0) lc.v1.gate_px = o.gate_px;
  lc.record_trace = o.traces;
  lc.record_spikes = o.spikes;
  lc.validate();
  const evaluation::Perception perception = evaluation::perception_from_string(o.perception);
  std::vector<evaluation::Controller> controllers;
  for (const auto& c : o.controllers) controllers.push_back(evaluation::controller_from_string(c));

  fs::create_directories(out / "traces");

  // Scenarios in the sampler's order (sequential: each depends on the draws before it).
  sim::ScenarioSampler sampler(lc.rig, sc);
  sampler.set_closest_distance(sim::certified_closest_distance());
  std::vector<sim::Scenario> scenarios;
  for (int e = 0; e < o.first_episode + o.episodes; ++e) {
    sim::Scenario s = sampler.sample();
    if (e >= o.first_episode) scenarios.push_back(s);
  }

  struct Item {
    int episode;
    evaluation::Controller controller;
  };
  std::vector<Item> items;
  for (int i = 0; i < o.episodes; ++i)
    for (auto c : controllers) items.push_back({o.first_episode + i, c});
  std::vector<evaluation::EpisodeResult> results(items.size());
  const int jobs = std::max(1, std::min<int>(o.jobs > 0 ? o.jobs : std::thread::hardware_concurrency(),
                                             static_cast<int>(items.size())));
  std::cerr << "eval avoidance: " << o.episodes << " episodes (seed " << o.seed << ", from "
            << o.first_episode << ") x " << controllers.size() << " controllers, perception "
            << o.perception << ", " << jobs << " threads, up to " << lc.episode.max_steps
            << " steps each\n";
  // Parallelism is over runs; OpenCV's own thread pool inside each run would only oversubscribe.
  if (jobs > 1) cv::setNumThreads(1);
  Progress progress(static_cast<int>(items.size()));
  std::atomic<std::size_t> next{0};
  std::mutex error_mutex;
  std::string error;
  const auto t0 = std::chrono::steady_clock::now();
  auto worker = [&] {
    for (;;) {
      const std::size_t i = next++;
      if (i >= items.size() || io::shutdown_requested()) return;
      try {
        const Item& it = items[i];
        results[i] = evaluation::run_episode(lc, scenarios[it.episode - o.first_episode],
                                             it.episode, it.controller, perception);
        if (o.traces) {
          std::ostringstream name;
          name << "episode_" << std::setw(4) << std::setfill('0') << it.episode << '_'
               << evaluation::to_string(it.controller);
          evaluation::save_trace_csv((out / "traces" / (name.str() + ".csv")).string(), results[i]);
          if (o.spikes)
            evaluation::save_spikes_csv((out / "traces" / (name.str() + "_spikes.csv")).string(),
                                        results[i]);
          results[i].trace.clear();
          results[i].trace.shrink_to_fit();
        }
        progress.done(results[i]);
      } catch (const std::exception& e) {
        std::lock_guard lock(error_mutex);
        if (error.empty()) error = e.what();
        next = items.size();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int j = 0; j < jobs; ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  progress.finish();
  if (!error.empty()) throw std::runtime_error(error);
  if (io::shutdown_requested()) throw std::runtime_error("interrupted: no summary written");
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::vector<evaluation::EpisodeResult> by[2];
  for (const auto& r : results) by[r.controller == evaluation::Controller::predictive].push_back(r);
  nlohmann::json j;
  j["generator"] = kGenerator;
  j["seed"] = o.seed;
  j["first_episode"] = o.first_episode;
  j["episodes"] = o.episodes;
  j["perception"] = o.perception;
  j["threads"] = jobs;
  j["wall_s"] = wall;
  j["config"] = {{"backends", o.backends},
                 {"rig", o.files.rig},
                 {"calibration", o.files.calibration},
                 {"calibration_source", lc.calibration.source},
                 {"gains", o.files.gains},
                 {"gateway", o.files.gateway},
                 {"v1", o.files.v1},
                 {"v1_backend", regions::to_string(lc.backends.v1.backend)},
                 {"v1_model", lc.backends.v1_model.path},
                 {"v1_fovea_models", lc.backends.v1_stages.fovea},
                 {"v1_axis_model", lc.backends.v1_stages.axis},
                 {"vh", o.files.vh},
                 {"vh_backend", regions::to_string(lc.backends.vh.backend)},
                 {"vh_model", lc.backends.vh_model.path},
                 {"pfc_plan", o.files.pfc_plan},
                 {"pfc_plan_backend", regions::to_string(lc.backends.planner.backend)},
                 {"pfc_plan_model", lc.backends.planner_model.path},
                 {"pfc_predict", o.files.pfc_predict},
                 {"pfc_predict_backend", regions::to_string(lc.backends.predictor.backend)},
                 {"pfc_predict_model", lc.backends.predictor_model.path},
                 {"pfc_summary", o.files.pfc_summary},
                 {"pfc_summary_backend", regions::to_string(lc.backends.summary.backend)},
                 {"pfc_summary_model", lc.backends.summary_model.path},
                 {"cerebellum", o.files.cerebellum},
                 {"cerebellum_backend", regions::to_string(lc.backends.cerebellum.backend)},
                 {"cerebellum_model", lc.backends.cerebellum_model.path},
                 {"members", lc.summary.expected_members},
                 {"horizon", lc.summary.horizon},
                 {"s_T_um", lc.task.s_T},
                 {"tau_max", lc.task.tau_max},
                 {"period_s", lc.period_s},
                 {"episode_monitor", o.files.episode_monitor},
                 {"max_steps", lc.episode.max_steps},
                 {"goal_tolerance_px", lc.episode.goal_tolerance_px},
                 {"goal_tolerance_rad", lc.episode.goal_tolerance_rad},
                 {"settle_steps", lc.episode.settle_steps},
                 {"planner_saturation", lc.planner.saturation},
                 {"blind_policy", lc.planner.blind_policy},
                 {"hidden_partner", lc.planner.hidden_partner},
                 {"hidden_partner_band_um", lc.planner.hidden_partner_band_um},
                 {"v1_hidden_motion", lc.v1.hidden_motion},
                 {"v1_gate_px", lc.v1.gate_px},
                 {"v1_line_alpha_gate_rad", lc.v1.line_alpha_gate_rad},
                 {"vh_direction", lc.vh.direction},
                 {"stall_steps", lc.planner.stall_steps},
                 {"retreat_steps", lc.planner.retreat_steps},
                 {"retreat_drive", lc.planner.retreat_drive},
                 {"max_retreats", lc.planner.max_retreats},
                 {"retreat_along", lc.planner.retreat_along},
                 {"boundary_attraction", lc.planner.boundary_attraction},
                 {"boundary_band_um", lc.planner.boundary_band_um},
                 {"max_blind_steps", lc.planner.max_blind_steps},
                 {"crossing_fraction", sc.crossing_fraction}};
  int crossing = 0;
  for (const auto& s : scenarios) crossing += s.crossing;
  j["crossing_episodes"] = crossing;
  nlohmann::json ctl = nlohmann::json::object();
  for (int p = 1; p >= 0; --p)
    if (!by[p].empty())
      ctl[p ? "predictive" : "baseline"] = evaluation::to_json(evaluation::summarise(by[p]));
  j["controllers"] = ctl;
  // Regions run with `shadow: teacher`, per controller (written and printed).
  const regions::ShadowByRegion shadows[2] = {evaluation::summarise_shadow(by[0]),
                                              evaluation::summarise_shadow(by[1])};
  nlohmann::json shadow = nlohmann::json::object();
  for (int p = 1; p >= 0; --p)
    if (!shadows[p].empty()) shadow[p ? "predictive" : "baseline"] = evaluation::to_json(shadows[p]);
  if (!shadow.empty()) j["shadow"] = shadow;
  if (!by[1].empty()) j["fig13_episode"] = evaluation::fig13_episode(by[1]);
  const bool both = !by[0].empty() && !by[1].empty();
  evaluation::Comparison cmp;
  if (both) {
    cmp = evaluation::compare(by[1], by[0]);
    j["comparison"] = evaluation::to_json(cmp);
  }
  nlohmann::json eps = nlohmann::json::array();
  for (const auto& r : results) eps.push_back(evaluation::to_json(r));
  j["runs"] = eps;
  {
    const fs::path part = out / "summary.json.part";
    std::ofstream f(part);
    if (!f) throw std::runtime_error("cannot write " + part.string());
    f << j.dump(2) << "\n";
    f.close();
    if (!f) throw std::runtime_error("error writing " + part.string());
    fs::rename(part, out / "summary.json");
  }

  std::cout << "eval avoidance: " << o.episodes << " episodes (" << crossing
            << " built to cross s_T on a straight path), perception " << o.perception << ", "
            << std::fixed << std::setprecision(0) << wall << " s on " << jobs << " threads\n";
  for (int p = 1; p >= 0; --p) {
    if (by[p].empty()) continue;
    const auto s = evaluation::summarise(by[p]);
    std::cout << std::setprecision(1) << "  " << std::setw(10) << (p ? "predictive" : "baseline")
              << ": collisions in " << s.episodes_with_collision << "/" << s.episodes
              << " episodes, intruding " << s.episodes_intruding << ", mean deepest intrusion "
              << s.mean_deepest_intrusion_um << " um (max " << s.max_deepest_intrusion_um
              << "), min r " << s.min_r_min_um << " um, goal reached " << s.goals_reached << "/"
              << s.episodes << "\n";
  }
  for (int p = 1; p >= 0; --p)
    for (const auto& [name, stats] : shadows[p])
      std::cout << "  " << (p ? "predictive" : "baseline") << ", " << name << " "
                << stats.text(4) << "\n";
  if (both)
    std::cout << std::setprecision(1) << "  over the " << cmp.episodes_either_intrudes
              << " episodes where either intrudes: mean deepest intrusion predictive "
              << cmp.predictive_mean_intrusion_um << " um vs baseline "
              << cmp.baseline_mean_intrusion_um << " um (ratio " << std::setprecision(3)
              << cmp.ratio << ")\n";
  std::cout << "  wrote " << (out / "summary.json").string()
            << (o.traces ? " and " + (out / "traces").string() + "/*.csv" : "") << "\n";
  return 0;
}

/// The check of an option that overrides a file key: the range that key's declaration gives (one
/// range for the file, the class's check and the option).
template <class P>
CLI::Range int_range(const neuroservo::io::Table<P>& t, const std::string& key) {
  const auto& r = t.template spec<int>(key).range;
  return CLI::Range(static_cast<int>(r.lo), static_cast<int>(r.hi));
}
template <class P>
CLI::Range real_range(const neuroservo::io::Table<P>& t, const std::string& key) {
  const auto& r = t.template spec<double>(key).range;
  return CLI::Range(r.lo, r.hi);
}

}  // namespace

static neuroservo::cli::Registration reg{
    "eval", "Evaluate the closed loop on the simulated rig (avoidance: predictive vs baseline)",
    [](CLI::App& app) -> neuroservo::cli::Run {
      auto opt = std::make_shared<Options>();
      app.require_subcommand(1);
      CLI::App* av = app.add_subcommand(
          "avoidance",
          "Seeded lockstep episodes, each run with the predictive controller and with the "
          "baseline (spring-damper acting only inside s_T); writes DIR/summary.json and per-step "
          "CSV traces (docs/evaluation.md). Plot with " +
              io::resolve_data("plot/fig11.py") +
              " DIR. The config files default to those of the neuroservo home " +
              io::home().describe() + ".");
      av->add_option("--episodes", opt->episodes, "Episodes (scenarios) to run")
          ->capture_default_str()
          ->check(CLI::Range(1, 1000000));
      av->add_option("--first-episode", opt->first_episode,
                     "Index of the first scenario of the seeded sequence")
          ->capture_default_str()
          ->check(CLI::NonNegativeNumber);
      av->add_option("--seed", opt->seed, "Scenario seed (replaces the rig config's scenario.seed)")
          ->capture_default_str();
      av->add_option("--out", opt->out, "Output directory")->required();
      av->add_option("--perception", opt->perception,
                     "vision: rendered frames through V1; features: exact image features (control "
                     "without vision errors)")
          ->capture_default_str()
          ->check(CLI::IsMember({"vision", "features"}));
      av->add_option("--controllers", opt->controllers, "Controllers to run")
          ->delimiter(',')
          ->capture_default_str()
          ->check(CLI::IsMember({"predictive", "baseline"}));
      av->add_option("--jobs,-j", opt->jobs, "Threads (0: one per core)")
          ->capture_default_str()
          ->check(CLI::Range(0, 1024));
      av->add_option("--max-steps", opt->max_steps,
                     "Steps before an episode is ended. Default: the --episode-monitor file's")
          ->check(int_range(loop::EpisodeRules::table(), "max_steps"));
      av->add_option("--episode-monitor", opt->files.episode_monitor,
                     "Episode monitor config: when an episode has reached its goal or is ended "
                     "(the rules of neuroservo-episode-monitor)")
          ->capture_default_str();
      av->add_option("--rig", opt->files.rig, "Rig service config (rig, scenario, task, period_s)")
          ->capture_default_str();
      av->add_option("--calibration", opt->files.calibration, "Calibration the regions use")
          ->capture_default_str();
      av->add_option("--gains", opt->files.gains, "Controller gains")->capture_default_str();
      av->add_option("--gateway", opt->files.gateway, "Gateway config (axis_max)")
          ->capture_default_str();
      av->add_option("--backends", opt->backends,
                     "The regions' backends, the folder their six files come from: teacher "
                     "(deploy/config/teacher/, the classical teachers, deploy/teacher.yaml's loop) "
                     "or snn (deploy/config/snn/, every region on its spiking network with the "
                     "shipped models, the demo's loop of deploy/local.yaml). --v1 ... --cerebellum "
                     "replace single files")
          ->capture_default_str()
          ->check(CLI::IsMember(evaluation::kBackends));
      // The region files' defaults follow --backends (set in the callback, unless given).
      struct RegionFile {
        CLI::Option* option;
        std::string evaluation::LoopFiles::*file;
      };
      auto region_files = std::make_shared<std::vector<RegionFile>>();
      const auto region_file = [&](const char* name, std::string evaluation::LoopFiles::*file,
                                   const std::string& what) {
        region_files->push_back(
            {av->add_option(name, opt->files.*file,
                            what + ". Default: the --backends folder's (shown: teacher's)")
                 ->capture_default_str(),
             file});
      };
      region_file("--v1", &evaluation::LoopFiles::v1,
                  "V1 service config (its region parameters; every region uses --calibration)");
      region_file("--vh", &evaluation::LoopFiles::vh,
                  "VH service config (its backend: teacher, or snn with its model)");
      region_file("--pfc-plan", &evaluation::LoopFiles::pfc_plan,
                  "pfc_plan service config (the planner's parameters; gains from --gains; "
                  "deploy/config/snn/pfc_plan.yaml: its spiking subnetworks)");
      region_file("--pfc-predict", &evaluation::LoopFiles::pfc_predict,
                  "pfc_predict service config (every member's parameters, with its own index)");
      region_file("--pfc-summary", &evaluation::LoopFiles::pfc_summary,
                  "pfc_summary service config (members: the ensemble size; horizon; its backend: "
                  "teacher, or snn with its model)");
      region_file("--cerebellum", &evaluation::LoopFiles::cerebellum,
                  "cerebellum service config (its backend: teacher, or snn with its model)");
      // Overrides of single region parameters; without them, the values of the files above.
      av->add_option("--planner-saturation", opt->saturation,
                     "pfc_plan's saturation: how it bounds attraction + predictive repulsion "
                     "(eq. 19; regions/planning.hpp; joint: the paper's sat(tau_p1 + tau_p2)). "
                     "Default: the --pfc-plan file's")
          ->check(CLI::IsMember(Planner::kSaturationValues));
      av->add_option("--blind-policy", opt->blind_policy,
                     "pfc_plan's blind_policy: attraction for an object some camera does not see "
                     "(planning.hpp). Default: the --pfc-plan file's")
          ->check(CLI::IsMember(Planner::kBlindPolicyValues));
      av->add_option("--hidden-partner", opt->hidden_partner,
                     "pfc_plan's hidden_partner: attraction while the other object is seen by no "
                     "camera (hold: none; planning.hpp). Default: the --pfc-plan file's")
          ->check(CLI::IsMember(Planner::kHiddenPartnerValues));
      av->add_option("--hidden-partner-band-um", opt->hidden_partner_band_um,
                     "pfc_plan's hidden_partner_band_um: the rule applies within s_T + this. "
                     "Default: the --pfc-plan file's")
          ->check(real_range(Planner::table(), "hidden_partner_band_um"));
      av->add_option("--stall-steps", opt->stall_steps,
                     "pfc_plan's stall_steps: retreat when an object is seen by no camera longer "
                     "(0: never). Default: the --pfc-plan file's")
          ->check(int_range(Planner::table(), "stall_steps"));
      av->add_option("--retreat-along", opt->retreat_along,
                     "pfc_plan's retreat_along: direction of a stall retreat (planning.hpp). "
                     "Default: the --pfc-plan file's")
          ->check(CLI::IsMember(Planner::kRetreatAlongValues));
      av->add_option("--boundary-attraction", opt->boundary_attraction,
                     "pfc_plan's boundary_attraction: the attraction near the other object "
                     "(planning.hpp). Default: the --pfc-plan file's")
          ->check(CLI::IsMember(Planner::kBoundaryAttractionValues));
      av->add_option("--boundary-band-um", opt->boundary_band_um,
                     "pfc_plan's boundary_band_um. Default: the --pfc-plan file's")
          ->check(real_range(Planner::table(), "boundary_band_um"));
      av->add_option("--max-blind-steps", opt->max_blind_steps,
                     "pfc_plan's max_blind_steps. Default: the --pfc-plan file's")
          ->check(int_range(Planner::table(), "max_blind_steps"));
      av->add_option("--v1-gate-px", opt->gate_px,
                     "V1's innovation gate gate_px (0: off), in frame px "
                     "(regions/view_tracker.hpp). Default: the --v1 file's")
          ->check(real_range(V1::table(), "gate_px"));
      av->add_option("--v1-hidden-motion", opt->hidden_motion,
                     "V1's hidden_motion: how it moves a view it cannot see "
                     "(regions/view_tracker.hpp). Default: the --v1 file's")
          ->check(CLI::IsMember(regions::ViewTracker::Params::kHiddenMotionValues));
      auto* no_traces = av->add_flag("!--no-traces", opt->traces, "Do not write the per-step CSV traces");
      av->add_flag("--spikes", opt->spikes,
                   "Also write what every region on its spiking networks fired, per step "
                   "(output layers; traces/episode_EEEE_<controller>_spikes.csv, Fig. 13's "
                   "rasters; a V1 episode is tens of MB: use it for a few episodes)")
          ->excludes(no_traces);
      av->add_flag("--force", opt->force, "Overwrite an existing DIR/summary.json");
      auto control_opt = std::make_shared<neuroservo::cli::EvalControlOptions>();
      CLI::App* control = nullptr;
      neuroservo::cli::add_eval_control(app, control_opt, &control);
      auto perception_opt = std::make_shared<neuroservo::cli::EvalPerceptionOptions>();
      CLI::App* perception = nullptr;
      neuroservo::cli::add_eval_perception(app, perception_opt, &perception);
      auto faults_opt = std::make_shared<neuroservo::cli::EvalFaultsOptions>();
      CLI::App* faults = nullptr;
      neuroservo::cli::add_eval_faults(app, faults_opt, &faults);
      auto report_opt = std::make_shared<neuroservo::cli::EvalReportOptions>();
      CLI::App* report = nullptr;
      neuroservo::cli::add_eval_report(app, report_opt, &report);
      return [opt, av, region_files, control_opt, control, perception_opt, perception, faults_opt,
              faults, report_opt, report] {
        if (report->parsed()) return neuroservo::cli::run_eval_report(*report_opt);
        if (faults->parsed()) return neuroservo::cli::run_eval_faults(*faults_opt);
        if (control->parsed()) return neuroservo::cli::run_eval_control(*control_opt);
        if (perception->parsed()) return neuroservo::cli::run_eval_perception(*perception_opt);
        if (!av->parsed()) return 2;
        const evaluation::LoopFiles chosen(opt->backends);
        for (const RegionFile& f : *region_files)
          if (f.option->count() == 0) opt->files.*f.file = chosen.*f.file;
        return run_avoidance(*opt);
      };
    }};
