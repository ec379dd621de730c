#pragma once
/// @file cerebellum_snn.hpp
/// The cerebellum's `snn` backend (SPEC §4): a trained spiking network MF → GC → PC → DCN with a
/// comparison neuron that silences the block when r > s_T, imitating CerebellumTeacher
/// (eqs. 13–15). What is network and what is rule:
///  - network: the whole reaction τ̃_r from (s_t, s_T, s̃_{t−1}), the gate (r vs s_T), and the
///    block's memory s̃_t (decoded from its own output and fed back at the next step);
///  - rule: entering the region (the block was silent at t−1) the memory input is s_T d_s, as
///    the teacher's entry rule; a step with no valid distance outputs zero and keeps the memory;
///    at r = 0 (an overlap estimate: s has no direction) the network is given the last known
///    direction d_{s,t−1} for s's angles, as eq. 15 pushes the teacher along d_{s,t−1}. Without
///    it the angles of s = 0 read as +z, and on vision runs the network pushed the objects
///    together along that (docs/snn.md, "The overlap rule").
/// The coding of inputs and outputs (CerebellumCoding) is the one that `neuroservo train
/// cerebellum` trains on, so training and inference cannot disagree.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <neuroservo/regions/spikes.hpp>
#include <neuroservo/regions/interfaces.hpp>
#include <neuroservo/snn/model_file.hpp>

namespace neuroservo::regions {

/// Values in, values out of the cerebellum network, in the order of its description's codings.
struct CerebellumCoding {
  /// The values an input coding may carry, any subset in any order (the preset chooses): s_t as
  /// [r, θ, φ] (SPEC §1) and in Cartesian form, s_T, and the memory s̃_{t−1} (Cartesian). The
  /// gate needs s_r.
  static constexpr std::array<std::string_view, 10> kInputs{
      "s_r", "s_theta", "s_phi", "s_x", "s_y", "s_z", "s_T", "s_prev_x", "s_prev_y", "s_prev_z"};
  /// Push-pull pairs: τ̃ (x, y, z) then s̃_t (x, y, z), each as (plus, minus).
  static constexpr std::array<std::string_view, 12> kOutputs{
      "tau_x_plus",      "tau_x_minus",      "tau_y_plus",      "tau_y_minus",
      "tau_z_plus",      "tau_z_minus",      "s_tilde_x_plus",  "s_tilde_x_minus",
      "s_tilde_y_plus",  "s_tilde_y_minus",  "s_tilde_z_plus",  "s_tilde_z_minus"};

  /// Input values in the order of `d`'s input coding. `d_overlap` (unit) stands for s's
  /// direction where s = 0 (the angles; the Cartesian inputs stay 0): the last known d_s, +z
  /// when none is known (the teacher's fallback_direction).
  static std::vector<double> inputs(const snn::NetworkDesc& d, const Eigen::Vector3d& s,
                                    double s_T, const Eigen::Vector3d& s_tilde_prev,
                                    const Eigen::Vector3d& d_overlap = Eigen::Vector3d::UnitZ());
  static std::vector<double> targets(const Eigen::Vector3d& tau_tilde,
                                     const Eigen::Vector3d& s_tilde);
  struct Decoded {
    Eigen::Vector3d tau_tilde = Eigen::Vector3d::Zero();
    Eigen::Vector3d s_tilde = Eigen::Vector3d::Zero();
  };
  static Decoded decode(const std::vector<double>& outputs);
  /// The teacher's memory input at step t: s_{t−1} while inside, the entry value s_T d_s
  /// otherwise (d_s along s_t; d_overlap when s_t = 0).
  static Eigen::Vector3d memory_input(bool inside_prev, const Eigen::Vector3d& s_prev,
                                      const Eigen::Vector3d& s, double s_T,
                                      const Eigen::Vector3d& d_overlap = Eigen::Vector3d::UnitZ());
  /// Throws std::runtime_error (naming `where`) unless the description is a cerebellum network
  /// whose inputs are among kInputs (s_r included), whose outputs are exactly kOutputs, and which
  /// has a gate layer named "gate".
  static void check(const snn::NetworkDesc& d, const std::string& where);
};

/// The rule around the network (see the file comment): the memory s̃ fed back, the entry rule
/// and the overlap direction. CerebellumSnn runs it, and so does PPO's actor
/// (evaluation/cerebellum_ppo.hpp), so fine-tuning trains the network inside the rule it runs in.
class CerebellumRule {
 public:
  explicit CerebellumRule(double s_T = 400.0) : s_T_(s_T) {}
  /// The network's input values for a valid, finite s_t (records its direction as d_{s,t−1} of
  /// the next step).
  std::vector<double> inputs(const snn::NetworkDesc& d, const Eigen::Vector3d& s);
  /// After the window: `active` (the gate did not silence every step) and the decoded s̃_t.
  void update(bool active, const Eigen::Vector3d& s_tilde);
  void reset() { m_ = {}; }
  double s_T() const { return s_T_; }

 private:
  struct Memory {
    Eigen::Vector3d s_tilde = Eigen::Vector3d::Zero();
    bool inside = false;
    /// d_{s,t−1}: the direction of the last valid s with r > 0, kept outside the region too
    /// (as RepulsionState::d_prev); +z until one is seen.
    Eigen::Vector3d d_prev = Eigen::Vector3d::UnitZ();
  };
  double s_T_;
  Memory m_;
};

class CerebellumSnn final : public Cerebellum, public SpikeSource {
 public:
  /// `model_path` is read with snn::load_model (module "cerebellum") and checked. The s_T its
  /// gate compares against is the model's provenance metric "s_T_um". Throws std::runtime_error
  /// naming the file for a wrong module, layout or a missing s_T.
  explicit CerebellumSnn(const std::string& model_path);
  ~CerebellumSnn() override;

  /// Same k again (a re-published step) answers from the state before its first answer.
  CerebellumOut step(std::uint64_t k, const Eigen::Vector3d& s, bool valid = true) override;
  /// Refuses a task whose s_T is not the model's (the gate neuron's constant weights encode it).
  void set_task(const task::TaskParams& task) override;
  void reset() override;

  double s_T() const { return s_T_; }
  const snn::Provenance& provenance() const { return provenance_; }
  /// Per-layer spikes, rates and synaptic operations of the last step's window.
  const std::vector<snn::LayerStats>& last_stats() const;

 private:
  std::string path_;
  std::unique_ptr<snn::Network> net_;  // stable address: the session keeps a reference
  std::unique_ptr<snn::InferenceSession> session_;
  snn::Provenance provenance_;
  double s_T_ = 400.0;
  int gate_layer_ = -1;
  CerebellumRule rule_, rule_before_last_;
  std::optional<std::uint64_t> last_step_;
};

}  // namespace neuroservo::regions
