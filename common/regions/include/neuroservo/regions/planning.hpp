#pragma once
/// @file planning.hpp
/// PFC planning teacher (SPEC §3, eqs. 16–19): attraction from x_t, x_{t−1}, x_d plus predictive
/// repulsion from the ensemble summary (r̄, d̄, σ per horizon step), saturated to τ_max.
///
/// Translations: control::AttractionPlanner (eq. 16 with ᶜᵘJ_w†). Rotations: eq. 16's
/// ᶜᵅJ_w† block is written here, because ᶜᵅJ_w depends on the pose and is singular at pitch 0
/// (a horizontal axis seen by horizontal cameras looks horizontal whatever its yaw, so yaw is
/// invisible in α), where the control library's exact pseudo-inverse refuses it. So per object:
///  - ᶜᵅJ_w is either the calibration's constant one ("calibrated") or, by default ("current"),
///    recomputed each step from ᶜᵘJ_w and the current axis d (eq. 10, exact variant): for
///    camera i, α_i = atan2(J_vi·d, J_ui·d), so ∂α_i/∂d = (a J_vi − b J_ui)/(a² + b²) with
///    (a, b) = (J_ui·d, J_vi·d), times ∂d/∂(yaw, pitch) (the standard "current interaction
///    matrix" of image-based visual servoing);
///  - its inverse is the damped least-squares one, Jᵀ(JJᵀ + λ²I)⁻¹ (Eigen LDLT), which equals
///    the pseudo-inverse far from the singularity and stays bounded at it.
/// Predictive repulsion: control::PredictiveRepulsion (eqs. 17–18); saturation:
/// control::saturate_norm (eq. 19).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <neuroservo/control/gains.hpp>
#include <neuroservo/control/planner_output.hpp>
#include <neuroservo/regions/calibration.hpp>
#include <neuroservo/regions/interfaces.hpp>
#include <neuroservo/regions/prediction.hpp>

namespace neuroservo::regions {

/// ᶜᵅJ_w (2×2: rows α1, α2; columns yaw, pitch) of an axis d (unit) seen through ᶜᵘJ_w, with yaw
/// about +z and pitch the elevation of d (sim/ and SPEC §1). Throws std::invalid_argument when d
/// is not finite or lies along a view axis (α undefined).
Eigen::Matrix2d alpha_jacobian(const Eigen::Matrix<double, 4, 3>& J_u, const Eigen::Vector3d& d);

/// The planner's memory of earlier steps, shared by PlanningTeacher and PlanningSnn: x_{t−1} and
/// the blind-step counters, keyed by step, so a re-published step k (or a new episode starting at
/// a lower step) is answered from what was known before k, the same as the first time.
/// Counters: [0, 1] consecutive steps with a view of a, b unreliable; [2, 3] steps a, b were seen
/// by no camera (since the last retreat); [4] retreats begun since both objects were last seen.
class PlanStepMemory {
 public:
  using Blind = std::array<int, 5>;
  struct Step {
    task::StateX x_prev;  ///< x of step k−1; x_t itself when unknown (no proportional kick)
    Blind blind;          ///< the counters advanced to step k by `valid`
  };
  /// Forgets steps >= k, records x for k and returns step k's x_{t−1} and counters.
  Step begin(std::uint64_t k, const task::StateX& x, const task::ViewFlags& valid);
  /// Stores step k's counters as the planner left them (a retreat changes them).
  void end(std::uint64_t k, const Blind& blind);
  void clear() {
    x_by_step_.clear();
    blind_by_step_.clear();
  }

