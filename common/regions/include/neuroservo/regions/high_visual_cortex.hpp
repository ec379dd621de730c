#pragma once
/// @file high_visual_cortex.hpp
/// VH's teacher (SPEC §3): x_t + calibration → eq. 9 (relative position p_s) and eq. 10 (axis
/// directions) → the two cylinders (a's end face at the origin) → eq. 11, the certified shortest
/// distance of common/geometry → s_t, [r, θ, φ], overlap.
#include <Eigen/Core>
#include <string>
#include <vector>

#include <neuroservo/geometry/cylinder.hpp>
#include <neuroservo/geometry/distance.hpp>
#include <neuroservo/regions/calibration.hpp>

#include <neuroservo/regions/interfaces.hpp>

namespace neuroservo::regions {

/// VH's `teacher` backend.
class HighVisualCortexTeacher final : public HighVisualCortex {
 public:
  struct Params {
    /// The allowed values of direction (the check and the config reader).
    inline static const std::vector<std::string> kDirectionValues{"eq10", "exact"};
    /// Axis direction: "eq10" (the paper's J†c normalised; exact only when the axis is equally
    /// foreshortened in both views) or "exact" (geometry::axis_direction_exact, falling back to
    /// eq. 10 where the angles do not determine the axis).
    std::string direction = "exact";
    geometry::DistanceOptions distance;  ///< eq. 11 solver options (validated)
    /// direction declared once: set_params and vh's config file use it.
    static const io::Table<Params>& table();
  };
  /// Throws std::invalid_argument naming the bad parameter or calibration field.
  HighVisualCortexTeacher(const Calibration& calibration, const Params& params);
  void set_params(const Params& params);
  const Params& params() const { return params_; }

  /// x = [u_a; u_b; α_a; α_b]; non-finite entries give valid = false (never a throw: a missing
  /// feature is an ordinary event on a rig).
  DistanceEstimate estimate(const task::StateX& x) const;
  DistanceEstimate step(std::uint64_t, const task::StateX& x) override { return estimate(x); }

 private:
  Calibration cal_;
  Params params_;
};

}  // namespace neuroservo::regions
