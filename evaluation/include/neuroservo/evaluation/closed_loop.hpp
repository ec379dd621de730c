#pragma once
/// @file closed_loop.hpp
/// The loop of common/loop's declaration in one process, over the simulated rig: InProcessLoop
/// steps the rig → V1 → VH → the prediction ensemble → PFC planning + cerebellum → the gateway's
/// rules in lockstep, exactly as the services step (one command per rig step, the command of step
/// k applied for period_s before step k+1 is rendered). Its regions come from regions/backends.hpp
/// (the services' one constructor) with the configs the services read (config.hpp), and its
/// command from common/gateway's rules, so a difference between this loop and the multi-process
/// one is a transport effect, not a second implementation. `neuroservo eval` (run_episode),
/// `neuroservo dataset` and bench_vision_track all run this loop; none wires regions itself.
///
/// The controller never reads the simulator's truth: it sees rendered frames (Perception::vision)
/// or the exact image features (Perception::features, which isolates control from vision).
/// Perception::truth also hands the true distance to the distance's readers (VH bypassed): the
/// state on which the training sets are labelled, never an evaluation. Truth is read otherwise
/// only to score the episode (distance, collisions, goal error), as the episode monitor does.
///
/// Controllers, the comparison of the paper's Fig. 11:
///  - Controller::predictive: attraction (eq. 16) + predictive repulsion from the ensemble
///    summary (eqs. 17–18), saturated (eq. 19), plus the cerebellum's repulsion (eqs. 13–15);
///  - Controller::baseline (paper ref. [6]): the same attraction, no prediction, and
///    control::BaselineSpringDamper, which acts only once r ≤ s_T;
///  - Controller::attraction_cerebellum: every region runs as for predictive, but the planner's
///    input to the gateway is its attraction τ_p1 alone (datasets: episodes that enter s_T).
/// Every command goes through the gateway's rules (per-axis clamp, then norm saturation, NaN →
/// safe stop).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <memory>
#include <string_view>
#include <optional>

#include <neuroservo/control/baseline.hpp>
#include <neuroservo/control/gains.hpp>
#include <neuroservo/gateway/gateway.hpp>
#include <neuroservo/loop/declaration.hpp>
#include <neuroservo/loop/episode_rules.hpp>
#include <neuroservo/regions/spikes.hpp>
#include <neuroservo/regions/calibration.hpp>
#include <neuroservo/regions/interfaces.hpp>
#include <neuroservo/regions/planning.hpp>
#include <neuroservo/regions/prediction.hpp>
#include <neuroservo/regions/service_config.hpp>
#include <neuroservo/regions/shadow.hpp>
#include <neuroservo/regions/visual_cortex.hpp>
#include <neuroservo/sim/config.hpp>
#include <neuroservo/sim/render.hpp>
#include <neuroservo/sim/rig.hpp>
#include <neuroservo/sim/scenario.hpp>

