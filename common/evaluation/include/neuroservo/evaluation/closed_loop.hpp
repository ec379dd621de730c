#pragma once
/// @file closed_loop.hpp
/// The teacher loop of deploy/local.yaml in one process, for evaluation: the simulated rig,
/// V1 → VH → the prediction ensemble → PFC planning + cerebellum → gateway rules, stepped in
/// lockstep exactly as the services step (one command per rig step, the command of step k applied
/// for period_s before step k+1 is rendered). The regions are the same classes the services wrap
/// (common/regions, services/gateway's rules), so a difference between this loop and the
/// multi-process one is a transport effect, not a second implementation.
///
/// The controller never reads the simulator's truth: it sees rendered frames (Perception::vision)
/// or the exact image features (Perception::features, which isolates control from vision). Truth
/// is read only to score the episode (distance, collisions, goal error), as the episode monitor
/// does.
///
/// Two controllers, the comparison of the paper's Fig. 11:
///  - Controller::predictive: attraction (eq. 16) + predictive repulsion from the ensemble
///    summary (eqs. 17–18), saturated (eq. 19), plus the cerebellum's repulsion (eqs. 13–15);
///  - Controller::baseline (paper ref. [6]): the same attraction, no prediction, and
///    control::BaselineSpringDamper, which acts only once r ≤ s_T.
/// Both go through the gateway's rules (per-axis clamp, then norm saturation, NaN → safe stop).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <neuroservo/control/gains.hpp>
#include <neuroservo/evaluation/episode_rules.hpp>
#include <neuroservo/gateway/gateway.hpp>
#include <neuroservo/regions/calibration.hpp>
#include <neuroservo/regions/high_visual_cortex.hpp>
#include <neuroservo/regions/planning.hpp>
#include <neuroservo/regions/prediction.hpp>
#include <neuroservo/regions/visual_cortex.hpp>
#include <neuroservo/sim/config.hpp>
#include <neuroservo/sim/scenario.hpp>

namespace neuroservo::evaluation {

enum class Controller { predictive, baseline };
enum class Perception { vision, features };

/// "predictive" / "baseline"; "vision" / "features". Parsers throw std::invalid_argument naming
/// the allowed values.
std::string to_string(Controller c);
std::string to_string(Perception p);
Controller controller_from_string(const std::string& s);
Perception perception_from_string(const std::string& s);

/// Everything one episode needs. Defaults are those of deploy/local.yaml.
struct LoopConfig {
  sim::RigConfig rig;                 ///< cameras (teacher: downscale 4), objects, axes, render
  regions::Calibration calibration;   ///< what the regions know of the optics
  control::ControlGains gains;        ///< config/control/gains.yaml
  double period_s = 0.05;             ///< simulated time per step [s] > 0 (gains.dt)
  double s_T = 400.0;                 ///< too-close threshold [µm] > 0 (task)
  double tau_max = 2000.0;            ///< drive norm bound > 0 (task; the gateway's too)
  gateway::Drive axis_max = gateway::Drive::Constant(1000.0);  ///< gateway per-axis bound
  /// The regions' parameters, as their services read them (load_deployment: the services' own
  /// config files). The planner's gains, s_T and tau_max are replaced by `gains`, `s_T` and
  /// `tau_max` above, as task/goal replaces them in pfc_plan.
  regions::VisualCortexTeacher::Params v1;
  regions::HighVisualCortexTeacher::Params vh;
  regions::PlanningTeacher::Params planner;
  /// The prediction ensemble: summary.expected_members members, member m running `predictor`
  /// with index m (as the launch starts pfc_predict --member m); predictor.horizon must equal
  /// summary.horizon. The summary's deadline has no meaning in lockstep (every member answers).
  regions::PredictionMember::Params predictor;
  regions::PredictionSummary::Params summary;
  EpisodeRules episode;               ///< goal and end of an episode, as the episode monitor's
  std::uint64_t render_seed = 1;      ///< sensor noise seed (per step: seed·1000003 + k, as the rig)
  bool record_trace = true;           ///< keep the per-step records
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
  std::array<bool, 4> views_valid{};                   ///< V1 (a1, a2, b1, b2)
  /// x_t as V1 published it (estimates where a view is invalid) and as the truth has it, in
  /// SPEC order [u_a1, v_a1, u_a2, v_a2, u_b1, v_b1, u_b2, v_b2, α_a1, α_a2, α_b1, α_b2]: where
  /// they part is where vision failed.
  Eigen::Matrix<double, 12, 1> x_est = Eigen::Matrix<double, 12, 1>::Constant(NAN);
  Eigen::Matrix<double, 12, 1> x_true = Eigen::Matrix<double, 12, 1>::Constant(NAN);
  double tau_attraction = 0.0;  ///< |τ_p1|
  double tau_predictive = 0.0;  ///< |τ_p2| (0 for the baseline)
  double tau_reactive = 0.0;    ///< |τ_r| (cerebellum) or the baseline's spring-damper
  Eigen::Matrix<double, 10, 1> tau = Eigen::Matrix<double, 10, 1>::Zero();  ///< command sent
  bool safe_stop = false;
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
};

/// Runs one episode from `scenario` (start poses → goal poses). Deterministic for a given
/// config, scenario and episode. Throws std::invalid_argument for a bad config.
EpisodeResult run_episode(const LoopConfig& config, const sim::Scenario& scenario, int episode,
                          Controller controller, Perception perception);

}  // namespace neuroservo::evaluation
