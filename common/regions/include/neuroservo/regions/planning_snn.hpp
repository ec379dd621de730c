#pragma once
/// @file planning_snn.hpp
/// PFC planning's `snn` backend (SPEC §4): three trained spiking subnetworks in the teacher's
/// place, imitating PlanningTeacher (eqs. 16–19), one model file each:
///  - attraction: x_d, x_t, x_{t−1} → τ_p1 (eq. 16), bounded to τ_max;
///  - intrusion: the prediction summary (r̄, d̄, σ per horizon step) + s_T → τ_p2 (eqs. 17–18),
///    bounded to τ_max, with a comparison neuron that silences the block when min_j r̄_{t+j} > s_T;
///  - saturation: (τ_p1, τ_p2) → τ_p (eq. 19, "priority": the repulsion keeps its share).
/// What is network and what is rule:
///  - network: the three maps above and the intrusion gate;
///  - rule (coding): a value in or out may come as a coarse and a fine push-pull pair (the
///    rotations: one coarse spike, 0.125 rad/s, is more than eq. 16 asks near the goal);
///    inputs are differences (x_d − x_t, x_{t−1} − x_t, angles wrapped to
///    (−π, π]) and, for the summary, r̄_j = |s̄_j|, d̄_j = s̄_j / r̄_j and min_j r̄_j for the gate;
///    the intrusion block's τ̃ is published as the drive [−τ̃; τ̃; 0] (eq. 17's R_m† K_ar is in
///    the network, the drive's layout is not);
///  - rule (planner logic a network cannot carry, PlanningTeacher::Params, AttractionRules): the
///    blind policy (an object some camera does not see: no rotation, translation only in the seen
///    camera's image plane or none), the hidden partner (no attraction while the other object is
///    seen by no camera), the stall retreat (a timer over steps and a fixed drive), the tangential
///    boundary attraction (the attraction's component toward the other object removed near s_T),
///    x_{t−1} kept per step (a re-published step answers the same), no summary → no τ_p2, and the
///    published τ_p bounded to τ_max (the task's hard limit; the saturation network's own output
///    exceeds it only by its decoding error).
/// Why bounded targets: eq. 16's PI asks |τ_p1| up to ~35 τ_max (K_ai ≈ 13.7 /s at ≈ 20 µm a
/// px), eq. 17 up to ~34 τ_max; under "priority" eq. 19 uses only sat(τ_p2, τ_max) and
/// sat(τ_p1, τ_max − |τ_p2'|) = sat(sat(τ_p1, τ_max), …), so bounding each part to τ_max first
/// changes no τ_p and lets a population code resolve the part that matters. Hence `saturation:
/// priority` only (the other eq. 19 variants need the unbounded parts).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <neuroservo/control/planner_output.hpp>
#include <neuroservo/regions/spikes.hpp>
#include <neuroservo/regions/calibration.hpp>
#include <neuroservo/regions/interfaces.hpp>
#include <neuroservo/regions/planning.hpp>
#include <neuroservo/snn/model_file.hpp>

namespace neuroservo::regions {

/// Values in, values out of pfc_plan's subnetworks, in the order of a description's codings;
/// shared by `neuroservo train pfc_plan` and the backend so they cannot disagree.
struct PfcPlanCoding {
  enum class Subnet { attraction, intrusion, saturation };
  static constexpr std::array<std::string_view, 3> kSubnets{"attraction", "intrusion",
                                                            "saturation"};
  static std::string name(Subnet s) { return std::string(kSubnets[int(s)]); }
  /// Throws std::invalid_argument listing the subnets.
  static Subnet parse(const std::string& name);
  /// The subnet a description is, from its output names (tau_p1_*, tau_p2_*, tau_p_*). Throws
  /// std::runtime_error (naming `where`) for a non-pfc_plan description, unknown input or
  /// output names, or (intrusion) a missing gate layer "gate".
  static Subnet check(const snn::NetworkDesc& d, const std::string& where);

  /// τ bounded in norm by τ_max (control::saturate_norm).
  static Eigen::VectorXd bounded(const Eigen::VectorXd& tau, double tau_max);
  /// τ̃ of the predictive drive [−τ̃; τ̃; 0] bounded so that the drive's norm is at most τ_max.
  static Eigen::Vector3d bounded_tilde(const Eigen::Vector3d& tau_tilde, double tau_max);

