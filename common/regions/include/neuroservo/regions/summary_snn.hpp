#pragma once
/// @file summary_snn.hpp
/// The PFC prediction summary's `snn` backend (SPEC §4: the n members' predictions → 3 × 500
/// → means s̄_{t+1..t+q} and σ_{t+1..t+q}), trained on the members' outputs over sequences the
/// members never trained on, against the rig's truth.
/// What is network and what is rule:
///  - network: from the members' predictions (each relative to their plain mean c_j) and which
///    members are present, the correction s̄_j − c_j and σ_j;
///  - rule: c_j, the plain mean of the members present (the teacher's mean), is the reference
///    the network's inputs and outputs are relative to, and is added back to publish absolute
///    means; σ is multiplied by the calibration the training measured on held-out episodes
///    (`sigma_scale` in the model's provenance).
/// Member slots: slot i takes member i's prediction and a presence input that fires every step
/// while member i contributes. A lost or late member leaves its slot silent; training draws
/// random subsets of the members (half the windows), so the network answers any non-empty
/// subset (one member: its prediction, corrected, and the σ the network learned for it alone).
/// Members whose index has no slot are not used, and SummaryOut::members counts those used.
/// σ_j is trained to the realised error of the mean, |s_{t+j} − c_j| × kSigmaTarget: for a
/// Gaussian 3-D error the share within kSigmaTarget·E|e| is 68.3 %, so σ means "the truth is
/// within σ of s̄ for 68 % of steps", the share eval control's calibration counts. The members'
/// own spread is not used as the target: the shipped members agree more than they are right
/// (29 % of truths within their 1σ, docs/snn.md).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <neuroservo/regions/spikes.hpp>
#include <neuroservo/regions/interfaces.hpp>
#include <neuroservo/snn/model_file.hpp>

namespace neuroservo::regions {

/// Values in, values out of the summary's network, in the order of its codings; shared by
/// `neuroservo train pfc_summary`, eval control and the backend so they cannot disagree.
/// Input names: present_m<i> (1 while member i contributes); m<i>_p<j>_<a> (member i's
/// s_{t+j} − c_j, axis a in x, y, z); c<j>_<a> for j ≥ 2 (c_j − c_{j−1}, the mean's motion,
/// which carries the speed the members see); each of the last two optionally as a push-pull pair
/// (_plus = max(v, 0), _minus = max(−v, 0)). Output names: p<j>_<a> (s̄_j − c_j, optionally as a
/// push-pull pair) for j = 1..q, then sigma<j>.
struct PfcSummaryCoding {
  /// E|e| → the 68.3 % radius of a 3-D isotropic Gaussian error: chi_3 quantile 1.87796 over
  /// the Maxwell mean 2 sqrt(2/π) = 1.59577.
  static constexpr double kSigmaTarget = 1.1768380127696099;
  /// Member slots (the present_m<i> inputs; they must be m0 .. m<n−1>).
  static int slots(const snn::NetworkDesc& d);
  /// q (the sigma<j> outputs).
  static int horizon(const snn::NetworkDesc& d);
  /// Throws std::runtime_error naming `where` unless `d` is a pfc_summary network this build
  /// codes: known input and output names, a presence input per slot, q sigma outputs last.
  static void check(const snn::NetworkDesc& d, const std::string& where);

  /// `by_slot[i]`: member i's q predictions, empty when member i is absent (size = slots).
  /// The plain mean c_j of the present members (empty when none is present).
  static std::vector<Eigen::Vector3d> reference(
      const std::vector<std::vector<Eigen::Vector3d>>& by_slot, int horizon);
  static std::vector<double> inputs(const snn::NetworkDesc& d,
                                    const std::vector<std::vector<Eigen::Vector3d>>& by_slot);
  /// Targets for the true s_{t+j}: s_{t+j} − c_j, and σ_j = kSigmaTarget |s_{t+j} − c_j|, or
  /// `sigma[j]` when given (the members' spread, for comparison: train --sigma-target spread).
  static std::vector<double> targets(const snn::NetworkDesc& d,
                                     const std::vector<Eigen::Vector3d>& reference,
                                     const std::vector<Eigen::Vector3d>& truth,
                                     const std::vector<double>& sigma = {});
  /// Decoded outputs → the corrections s̄_j − c_j (3q values, j-major) and the raw σ_j (q).
  static void split(const snn::NetworkDesc& d, const std::vector<double>& outputs,
                    std::vector<Eigen::Vector3d>& correction, std::vector<double>& sigma);
};

class PredictionSummarySnn final : public PredictionSummariser, public SpikeSource {
 public:
  /// `model_path` is read with snn::load_model (module "pfc_summary") and checked; its q must
  /// be `horizon` and it must have a slot for each of the `expected_members` members (0 .. n−1).
  /// Throws std::runtime_error naming the file.
  PredictionSummarySnn(const std::string& model_path, int horizon, int expected_members);
  ~PredictionSummarySnn() override;

  /// `predictions` are taken as members 0, 1, … in order (the in-process loop's members, all
  /// heard); use summarise_members when some are missing.
  SummaryOut summarise(std::uint64_t k,
                       const std::vector<std::vector<Eigen::Vector3d>>& predictions) override;
  SummaryOut summarise_members(std::uint64_t k, const std::vector<int>& members,
                               const std::vector<std::vector<Eigen::Vector3d>>& predictions) override;
  int horizon() const override { return horizon_; }
  /// Trained on random member subsets with σ to the realised error: it knows what a missing
  /// member costs, so PredictionSummary does not widen its σ again.
  bool sigma_covers_missing_members() const override { return true; }
  int slots() const { return slots_; }
  /// The held-out calibration factor of σ_j applied to the network's raw σ (1 when the model
  /// has none).
  const std::vector<double>& sigma_scale() const { return sigma_scale_; }
  /// The summary of member slots directly (by_slot[i] empty: member i absent); `calibrated`
  /// false gives the network's raw σ.
  SummaryOut summarise_slots(std::uint64_t k, const std::vector<std::vector<Eigen::Vector3d>>& by_slot,
                             bool calibrated = true);

  const snn::Provenance& provenance() const { return provenance_; }
  /// Per-layer spikes, rates and synaptic operations of the last summary's window.
  const std::vector<snn::LayerStats>& last_stats() const;

 private:
  std::string path_;
  int horizon_ = 3, slots_ = 3;
  std::vector<double> sigma_scale_;
  std::unique_ptr<snn::Network> net_;  // stable address: the session keeps a reference
  std::unique_ptr<snn::InferenceSession> session_;
  snn::Provenance provenance_;
};

}  // namespace neuroservo::regions
