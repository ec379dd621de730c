#pragma once
/// @file prediction_snn.hpp
/// A PFC prediction member's `snn` backend (SPEC §4): the last m+1 = 5 distance vectors → a fixed
/// random LSM → a trained FC readout → the next q distance vectors, imitating the future the
/// rig's truth had (the teacher members are polynomial fits; the network learns from the truth).
/// What is network and what is rule:
///  - network: the whole map from the coded history to the predicted changes s_{t+j} − s_t;
///  - rule: the backend keeps the last 5 distances itself (as PredictionMemberTeacher), a step
///    missing from them is filled from a least-squares line through the known ones (so the
///    first steps of an episode see "no motion yet" rather than a jump), and the decoded
///    changes are added to s_t to publish absolute predictions.
/// Coding (PfcPredictCoding) is relative, Cartesian: inputs s_t − s_{t−k}, outputs s_{t+j} − s_t.
/// Coded absolutely the state's range (0..5800 µm) swamps the one-step change (std 20–30 µm a
/// axis) at any affordable resolution; relative values carry only the motion (docs/snn.md).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <neuroservo/regions/spikes.hpp>
#include <neuroservo/regions/interfaces.hpp>
#include <neuroservo/snn/model_file.hpp>

namespace neuroservo::regions {

/// Values in, values out of a prediction member's network, in the order of its codings; shared
/// by `neuroservo train pfc_predict` and the backend so they cannot disagree.
struct PfcPredictCoding {
  static constexpr int kHistory = 5;  ///< m + 1 distance vectors in (SPEC §4)
  /// The values an input coding may carry, any subset in any order (the preset chooses): the
  /// changes d_k = s_t − s_{t−k} (k = 1..4, Cartesian) and the current s_t. A change may also
  /// come as a push-pull pair, d1_x_plus = max(d, 0) and d1_x_minus = max(−d, 0), so no motion
  /// is silence rather than half the population firing.
  static constexpr std::array<std::string_view, 16> kInputs{
      "d1_x", "d1_y", "d1_z", "d2_x", "d2_y", "d2_z", "d3_x", "d3_y",
      "d3_z", "d4_x", "d4_y", "d4_z", "s_x",  "s_y",  "s_z",  "s_r"};
  /// Output j·3 + a (j = 0..q−1, axis a) is named p<j+1>_<x|y|z>: s_{t+j+1} − s_t; or, with
  /// push-pull outputs, each is the pair p<j+1>_<a>_plus, p<j+1>_<a>_minus (value = plus −
  /// minus), so "no motion" is a silent pair instead of exactly half of a population.
  static std::string output_name(int j, int axis);
  static bool push_pull_outputs(const snn::NetworkDesc& d);

  /// `history`: s_{t−4} … s_t, oldest first. Input values in the order of `d`'s input coding.
  static std::vector<double> inputs(const snn::NetworkDesc& d,
                                    const std::array<Eigen::Vector3d, kHistory>& history);
  /// The targets (in `d`'s output coding) of the q true next distances: s_{t+j} − s_t.
  static std::vector<double> targets(const snn::NetworkDesc& d, const Eigen::Vector3d& s_t,
                                     const std::vector<Eigen::Vector3d>& next);
  /// Decoded outputs → the 3q changes s_{t+j} − s_t.
  static std::vector<double> changes(const snn::NetworkDesc& d, const std::vector<double>& outputs);
  /// Absolute predictions s_t + decoded change, q of them.
  static std::vector<Eigen::Vector3d> decode(const snn::NetworkDesc& d,
                                             const std::vector<double>& outputs,
                                             const Eigen::Vector3d& s_t);
  /// q of a checked description (its output count / 3).
  static int horizon(const snn::NetworkDesc& d);
  /// Throws std::runtime_error (naming `where`) unless `d` is a pfc_predict network whose inputs
  /// are among kInputs, whose outputs are p1_x, p1_y, p1_z, …, pq_z (or their push-pull pairs),
  /// and which has an LSM.
  static void check(const snn::NetworkDesc& d, const std::string& where);

  /// Member i of an ensemble built from one preset. Members differ in the LSM's seed and
  /// structure (the connection length scale λ, hence its recurrent density) and in the readout's
  /// initial weights, so their errors are not the same errors; member 0 is the preset itself.
  struct Variant {
    std::uint64_t lsm_seed = 1, init_seed = 1;
    double lambda = 2.0;
  };
  static Variant variant(const snn::NetworkDesc& preset, int member);
  /// The preset's description with member i's variant applied (name gets "_m<i>").
  static snn::NetworkDesc member_description(const snn::NetworkDesc& preset, int member);
};

class PredictionMemberSnn final : public Predictor, public SpikeSource {
 public:
  /// `model_path` is read with snn::load_model (module "pfc_predict") and checked; the model's
  /// provenance metric "member" (when present) must be `member`, and its q must be `horizon`.
  /// Throws std::runtime_error naming the file.
  PredictionMemberSnn(const std::string& model_path, int member, int horizon);
  ~PredictionMemberSnn() override;

  /// Adds s of step k and predicts k+1..k+q. Steps ≥ k already held are dropped first, so a
  /// re-published step (or a new episode from a lower step) answers as the first time.
  std::vector<Eigen::Vector3d> step(std::uint64_t k, const Eigen::Vector3d& s,
                                    bool valid = true) override;
  int member() const override { return member_; }
  int horizon() const override { return horizon_; }
  void reset() override { past_.clear(); }

  const snn::Provenance& provenance() const { return provenance_; }
  /// Per-layer spikes, rates and synaptic operations of the last step's window.
  const std::vector<snn::LayerStats>& last_stats() const;

  /// s_{t−4} … s_t at step k from the known distances of steps k−4..k (at least one): a missing
  /// step takes the least-squares line through the known ones (their value when only one).
  static std::array<Eigen::Vector3d, PfcPredictCoding::kHistory> fill_history(
      const std::map<std::uint64_t, Eigen::Vector3d>& known, std::uint64_t k);

 private:
  std::string path_;
  int member_ = 0, horizon_ = 3;
  std::unique_ptr<snn::Network> net_;  // stable address: the session keeps a reference
  std::unique_ptr<snn::InferenceSession> session_;
  snn::Provenance provenance_;
  std::map<std::uint64_t, Eigen::Vector3d> past_;
};

}  // namespace neuroservo::regions