  /// Attraction inputs. Names: e<i> = (x_d − x_t)_i, d<i> = (x_{t−1} − x_t)_i (i = 0..11 in
  /// x's layout; angles wrapped), x<i> = (x_t)_i, c<i> / s<i> = cos / sin of the angle (x_t)_i
  /// (i = 8..11: continuous where the angle wraps at ±π); each difference may come as a push-pull pair
  /// <name>_plus / <name>_minus and, to code it twice at two ranges (coarse and fine), with
  /// "_fine" before the suffix (e0_fine_plus).
  static std::vector<double> attraction_inputs(const snn::NetworkDesc& d, const task::StateX& x,
                                               const task::StateX& x_prev,
                                               const task::StateX& x_d);
  /// Intrusion inputs. Names: r<j>, d<j>_x|y|z, sigma<j> (j = 1..q: r̄_{t+j}, d̄_{t+j}, σ_{t+j}),
  /// r_min (min_j r̄_{t+j}, the gate's), s_T.
  static std::vector<double> intrusion_inputs(const snn::NetworkDesc& d, const SummaryOut& summary,
                                              double s_T);
  /// Saturation inputs. Names: tau_p1_<i> (i = 0..9, the bounded attraction), tau_p2_x|y|z (τ̃
  /// of the bounded predictive drive).
  static std::vector<double> saturation_inputs(const snn::NetworkDesc& d,
                                               const Eigen::VectorXd& tau_p1,
                                               const Eigen::Vector3d& tau_tilde);
  /// One output population: the value it codes (its index), its half (+1 plus, −1 minus) and,
  /// for a fine pair, the pair's range [0, fine_range].
  struct OutputSlot {
    long value = 0;
    int half = 1;
    bool fine = false;
    double fine_range = 0;
  };
  /// `d`'s output coding as slots: 10 values (attraction, saturation: tau_<p1|p>_<i>_plus/minus)
  /// or 3 (intrusion: τ̃, tau_p2_<x|y|z>_plus/minus), as push-pull pairs in value order, then
  /// optionally a fine pair for some values (<name>_fine_plus/minus, on [0, F]): the fine pair
  /// carries the part of the value within ±F and the coarse pair the rest, so a value near 0 (a
  /// rotation near the goal) is resolved at the fine pair's step and weighs in the loss at its
  /// range instead of the coarse one's. Built once per description (check() validates it).
  /// Throws std::runtime_error naming what does not fit.
  static std::vector<OutputSlot> output_slots(const snn::NetworkDesc& d);
  /// Targets in the output coding of `slots`.
  static std::vector<double> targets(const std::vector<OutputSlot>& slots, const Eigen::VectorXd& v);
  /// Decoded outputs → the values: plus − minus of each value's pairs, summed.
  static Eigen::VectorXd decode(const std::vector<OutputSlot>& slots,
                                const std::vector<double>& outputs);
};

/// One trained subnetwork, batch-1.
class PlanSubnet {
 public:
  PlanSubnet(const std::string& path, PfcPlanCoding::Subnet expected);
  ~PlanSubnet();
  /// Decoded values (plus − minus) for the input values.
  Eigen::VectorXd run(const std::vector<double>& inputs);
  const snn::NetworkDesc& description() const;
  const snn::Provenance& provenance() const { return provenance_; }
  const std::vector<snn::LayerStats>& last_stats() const;
  /// The gate layer's spikes in the last window (intrusion; −1 without a gate).
  long gate_spikes() const;
  int steps() const;
  const std::string& path() const { return path_; }
  const snn::InferenceSession& session() const { return *session_; }

 private:
  std::string path_;
  std::unique_ptr<snn::Network> net_;  // stable address: the session keeps a reference
  std::unique_ptr<snn::InferenceSession> session_;
  snn::Provenance provenance_;
  std::vector<PfcPlanCoding::OutputSlot> slots_;  // the output coding, parsed once
  int gate_layer_ = -1;
};

class PlanningSnn final : public Planning, public SpikeSource {
 public:
  /// `model_pattern`: the models' path with "{subnet}" (replaced by attraction, intrusion,
  /// saturation). `params`: the rules' parameters (PlanningTeacher's; saturation must be
  /// "priority"). Throws std::runtime_error naming a file that is not the subnet's, or
  /// std::invalid_argument for bad params.
  PlanningSnn(const Calibration& calibration, const PlanningTeacher::Params& params,
              const std::string& model_pattern);
  /// The three models by path, in PfcPlanCoding::kSubnets order.
  PlanningSnn(const Calibration& calibration, const PlanningTeacher::Params& params,
              const std::array<std::string, 3>& model_paths);
  /// "{subnet}" in `pattern` replaced by each subnet's name.
  static std::array<std::string, 3> model_paths(const std::string& pattern);
  ~PlanningSnn() override;

  control::PlannerOutput step(std::uint64_t k, const task::StateX& x, const task::StateX& x_d,
                              const std::optional<SummaryOut>& summary,
                              const task::ViewFlags& valid = {true, true, true, true}) override;
  /// Refuses a task whose s_T or τ_max is not the models' (the gate's weights and the bounded
  /// targets encode them).
  void set_task(const task::TaskParams& task) override;
  Status status() const override { return {rules_.suspended(), rules_.retreating()}; }
  void reset() override;

  /// Each subnetwork alone, on the teacher's inputs (eval control, tests).
  Eigen::VectorXd attraction(const task::StateX& x, const task::StateX& x_prev,
                             const task::StateX& x_d);
  /// τ̃ (zero when no member contributed).
  Eigen::Vector3d intrusion(const SummaryOut& summary);
  Eigen::VectorXd saturation(const Eigen::VectorXd& tau_p1, const Eigen::Vector3d& tau_tilde);
  PlanSubnet& subnet(PfcPlanCoding::Subnet s) { return *nets_[int(s)]; }
  double s_T() const { return s_T_; }
  double tau_max() const { return tau_max_; }

 private:
  Calibration cal_;
  PlanningTeacher::Params params_;
  std::array<std::unique_ptr<PlanSubnet>, 3> nets_;
  double s_T_ = 400.0, tau_max_ = 2000.0;
  AttractionRules rules_{cal_.J_u};  // as PlanningTeacher's
};

}  // namespace neuroservo::regions
