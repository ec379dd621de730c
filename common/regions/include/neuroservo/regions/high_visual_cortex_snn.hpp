#pragma once
/// @file high_visual_cortex_snn.hpp
/// VH's `snn` backend (SPEC §4): V1's state x_t → a trained spiking network → the distance s_t,
/// population-coded as [r, θ, φ] (the paper's) or as Cartesian push-pull pairs (vh_compact),
/// published as [r, θ, φ], imitating HighVisualCortexTeacher (eqs. 9–11). What is network and
/// what is rule:
///  - network: the map to s_t. With the paper's inputs (the 12 image features) it is the
///    whole of eqs. 9–11; with the calibrated inputs it is eq. 11, the shortest distance between
///    the two cylinders given their end-face centres and axes;
///  - rule (calibrated inputs only): eqs. 9–10 applied to x with the calibration, a fixed stage
///    in front of the network: p_s = (ᶜᵘJ_w)† (u_b − u_a) and the two axis directions (the
///    teacher's "exact" direction, eq. 10 where the angles do not determine it). A LIF layer of
///    constant weights cannot carry it: J† is linear but the axes need cos/sin of the angles and
///    a normalisation, and rate-coded spikes would quantise p_s at the input's resolution anyway.
///    Measured on an ANN, this stage is what a plain network struggles with (docs/snn.md);
///  - rule: s = r d_s(θ, φ) or [r, θ, φ] of s; overlap is r̂ = 0 (a silent r population or a
///    silent push-pull network); missing features give
///    valid = false with the teacher's reason.
/// VhCoding is shared by `neuroservo train vh` and the backend, so they cannot disagree. A model
/// records the calibration it was trained with (J_u, radii, lengths: the network holds eq. 11's
/// geometry, and J_u sets the features' pixel scale); a service whose calibration differs by more
/// than kCalibrationTolerance is refused at start.
#include <Eigen/Core>
#include <array>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include <neuroservo/regions/spikes.hpp>
#include <neuroservo/regions/calibration.hpp>
#include <neuroservo/regions/interfaces.hpp>
#include <neuroservo/snn/model_file.hpp>

namespace neuroservo::regions {

/// Values in, values out of the VH network, in the order of its description's codings.
struct VhCoding {
  /// The values an input coding may carry, any subset in any order (the preset chooses):
  /// the paper's input, V1's 12 features x (px, rad), as u_a1, v_a1, u_a2, v_a2, u_b1, ..., and
  /// alpha_a1, alpha_a2, alpha_b1, alpha_b2; or the calibrated stage's outputs: p_s (eq. 9,
  /// p_x, p_y, p_z in µm, b's end face relative to a's) with its length p_r, and the axis
  /// directions d_a, d_b (eq. 10; da_x ... db_z, unit vectors).
  ///
  /// Also the same geometry in each cylinder's own frame: pa_along = p_s·d_a and pa_perp =
  /// |p_s − (p_s·d_a) d_a| (b's end face along and off a's axis), pb_along = −p_s·d_b and
  /// pb_perp (a's end face along and off b's axis), and d_dot = d_a·d_b. Why: for long
  /// cylinders side by side (antiparallel, end faces at opposite ends) the distance is the
  /// small offset between the axes, a small difference of large p_s components, which the
  /// world-frame coding resolves only to about its neuron spacing.
  static constexpr std::array<std::string_view, 27> kInputs{
      "u_a1", "v_a1", "u_a2", "v_a2", "u_b1", "v_b1", "u_b2", "v_b2", "alpha_a1", "alpha_a2",
      "alpha_b1", "alpha_b2", "p_x", "p_y", "p_z", "p_r", "da_x", "da_y", "da_z", "db_x",
      "db_y", "db_z", "pa_along", "pa_perp", "pb_along", "pb_perp", "d_dot"};
  /// Outputs: [r, θ, φ] (the paper's), or s Cartesian as push-pull pairs (value = plus − minus,
  /// so contact is a silent network and no output wraps around at ±π).
  static constexpr std::array<std::string_view, 3> kOutputs{"r", "theta", "phi"};
  static constexpr std::array<std::string_view, 6> kCartesianOutputs{
      "s_x_plus", "s_x_minus", "s_y_plus", "s_y_minus", "s_z_plus", "s_z_minus"};
  static bool cartesian_outputs(const snn::NetworkDesc& d);
  /// How far a service's calibration may be from the model's: relative, on J_u (Frobenius norm),
  /// each radius and each length. The shipped deploy/config/calibration.yaml (a calibrate run)
  /// is 0.07 % from the simulator's exact one.
  static constexpr double kCalibrationTolerance = 0.01;

