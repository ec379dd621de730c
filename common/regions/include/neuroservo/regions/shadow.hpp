#pragma once
/// @file shadow.hpp
/// Shadow mode (issue 11): a region configured `backend: snn` with `shadow: teacher` runs its
/// teacher beside its spiking network on the same inputs. The network's answer is the region's
/// answer (what the loop uses); the teacher's is only compared with it, per decoded feature, so a
/// lab can check a network against its teacher on a live rig. backends.hpp builds the shadowed
/// region; the service shell publishes each step's record on `<region>/shadow` and the running
/// statistics on `health`; `neuroservo eval` sums them per region into summary.json.
///
/// The decorators keep each interface's lockstep contract: a re-published step k is answered by
/// both backends as before and is not counted twice.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <neuroservo/regions/interfaces.hpp>

namespace neuroservo::regions {

/// The allowed values of a config's `shadow` key (service_config.hpp reads it).
inline const std::vector<std::string> kShadowValues{"none", "teacher"};

/// One decoded output value of both backends.
struct ShadowFeature {
  std::string name;
  double snn = 0.0;
  double teacher = 0.0;
  bool angle = false;  ///< a difference of angles is wrapped to (−π, π]
  /// snn − teacher (wrapped for angles); NaN when either is not finite.
  double difference() const;
};

/// What both backends answered for one step.
struct ShadowRecord {
  std::uint64_t step = 0;
  std::vector<ShadowFeature> features;
};

/// Running disagreement per feature, over the steps where both values were finite.
class ShadowStats {
 public:
  struct Feature {
    std::string name;
    long n = 0;         ///< steps with a finite difference
    long missing = 0;   ///< steps where one backend had no finite value
    double sum = 0.0, sum_abs = 0.0, sum_sq = 0.0, max_abs = 0.0;
    double mean() const { return n ? sum / double(n) : 0.0; }      ///< bias, snn − teacher
    double mean_abs() const { return n ? sum_abs / double(n) : 0.0; }
    double rms() const;
  };
  void add(const ShadowRecord& r);
  /// Sums another region instance's statistics in (eval: one instance per episode).
  void merge(const ShadowStats& other);
  long steps() const { return steps_; }
  const std::vector<Feature>& features() const { return features_; }
  /// One line for `health`: the step count and the `top` features of largest mean |Δ|.
  std::string text(std::size_t top = 3) const;

 private:
  Feature& feature(const std::string& name);
  long steps_ = 0;
  std::vector<Feature> features_;
};

/// Statistics per region, in the order regions were first added.
using ShadowByRegion = std::vector<std::pair<std::string, ShadowStats>>;
/// Sums `stats` into `region`'s entry, adding the entry when it is new.
void add_shadow(ShadowByRegion& by_region, std::string_view region, const ShadowStats& stats);

/// What a shadowed region exposes besides its interface (found with dynamic_cast).
class Shadowed {
 public:
  virtual ~Shadowed() = default;
  /// The newest step both backends answered (empty before the first).
  const std::optional<ShadowRecord>& last_shadow() const { return last_; }
  const ShadowStats& shadow_stats() const { return stats_; }

 protected:
  /// Keeps the record; counts it unless it is step `step` again (a re-published step).
  void keep(std::uint64_t step, std::vector<ShadowFeature> features);

 private:
  std::optional<ShadowRecord> last_;
  ShadowStats stats_;
};

// The decoded features of each region's output: the names the `<region>/shadow` topic carries.
std::vector<ShadowFeature> shadow_features(const VisualState& snn, const VisualState& teacher);
std::vector<ShadowFeature> shadow_features(const DistanceEstimate& snn,
                                           const DistanceEstimate& teacher);
std::vector<ShadowFeature> shadow_features(const std::vector<Eigen::Vector3d>& snn,
                                           const std::vector<Eigen::Vector3d>& teacher);
std::vector<ShadowFeature> shadow_features(const SummaryOut& snn, const SummaryOut& teacher);
std::vector<ShadowFeature> shadow_features(const control::PlannerOutput& snn,
                                           const control::PlannerOutput& teacher);
std::vector<ShadowFeature> shadow_features(const CerebellumOut& snn, const CerebellumOut& teacher);

/// Each region's shadowed form: `snn` answers, `teacher` is compared.
std::unique_ptr<PrimaryVisualCortex> shadowed(std::unique_ptr<PrimaryVisualCortex> snn,
                                              std::unique_ptr<PrimaryVisualCortex> teacher);
std::unique_ptr<HighVisualCortex> shadowed(std::unique_ptr<HighVisualCortex> snn,
                                           std::unique_ptr<HighVisualCortex> teacher);
std::unique_ptr<Predictor> shadowed(std::unique_ptr<Predictor> snn,
                                    std::unique_ptr<Predictor> teacher);
std::unique_ptr<PredictionSummariser> shadowed(std::unique_ptr<PredictionSummariser> snn,
                                               std::unique_ptr<PredictionSummariser> teacher);
std::unique_ptr<Planning> shadowed(std::unique_ptr<Planning> snn,
                                   std::unique_ptr<Planning> teacher);
std::unique_ptr<Cerebellum> shadowed(std::unique_ptr<Cerebellum> snn,
                                     std::unique_ptr<Cerebellum> teacher);

}  // namespace neuroservo::regions
