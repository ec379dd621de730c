#pragma once
/// @file interfaces.hpp
/// One interface per brain region (SPEC §4–5), each with the ports it declares, as a Drake system
/// declares its ports: a port names what a region takes or gives per rig step and its message
/// type; which topic and QoS profile carry it is the loop declaration's business (common/loop).
/// Each region has backends (backends.hpp): `teacher`, the classical pipeline of SPEC §3, and
/// `snn`, its spiking network. Service shells and every in-process loop construct regions through
/// backends.hpp only, so a new backend is added in one place.
///
/// Lockstep contract (every interface): step(k, ...) of the same k again (the rig re-published
/// step k) gives the same answer as the first time; a k lower than the last starts a new episode.
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <optional>
#include <string_view>
#include <vector>

#include <neuroservo/control/planner_output.hpp>
#include <neuroservo/task/task.hpp>
#include <neuroservo/task/vectors.hpp>
#include <opencv2/core.hpp>

#include <neuroservo/geometry/cylinder.hpp>
#include <neuroservo/geometry/distance.hpp>

namespace neuroservo::regions {

// ---- What the regions give (the decoded values their messages carry) ------------------------

/// What V1 publishes on v1/state.
struct VisualState {
  task::StateX x = task::StateX::unknown();  ///< x_t
  std::array<double, 4> radius_px{NAN, NAN, NAN, NAN};  ///< a cam1, a cam2, b cam1, b cam2
  task::ViewFlags valid{};  ///< same order: feature reliable now
  bool all_valid() const { return valid[0] && valid[1] && valid[2] && valid[3]; }
};

/// What VH publishes on vh/distance.
struct DistanceEstimate {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();  ///< p_b* − p_a* [µm]
  geometry::Spherical sph;                      ///< [r, θ, φ]
  bool overlap = false;
  bool valid = false;  ///< false: an input feature was missing or the geometry degenerate
  std::string reason;  ///< why not valid
  geometry::Cylinder a, b;  ///< the reconstructed cylinders (a's end face at the origin)
};

/// Ensemble mean and spread of one step.
struct SummaryOut {
  std::uint64_t step = 0;
  int members = 0;  ///< members that contributed a prediction
  int horizon = 0;
  std::vector<Eigen::Vector3d> mean;  ///< q
  /// q: σ_j = sqrt(mean over members of |s_m,j − s̄_j|²), the RMS distance of the members from
  /// their mean (population form, so one member gives 0). Units µm, like eq. 18's σ.
  std::vector<double> sigma;
  bool complete = false;  ///< every member alive arrived (else the deadline passed)
};

/// What the cerebellum publishes on cerebellum/torque.
struct CerebellumOut {
  task::Drive tau = task::Drive::zero();  ///< [−τ̃; τ̃; 0₄]
  Eigen::Vector3d tau_tilde = Eigen::Vector3d::Zero();
  bool active = false;  ///< r ≤ s_T and the distance was valid
};

// ---- The regions -----------------------------------------------------------------------------

/// A port: its name within the region and the message type that carries it (idl/).
/// `latched`: a state that holds until replaced (task/goal), not one sample per step.
struct Port {
  std::string_view name;
  std::string_view message;
  bool latched = false;
};

/// V1: both cameras' frames of a step → x_t, radii, a validity flag per view.
class PrimaryVisualCortex {
 public:
  static constexpr std::string_view kName = "v1";
  static constexpr std::array<Port, 1> kInputs{{{"frames", "CameraPair"}}};
  static constexpr std::array<Port, 1> kOutputs{{{"state", "ObjectState"}}};
  virtual ~PrimaryVisualCortex() = default;
  /// Frames are CV_8UC1 (camera 1, camera 2). Throws std::invalid_argument for a frame of the
  /// wrong type or size.
  VisualState step(std::uint64_t k, const cv::Mat& frame1, const cv::Mat& frame2);
  virtual void reset() = 0;

 protected:
  virtual VisualState compute(const cv::Mat& frame1, const cv::Mat& frame2) = 0;
  /// The step compute() is answering (a decorator passes it on to the backends it wraps).
  std::uint64_t computing_step() const { return computing_; }