 private:
  static constexpr std::size_t kKept = 8;  // steps back a re-publication can reach
  std::map<std::uint64_t, task::StateX> x_by_step_;
  std::map<std::uint64_t, Blind> blind_by_step_;
};

/// PlanningTeacher::Params::boundary_attraction "tangential": while some r̄_{t+j} of `summary` is
/// within s_T + band, each object's translational attraction in τ_p1 (tool frame, R_m to the
/// Cartesian frame) loses its component toward the other along s̄_{t+1}. No change without a
/// usable summary.
void tangential_boundary_attraction(Eigen::VectorXd& tau_p1, const SummaryOut& summary,
                                    double s_T, double band_um, const Eigen::Matrix3d& R_m);

/// PFC planning's parameters (PlanningTeacher::Params): eqs. 16–19's and those of the rules
/// around them, which PlanningSnn shares (AttractionRules).
struct PlanningParams {
  /// The allowed values of the string parameters below, in one place: the checks, the config
  /// reader (service_config.hpp) and `neuroservo eval`'s options use these lists.
  inline static const std::vector<std::string> kAlphaJacobianValues{"current", "calibrated"};
  inline static const std::vector<std::string> kBlindPolicyValues{"observed", "suspend"};
  inline static const std::vector<std::string> kHiddenPartnerValues{"hold", "ignore"};
  inline static const std::vector<std::string> kRetreatAlongValues{"s", "both_views"};
  inline static const std::vector<std::string> kSaturationValues{"priority", "attraction_first",
                                                                 "joint"};
  inline static const std::vector<std::string> kBoundaryAttractionValues{"full", "tangential"};
  control::ControlGains gains;  ///< K_ap, K_ai, K_ar, σ₀
  Eigen::Matrix3d R_m = Eigen::Matrix3d::Identity();  ///< manipulator → Cartesian, invertible
  double s_T = 400.0;       ///< [µm] > 0, the task's (make_planning, task/goal set it)
  double tau_max = 2000.0;  ///< > 0, the task's (make_planning, task/goal set it)
  std::string alpha_jacobian = "current";  ///< "current" or "calibrated" (see file comment)
  double damping = 0.1;  ///< λ of the damped inverse of ᶜᵅJ_w [rad/rad], in [0, 10]
  /// An object with a view unreliable for more than this many steps in a row gets no
  /// attraction (its x_t entries are then v1's extrapolation, which drifts: chasing it drives
  /// the object away blind). The repulsion terms still act. In [0, 10000].
  int max_blind_steps = 10;
  /// What attraction an object gets while some of its views are unreliable (v1's valid flags):
  ///  - "observed" (default): translation from the cameras that see it now only (eq. 16 with
  ///    that camera's rows of ᶜᵘJ_w, minimum-norm: no motion along the unseen direction, so the
  ///    held estimate of the hidden coordinate stays true), no rotation, and none at all while
  ///    neither camera sees it;
  ///  - "suspend": full attraction on v1's extrapolation for max_blind_steps, then none.
  /// Why: with "suspend", measured over 200 vision episodes (docs/evaluation.md), every collision
  /// of the predictive loop came after 5–7 blind steps at full speed, with VH's distance, built
  /// on the extrapolated view, hundreds of µm too long.
  std::string blind_policy = "observed";
  /// What attraction an object gets while the *other* object is seen by no camera and the
  /// distance is within s_T + hidden_partner_band_um (the summary's smallest r̄, else eq. 9 on
  /// x_t, which holds v1's estimate of the hidden one):
  ///  - "hold" (default): none (translation and rotation); the repulsion terms still act, and
  ///    the stall retreat (stall_steps) parts them if it lasts;
  ///  - "ignore": its own, as if the other were seen.
  /// The band keeps the rule from stalling objects that are far apart (measured: held at any
  /// distance, the SNN loop reached 38 of 200 goals, docs/snn.md). hidden_partner_band_um finite
  /// and >= 0.
  /// Why: the other's position is then v1's held estimate and the distance VH builds on it is
  /// trusted as if seen, so an object attracted past a hidden one can be driven into it with a
  /// distance that does not fall. Seen (seed 1, episode 3, every control region on its SNN, docs/
  /// snn.md): a hidden from both cameras, held 430 µm off; b moved ~900 µm/s toward its goal
  /// while VH read 476–482 µm and the true r fell from 904 µm to contact.
  std::string hidden_partner = "hold";
  double hidden_partner_band_um = 600.0;
  /// Breaking a blind stall. With "observed", an object seen by no camera gets no attraction;
  /// where the two silhouettes hide each other in both views, nothing moves again and nothing
  /// is seen again (measured: every goal the predictive loop missed in 40 vision episodes
  /// ended so, docs/evaluation.md). When an object has been seen by no camera for more than
  /// stall_steps steps in a row (0: never), both objects retreat from each other, in place of
  /// the attraction (the repulsion terms still act), for retreat_steps steps with a drive of
  /// retreat_drive each, along retreat_along:
  ///  - "s" (default): ŝ, s = p_b − p_a the summary's s̄ (else eq. 9 from x_t): r grows fastest;
  ///  - "both_views": the one direction both cameras see (the cross product of their view axes:
  ///    vertical for two horizontal cameras), which parts the silhouettes in both views, signed
  ///    by s so that r does not shrink.
  /// Then the attraction resumes; at most max_retreats retreats follow one another until both
  /// objects are seen again (unbounded, a retreat along s can carry them out of view: along
  /// one camera's view axis they never part in that view). Measured, 80 vision episodes:
  /// docs/evaluation.md. stall_steps in [0, 10000], retreat_steps in [1, 10000], retreat_drive
  /// finite and >= 0 (eq. 19 bounds it like any drive), max_retreats in [0, 10000].
  int stall_steps = 10;
  int retreat_steps = 10;
  double retreat_drive = 500.0;
  int max_retreats = 6;
  std::string retreat_along = "s";
  /// How eq. 19 bounds τ_p = τ_p1 + τ_p2 to τ_max:
  ///  - "priority" (default): the predictive repulsion keeps its share, τ_p = τ_p2' +
  ///    sat(τ_p1, τ_max − |τ_p2'|) with τ_p2' = sat(τ_p2, τ_max): the attraction gets what the
  ///    avoidance leaves of the budget (task-priority control);
  ///  - "attraction_first": sat(sat(τ_p1) + τ_p2), the attraction bounded before the sum;
  ///  - "joint": sat(τ_p1 + τ_p2), eq. 19 as the paper writes it.
  /// Why not "joint": the Ziegler–Nichols PI (K_ai ≈ 13.7 /s, ≈ 20 µm per px) asks for
  /// |τ_p1| ≈ 68 000 on a 230 px error, 34 τ_max, so scaling the sum leaves τ_p2 a few per cent
  /// and the prediction does nothing: measured with `neuroservo eval avoidance --perception
  /// features` (seed 1, 40 episodes) the predictive loop then intruded deeper than the baseline
  /// (mean 253 vs 206 µm); "priority" with the same gains gave 134 µm (docs/evaluation.md).
  std::string saturation = "priority";
  /// The attraction near the other object:
  ///  - "full": eq. 16 as it is;
  ///  - "tangential" (default): while the prediction summary's r̄_{t+j} of some j is within s_T +
  ///    boundary_band_um, each object's translational attraction loses its component toward
  ///    the other along s̄_{t+1} (the rest, tangential to the distance, is kept): the objects
  ///    slide past each other along s_T instead of being driven into it and repelled in turn.
  /// Why: with "full", the saturated attraction and the predictive repulsion take the whole
  /// budget in turn, and r runs a limit cycle along s_T. Measured over 80 episodes
  /// (docs/evaluation.md), "tangential" cut the mean deepest intrusion from 28.5 to 1.5 µm
  /// (features) and from 31.3 to 4.5 µm (vision), with 18 % fewer steps to the goal.
  /// boundary_band_um finite and >= 0.
  std::string boundary_attraction = "tangential";
  double boundary_band_um = 100.0;
  /// Every range and list of values above declared once: set_params, pfc_plan's config file
  /// and neuroservo eval's options use it.
  static const io::Table<PlanningParams>& table();
};

/// The rules around eq. 16's attraction for what the cameras do not see and near the other
/// object, shared by PlanningTeacher and PlanningSnn: each computes τ_p1 its own way, and these
/// act on it the same (PlanningParams says why each): the blind policy, the hidden partner, the
/// stall retreat and the tangential boundary attraction. Keeps x_{t−1}, the blind counters and
/// the retreat per step, so a re-published step k (or a new episode from a lower step) is
/// answered as the first time.
class AttractionRules {
 public:
  /// The translation object o gets when only camera c sees it, from its whole-view attraction t
  /// (the teacher recomputes eq. 16 on that camera's rows, a network's answer is projected).
  using OneCamera = std::function<Eigen::Vector3d(int o, int c, const Eigen::Vector3d& t)>;
  /// `J_u`: ᶜᵘJ_w (the direction both cameras see, for retreat_along "both_views").
  explicit AttractionRules(const Eigen::Matrix<double, 4, 3>& J_u);
  /// Step k begins: x_{t−1} (x_t itself when unknown). Call once per step, then apply().
  task::StateX begin(std::uint64_t k, const task::StateX& x, const task::ViewFlags& valid);
  /// The rules on step k's τ_p1 (translations a, b then rotations a, b, tool frame).
  void apply(std::uint64_t k, Eigen::VectorXd& tau_p1, const task::StateX& x,
             const std::optional<SummaryOut>& summary, const task::ViewFlags& valid,
             const PlanningParams& p, const OneCamera& one_camera);
  void reset();
  /// Objects that got no attraction in the last step (blind, or the other one blind).
  const std::array<bool, 2>& suspended() const { return suspended_; }
  /// Whether the last step retreated from a blind stall (PlanningParams::stall_steps).
  bool retreating() const { return retreating_; }

