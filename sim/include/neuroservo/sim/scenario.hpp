#pragma once
/// @file scenario.hpp
/// Seeded start/goal poses for both objects, for training and evaluation episodes.
///
/// Every sample has both objects' silhouettes (bounding boxes of the projected end discs) inside
/// both images with a margin, both poses inside the axis travel limits, the two objects at
/// least min_clearance_um apart at start and at goal, and, at start and at goal, every end face
/// clear of the other object's silhouette in both views (end_face_clear_px): a goal whose end face
/// is hidden in a view can never be servoed to by vision (its features there are unmeasurable).
/// Overlaps during the passage are kept: they are what the vision pipeline must track through.
/// (The holders the renderer draws are not part of this check: they sit beyond the far ends, away
/// from the other object's free end, in the default set-up.)
/// With probability crossing_fraction an
/// episode is built to *cross*: along the straight path (all five coordinates of each object
/// interpolated linearly from start to goal with the same progress s ∈ [0, 1]; roughly what an
/// attraction planner with equal gains on every coordinate drives) the objects come closer than s_T,
/// so that without avoidance the episode intrudes into the too-close region.
///
/// Distances: the closest-distance hook when set (exact, e.g. the geometry library), otherwise the
/// capsule bound |axis segment distance| − R_a − R_b (hand-written closed form after Ericson,
/// Real-Time Collision Detection §5.1.9), which never exceeds the true cylinder distance, so the
/// clearance checks stay conservative; the crossing test may then over-report crossings (the bound
/// is low by up to R near the flat end faces; set the hook for exact crossing labels). Measured with the defaults (seed 3,
/// 1000 samples, capsule bound): 85 % of episodes cross, 0.11 ms a sample; with
/// crossing_fraction 0, 41 % cross by chance.
///
/// Determinism: std::mt19937_64 with the seed, mapped to reals by hand ((x >> 11)·2⁻⁵³) rather than
/// by std::uniform_real_distribution, whose output differs between standard libraries.
#include <array>
#include <cstdint>
#include <numbers>
#include <random>
#include <string>

#include "neuroservo/sim/rig.hpp"

namespace neuroservo::sim {

/// Object sizes, zoom and travel limits come from the RigConfig given to the sampler (defaults:
/// R = 492.5 µm, L = 6000 µm, M = 0.7, at which two such objects fit both views with margin).
struct SamplerConfig {
  std::uint64_t seed = 1;  ///< any value; same seed → same sequence of scenarios
  /// Silhouettes keep this far inside both images [output px of each camera], >= 0.
  double image_margin_px = 40.0;
  /// Smallest gap between the objects at start and goal [µm], >= 0. Default 500 µm, above the
  /// default s_T, so that no episode starts or ends inside the too-close region.
  double min_clearance_um = 500.0;
  double s_T_um = 400.0;  ///< too-close threshold s_T [µm], the task's (rig.yaml task.s_T sets it)
  /// Fraction of episodes built to cross (intrude without avoidance), in [0, 1].
  double crossing_fraction = 0.8;
  /// Yaw of a's and b's axis is drawn in centre ± spread [rad]. Defaults: holders on opposite
  /// sides, a's axis towards (−x, −y), b's towards (+x, +y): both cameras see both obliquely.
  std::array<double, 2> yaw_center_rad = {-0.75 * std::numbers::pi, 0.25 * std::numbers::pi};
  double yaw_spread_rad = 0.3;  ///< >= 0; keeps d away from either view axis (α defined)
  double pitch_min_rad = -0.25;  ///< pitch range, within the travel limits, min <= max
  double pitch_max_rad = 0.25;
  /// End-face centres are drawn in this box around the origin [µm], > 0 per axis.
  Eigen::Vector3d workspace_half_extent_um = Eigen::Vector3d(3500.0, 3500.0, 2500.0);
  double min_travel_um = 800.0;  ///< smallest |goal − start| of each end face [µm], >= 0
  /// At start and at goal, in both cameras, each object's projected end disc keeps at least this
  /// far from the other object's silhouette [output px of each camera], >= 0; 0 = off (overlap
  /// allowed). Default 10 px (0.4 R at downscale 4): the end-face fit needs its outline and the
  /// edges just behind it visible, with a little room for defocus blur.
  double end_face_clear_px = 10.0;
  int path_samples = 64;         ///< points checked along a path, in [2, 100000]
  int max_attempts = 200000;     ///< tries per scenario before throwing std::runtime_error, >= 1

  static const io::Table<SamplerConfig>& table();  ///< every field's range, unit, doc
};

/// Each field against its table() declaration, then pitch_min_rad <= pitch_max_rad; throws
/// io::ParamError (std::invalid_argument) naming the bad field.
void validate(const SamplerConfig& c, const std::string& name = "SamplerConfig");

/// Reads a SamplerConfig from a config section whose keys are the field names above (all
/// optional; yaw_center_rad: [a, b], workspace_half_extent_um: [x, y, z]) and finishes it.
/// Unknown keys, wrong types and bad values throw io::ConfigError naming the file, the key and the
/// allowed keys or values.
SamplerConfig read_sampler_config(io::ConfigReader& cfg);

struct Scenario {
  std::array<Pose, 2> start;  ///< [object]
  std::array<Pose, 2> goal;   ///< [object]
  bool crossing = false;      ///< the straight path comes closer than s_T
  double min_path_gap_um = 0.0;  ///< smallest gap along the straight path (0 when overlapping)
};

class ScenarioSampler {
 public:
  /// Uses rig's cameras, object shapes and travel limits.
  ScenarioSampler(const RigConfig& rig, const SamplerConfig& cfg = {});

  /// Next scenario of the seeded sequence.
  Scenario sample();

  /// Exact distances for the checks (default: the conservative capsule bound).
  void set_closest_distance(ClosestDistanceFn fn) { closest_ = std::move(fn); }

  /// Gap between a at pose pa and b at pose pb [µm] (0 when overlapping).
  double gap(const Pose& pa, const Pose& pb) const;
  /// Object o's silhouette lies inside both images with the margin.
  bool in_view(int object, const Pose& p) const;
  /// Pose inside the travel limits.
  bool in_limits(const Pose& p) const;
  /// Smallest image distance [px], over both cameras and both objects, from an object's projected
  /// end disc to the other object's silhouette at poses pa, pb (0 when they overlap).
  double end_face_clearance(const Pose& pa, const Pose& pb) const;
  /// Smallest gap along the straight path of s (interpolated as described above).
  double min_path_gap(const Scenario& s) const;
  static Pose interpolate(const Pose& a, const Pose& b, double s);

  const SamplerConfig& config() const { return cfg_; }

 private:
  double uniform(double lo, double hi);
  Pose random_orientation(int object, const Eigen::Vector3d& position);
  bool valid_endpoints(const Scenario& s) const;

  RigConfig rig_;
  SamplerConfig cfg_;
  std::array<Camera, 2> cams_;
  ClosestDistanceFn closest_;
  std::mt19937_64 gen_;
};

}  // namespace neuroservo::sim