 private:
  std::optional<std::uint64_t> last_step_;
  std::uint64_t computing_ = 0;
  VisualState last_;
};

/// VH: x_t → s_t, [r, θ, φ], overlap (eqs. 9–11 for the teacher).
class HighVisualCortex {
 public:
  static constexpr std::string_view kName = "vh";
  static constexpr std::array<Port, 1> kInputs{{{"state", "ObjectState"}}};
  static constexpr std::array<Port, 1> kOutputs{{{"distance", "Distance"}}};
  virtual ~HighVisualCortex() = default;
  /// Non-finite entries give valid = false (a missing feature is an ordinary event on a rig).
  virtual DistanceEstimate step(std::uint64_t k, const task::StateX& x) = 0;
};

/// One member of the prediction ensemble: the distance history → s_{t+1..t+q}.
class Predictor {
 public:
  static constexpr std::string_view kName = "pfc_predict";
  static constexpr std::array<Port, 1> kInputs{{{"distance", "Distance"}}};
  static constexpr std::array<Port, 1> kOutputs{{{"prediction", "MemberPrediction"}}};
  virtual ~Predictor() = default;
  /// Adds s of step k (valid = false: not added); returns q vectors, or none while no valid
  /// distance is known.
  virtual std::vector<Eigen::Vector3d> step(std::uint64_t k, const Eigen::Vector3d& s,
                                            bool valid) = 0;
  virtual int member() const = 0;
  virtual int horizon() const = 0;
  virtual void reset() = 0;
};

/// The ensemble's summary: the members' predictions of a step → means s̄_{t+j} and σ_{t+j}.
/// Which members a step waits for (the deadline) is the service's business (PredictionSummary).
class PredictionSummariser {
 public:
  static constexpr std::string_view kName = "pfc_summary";
  static constexpr std::array<Port, 1> kInputs{{{"members", "MemberPrediction"}}};
  static constexpr std::array<Port, 1> kOutputs{{{"summary", "PredictionSummary"}}};
  virtual ~PredictionSummariser() = default;
  /// Predictions of another horizon than horizon() are left out; `members` counts the used ones.
  virtual SummaryOut summarise(std::uint64_t k,
                               const std::vector<std::vector<Eigen::Vector3d>>& predictions) = 0;
  /// The same with the member index of each prediction (`members[i]` made `predictions[i]`),
  /// for a summary that weighs members by who they are (the snn backend's member slots); the
  /// default ignores the indices.
  virtual SummaryOut summarise_members(std::uint64_t k, const std::vector<int>& members,
                                       const std::vector<std::vector<Eigen::Vector3d>>& predictions) {
    (void)members;
    return summarise(k, predictions);
  }
  virtual int horizon() const = 0;
  /// True when σ already covers the members missing from a round (a network trained on member
  /// subsets); false (the teacher's spread): PredictionSummary widens σ itself (prediction.hpp).
  virtual bool sigma_covers_missing_members() const { return false; }
};

/// PFC planning: x_t, x_d and the summary → τ_p (eqs. 16–19 for the teacher).
class Planning {
 public:
  static constexpr std::string_view kName = "pfc_plan";
  static constexpr std::array<Port, 3> kInputs{
      {{"state", "ObjectState"}, {"goal", "Goal", true}, {"summary", "PredictionSummary"}}};
  static constexpr std::array<Port, 1> kOutputs{{{"torque", "Torque"}}};
  /// What the last step did besides planning (health reports).
  struct Status {
    std::array<bool, 2> suspended{};  ///< per object: no attraction (blind, or the other blind)
    bool retreating = false;          ///< retreating from a blind stall
  };
  virtual ~Planning() = default;
  /// τ_p for step k from x_t (finite), the goal x_d and, if it arrived, step k's summary;
  /// `valid`: V1's per-view flags.
  virtual control::PlannerOutput step(std::uint64_t k, const task::StateX& x,
                                      const task::StateX& x_d,
                                      const std::optional<SummaryOut>& summary,
                                      const task::ViewFlags& valid) = 0;
  /// The task of task/goal (s_T, τ_max). Throws std::invalid_argument for a bad one.
  virtual void set_task(const task::TaskParams& task) = 0;
  virtual Status status() const = 0;
  virtual void reset() = 0;
};

/// The cerebellum: s_t → τ_r, gated off (zero, inactive) when r > s_T.
class Cerebellum {
 public:
  static constexpr std::string_view kName = "cerebellum";
  static constexpr std::array<Port, 2> kInputs{{{"distance", "Distance"}, {"goal", "Goal", true}}};
  static constexpr std::array<Port, 1> kOutputs{{{"torque", "Torque"}}};
  virtual ~Cerebellum() = default;
  virtual CerebellumOut step(std::uint64_t k, const Eigen::Vector3d& s, bool valid) = 0;
  /// The task of task/goal (s_T). Throws std::invalid_argument for a bad one.
  virtual void set_task(const task::TaskParams& task) = 0;
  virtual void reset() = 0;
};

}  // namespace neuroservo::regions