namespace neuroservo::evaluation {

enum class Controller { predictive, baseline, attraction_cerebellum };
enum class Perception { vision, features, truth };

/// "predictive" / "baseline" / "attraction_cerebellum"; "vision" / "features" / "truth". Parsers
/// throw std::invalid_argument naming the allowed values.
std::string to_string(Controller c);
std::string to_string(Perception p);
Controller controller_from_string(const std::string& s);
Perception perception_from_string(const std::string& s);

/// Everything one episode needs. Defaults are those of deploy/teacher.yaml (the teacher loop).
struct LoopConfig {
  sim::RigConfig rig;                 ///< cameras (teacher: downscale 4), objects, axes, render
  regions::Calibration calibration;   ///< what the regions know of the optics
  control::ControlGains gains;        ///< config/control/gains.yaml
  double period_s = 0.05;             ///< simulated time per step [s] > 0 (gains.dt)
  task::TaskParams task;              ///< s_T, τ_max: the rig's task (as on task/goal)
  gateway::Drive axis_max = gateway::Drive::Constant(1000.0);  ///< gateway per-axis bound
  /// Each region's backend, as its config file chose it.
  struct Backends {
    regions::BackendChoice v1, vh, predictor, summary, planner, cerebellum;
    regions::ModelChoice cerebellum_model;  ///< the snn backend's model file (empty: teacher)
    regions::ModelChoice v1_model;          ///< V1's snn model file (empty: teacher)
    /// V1's foveal and axis stages (empty: none), and their parameters (snn only).
    regions::VisualCortexSnn::Stages v1_stages;
    regions::VisualCortexSnn::Params v1_snn;
    /// The members' model file ("{member}" replaced by the member index; empty: teacher).
    regions::ModelChoice predictor_model;
    regions::ModelChoice summary_model;  ///< the summary's snn model file (empty: teacher)
    /// The planner's subnetworks' models ("{subnet}" replaced; empty: teacher).
    regions::ModelChoice planner_model;
    regions::ModelChoice vh_model;  ///< VH's snn model file (empty: teacher)
  } backends;
  /// The regions' parameters, as their services read them (load_deployment: the services' own
  /// config files). Every region uses `calibration`, the planner and the cerebellum `gains`, and
  /// s_T and τ_max come from `task`, as task/goal sets them in the services.
  regions::VisualCortexTeacher::Params v1;
  regions::HighVisualCortexTeacher::Params vh;
  regions::PlanningTeacher::Params planner;
  /// The prediction ensemble: summary.expected_members members, member m running `predictor`
  /// with index m (as the launch starts pfc_predict --member m); predictor.horizon must equal
  /// summary.horizon. The summary's deadline has no meaning in lockstep (every member answers).
  regions::PredictionMemberTeacher::Params predictor;
  regions::PredictionSummary::Params summary;
  loop::EpisodeRules episode;               ///< goal and end of an episode, as the episode monitor's
  std::uint64_t render_seed = 1;      ///< sensor noise seed (per step: seed·1000003 + k, as the rig)
  bool record_trace = true;           ///< keep the per-step records
  /// With record_trace: keep, per step, what every region on its spiking networks fired (their
  /// output layers, regions/spikes.hpp; Fig. 13's rasters). Off by default: a V1 step fires
  /// thousands of spikes.
  bool record_spikes = false;
  /// Throws std::invalid_argument naming the bad field and its allowed range.
  void validate() const;
};

/// One control step, as scored from the truth and as seen by the controller.
struct StepRecord {
  std::uint64_t k = 0;
  double r = 0.0;                                      ///< true distance [µm]
  Eigen::Vector3d s = Eigen::Vector3d::Zero();         ///< true s = p_b* − p_a* [µm]
  bool overlap = false;                                ///< true shapes intersect
  double r_est = NAN;                                  ///< VH's r (NaN when invalid)
  double r_pred = NAN;                                 ///< ensemble mean r̄_{t+1} (NaN: none)
  double sigma_pred = NAN;                             ///< its σ
  double goal_error_px = 0.0, goal_error_rad = 0.0;    ///< max over entries, truth vs x_d
  task::ViewFlags views_valid{};                       ///< V1 (a1, a2, b1, b2)
  /// x_t as V1 published it (estimates where a view is invalid) and as the truth has it, in
  /// SPEC order [u_a1, v_a1, u_a2, v_a2, u_b1, v_b1, u_b2, v_b2, α_a1, α_a2, α_b1, α_b2]: where
  /// they part is where vision failed.
  task::StateX x_est = task::StateX::unknown();
  task::StateX x_true = task::StateX::unknown();
  double tau_attraction = 0.0;  ///< |τ_p1|
  double tau_predictive = 0.0;  ///< |τ_p2| (0 for the baseline)
  double tau_reactive = 0.0;    ///< |τ_r| (cerebellum) or the baseline's spring-damper
  task::Drive tau = task::Drive::zero();  ///< command sent
  bool safe_stop = false;
  /// The step's network runs, region by region in step order (LoopConfig::record_spikes).
  std::vector<regions::NetworkSpikes> spikes;
};

struct EpisodeResult {
  int episode = 0;
  Controller controller = Controller::predictive;
  Perception perception = Perception::vision;
  bool crossing = false;          ///< the scenario's straight path comes closer than s_T
  double straight_path_gap_um = 0.0;
  int steps = 0;                  ///< steps run
  int collision_steps = 0;        ///< steps with the true shapes touching or overlapping
  double r_start = NAN, r_min = NAN;
  double deepest_intrusion_um = 0.0;  ///< max(0, s_T − r_min)
  int steps_inside = 0;           ///< steps with r ≤ s_T
  bool goal_reached = false;
  int steps_to_goal = -1;         ///< first step of the settled run, −1 when not reached
  double goal_error_px_start = NAN, goal_error_px = NAN, goal_error_rad = NAN;  ///< final
  int blind_steps = 0;            ///< steps with any V1 view unreliable
  int safe_stops = 0;
  std::vector<StepRecord> trace;  ///< empty unless LoopConfig::record_trace
  /// Per shadowed region (`shadow: teacher`, regions/shadow.hpp), in declaration order: its
  /// network's disagreement with its teacher over the episode (the members summed as one).
  regions::ShadowByRegion shadow;
};

/// One step of the loop: what every node of the declaration gave for rig step k.
struct LoopStep {
  std::uint64_t k = 0;
  sim::Truth truth;                      ///< the rig's truth (scoring and labels only)
  regions::VisualState seen;             ///< x_t and view flags as on v1/state
  regions::DistanceEstimate distance;    ///< s_t as on vh/distance
  std::optional<regions::SummaryOut> summary;  ///< pfc/prediction (predictive controllers)
  bool planned = false;                  ///< pfc_plan planned (x_t finite), else a zero drive
  control::PlannerOutput plan;           ///< pfc_plan's terms
  regions::CerebellumOut cerebellum;     ///< cerebellum/torque (predictive controllers)
  task::Drive tau_plan = task::Drive::zero();      ///< the gateway's pfc input
  task::Drive tau_reactive = task::Drive::zero();  ///< its cerebellum (or baseline) input
  gateway::CommandOut command;           ///< gateway/command
};

/// The declared loop in one process (see the file comment). Not thread-safe; one per thread.
class InProcessLoop {
 public:
  /// The nodes decide() and advance() run, in their order: loop::Declaration::step_order()
  /// (tests/evaluation checks that the two agree, so a node added to the declaration must be
  /// added here too).
  static constexpr std::array<std::string_view, 8> kStages{
      "rig", "v1", "vh", "pfc_predict", "pfc_summary", "pfc_plan", "cerebellum", "gateway"};
  /// Throws std::invalid_argument for a bad config, io::ConfigError for a backend that does not
  /// exist.
  InProcessLoop(const LoopConfig& config, Controller controller, Perception perception);
  ~InProcessLoop();
  /// A new episode: the rig at the scenario's goal gives x_d (what the rig publishes on
  /// task/goal), then is put at its start; every region starts afresh.
  void start(const sim::Scenario& scenario);
  /// Perceives and decides step k (the next step): every node but the rig's motion.
  const LoopStep& decide();
  /// Moves the rig for period_s with the command of the last decide().
  void advance();
  /// ... or with `tau` (a scripted driver in the planner's place) through the gateway's rules
  /// (per-axis clamp, then norm saturation).
  void advance_with(const task::Drive& tau);