 private:
  Eigen::Matrix<double, 4, 3> J_u_;  // eq. 9 for s when there is no summary
  PlanStepMemory memory_;
  PlanStepMemory::Blind blind_{};  // step k's counters, from begin() to apply()
  std::array<bool, 2> suspended_{};
  std::optional<std::uint64_t> retreat_from_;  // step the last stall retreat began
  Eigen::Vector3d both_seen_ = Eigen::Vector3d::UnitZ();  // unit direction both cameras see
  bool retreating_ = false;
};

/// PFC planning's `teacher` backend.
class PlanningTeacher final : public Planning {
 public:
  using Params = PlanningParams;
  /// Throws std::invalid_argument naming the bad parameter.
  PlanningTeacher(const Calibration& calibration, const Params& params);
  void set_params(const Params& params);
  const Params& params() const { return params_; }
  void reset() override { rules_.reset(); }

  /// τ_p for step k from x_t (12-D, finite), the goal x_d and, if it arrived, the summary of
  /// step k. x_{t−1} is the x given for step k−1 (x_t itself when unknown: no proportional kick).
  /// Calling again with the same k (re-published step) gives the same answer.
  /// `valid`: v1's per-view flags (a1, a2, b1, b2); all true when omitted.
  control::PlannerOutput step(std::uint64_t k, const task::StateX& x, const task::StateX& x_d,
                              const std::optional<SummaryOut>& summary,
                              const task::ViewFlags& valid = {true, true, true, true}) override;
  /// s_T and τ_max of the task (the rest of Params kept).
  void set_task(const task::TaskParams& task) override;
  Status status() const override { return {rules_.suspended(), rules_.retreating()}; }
  /// Objects that got no attraction in the last step (AttractionRules::suspended).
  const std::array<bool, 2>& suspended() const { return rules_.suspended(); }
  /// Whether the last step retreated from a blind stall (see Params::stall_steps).
  bool retreating() const { return rules_.retreating(); }

  /// The predictions eq. 17 uses, from a summary (empty when it has no members).
  static std::vector<control::PredictedDistance> predictions(const SummaryOut& summary);

 private:
  Calibration cal_;
  Params params_;
  std::optional<control::AttractionPlanner> attraction_;
  std::optional<control::PredictiveRepulsion> predictive_;
  AttractionRules rules_{cal_.J_u};
};

}  // namespace neuroservo::regions