  /// Input values in the order of `d`'s input coding. x must be finite. Throws
  /// std::invalid_argument when the calibrated stage cannot be applied (rank-deficient J_u).
  static std::vector<double> inputs(const snn::NetworkDesc& d, const Calibration& cal,
                                    const task::StateX& x);
  /// Whether `d` takes any calibrated input (then eqs. 9–10 run in the coding).
  static bool calibrated(const snn::NetworkDesc& d);
  /// The targets: [r, θ, φ] (geometry::to_spherical of s).
  static std::vector<double> targets(const Eigen::Vector3d& sph);
  /// The targets in `d`'s output layout: [r, θ, φ] = sph, or s's push-pull pairs.
  static std::vector<double> targets(const snn::NetworkDesc& d, const Eigen::Vector3d& s,
                                     const Eigen::Vector3d& sph);
  /// Decoded outputs (or targets) in `d`'s layout → [r, θ, φ] (θ in (−π, π], φ in [0, π]).
  static Eigen::Vector3d spherical(const snn::NetworkDesc& d, const std::vector<double>& outputs);
  /// The calibration facts a model records, and the check of a service's calibration against
  /// them (throws std::runtime_error naming `where`, the field and both values).
  static nlohmann::json calibration_facts(const Calibration& cal);
  static void check_calibration(const nlohmann::json& facts, const Calibration& cal,
                                const std::string& where);
  /// The calibration a model records (J_u, radii, lengths; the rest at Calibration's defaults),
  /// e.g. to test it on states that carry none (eval traces). Throws std::runtime_error naming
  /// `where` when the facts lack it.
  static Calibration calibration_of(const nlohmann::json& facts, const std::string& where);
  /// Throws std::runtime_error (naming `where`) unless `d` is a vh network whose inputs are
  /// among kInputs and whose outputs are exactly r, theta, phi with r's range starting at 0 (so
  /// a silent population decodes to contact), or kCartesianOutputs, each from 0.
  static void check(const snn::NetworkDesc& d, const std::string& where);
};

class HighVisualCortexSnn final : public HighVisualCortex, public SpikeSource {
 public:
  /// `model_path` is read with snn::load_model (module "vh") and checked, then `calibration`
  /// against the one the model records. Throws std::runtime_error naming the file for a wrong
  /// module, layout or calibration.
  HighVisualCortexSnn(const std::string& model_path, const Calibration& calibration);
  ~HighVisualCortexSnn() override;

  /// Stateless: a re-published step k answers the same. x with a non-finite entry gives
  /// valid = false, "state has missing features" (as the teacher).
  DistanceEstimate step(std::uint64_t k, const task::StateX& x) override;
  /// The decoded [r, θ, φ] of x (no DistanceEstimate assembly), for evaluation.
  Eigen::Vector3d decode(const task::StateX& x);

  const snn::Provenance& provenance() const { return provenance_; }
  const snn::Network& network() const { return *net_; }
  /// Per-layer spikes, rates and synaptic operations of the last step's window.
  const std::vector<snn::LayerStats>& last_stats() const;

 private:
  std::string path_;
  Calibration cal_;
  std::unique_ptr<snn::Network> net_;  // stable address: the session keeps a reference
  std::unique_ptr<snn::InferenceSession> session_;
  snn::Provenance provenance_;
  bool calibrated_ = false;
};

}  // namespace neuroservo::regions