  const task::StateX& goal() const { return x_d_; }
  const sim::Rig& rig() const { return rig_; }
  const LoopConfig& config() const { return cfg_; }
  /// The regions, for diagnostics (e.g. the V1 teacher's last features); v1 is null unless
  /// Perception::vision.
  const regions::PrimaryVisualCortex* v1() const { return v1_.get(); }
  const regions::Planning& planner() const { return *planner_; }
  /// The shadowed regions' statistics since start() (see EpisodeResult::shadow).
  regions::ShadowByRegion shadow_stats() const;
  /// From now on every region on its spiking networks keeps what they fire (not a shadowed one:
  /// its wrapper is not a SpikeSource); spikes() gives the last decide()'s, in step order.
  void record_spikes(bool on);
  std::vector<regions::NetworkSpikes> spikes() const;

 private:
  void make_regions();
  /// f(name, region) for every region of `self`, in step order (the members one by one); the
  /// regions are as const as `self`.
  template <class Self, class F>
  static void for_each_region(Self& self, F&& f);
  LoopConfig cfg_;
  Controller controller_;
  Perception perception_;
  sim::Rig rig_;
  std::optional<sim::Renderer> renderer_;
  std::unique_ptr<regions::PrimaryVisualCortex> v1_;
  std::unique_ptr<regions::HighVisualCortex> vh_;
  std::vector<std::unique_ptr<regions::Predictor>> members_;
  std::unique_ptr<regions::PredictionSummariser> summariser_;
  std::unique_ptr<regions::Planning> planner_;
  std::unique_ptr<regions::Cerebellum> cerebellum_;
  std::optional<control::BaselineSpringDamper> baseline_;
  std::optional<gateway::Gateway> gateway_;
  task::StateX x_d_ = task::StateX::unknown();
  std::uint64_t k_ = 0;
  LoopStep step_;
};

/// Runs one episode from `scenario` (start poses → goal poses) on an InProcessLoop. Deterministic for a given
/// config, scenario and episode. Throws std::invalid_argument for a bad config.
EpisodeResult run_episode(const LoopConfig& config, const sim::Scenario& scenario, int episode,
                          Controller controller, Perception perception);

}  // namespace neuroservo::evaluation
