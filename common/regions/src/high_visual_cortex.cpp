#include "neuroservo/regions/high_visual_cortex.hpp"

#include "checks.hpp"

#include <neuroservo/geometry/features.hpp>

#include <stdexcept>

namespace neuroservo::regions {

HighVisualCortexTeacher::HighVisualCortexTeacher(const Calibration& calibration,
                                                 const Params& params)
    : cal_(calibration) {
  cal_.validate();
  set_params(params);
}

const io::Table<HighVisualCortexTeacher::Params>& HighVisualCortexTeacher::Params::table() {
  static const io::Table<Params> t{
      "HighVisualCortexTeacher::Params",
      {{&Params::direction, {"direction", Params::kDirectionValues,
                             "axis from the image angles: eq10 (the paper's) or exact"}}}};
  return t;
}

void HighVisualCortexTeacher::set_params(const Params& params) {
  Params::table().check(params);
  params.distance.validate();
  params_ = params;
}

DistanceEstimate HighVisualCortexTeacher::estimate(const task::StateX& x) const {
  DistanceEstimate out;
  if (!x.allFinite()) {
    out.reason = "state has missing features";
    return out;
  }
  const Eigen::Vector4d u_a = x.segment<4>(0), u_b = x.segment<4>(4);
  const Eigen::Vector2d al_a = x.segment<2>(8), al_b = x.segment<2>(10);
  auto axis = [&](const Eigen::Vector2d& al) -> Eigen::Vector3d {
    if (params_.direction == "exact") {
      try {
        return geometry::axis_direction_exact(cal_.J_u, al);
      } catch (const std::invalid_argument&) {
        // The angles do not determine the axis (see features.hpp): eq. 10 still gives one.
      }
    }
    return geometry::axis_direction(cal_.J_u, al);
  };
  try {
    out.a.p = Eigen::Vector3d::Zero();
    out.a.d = axis(al_a);
    out.a.radius = cal_.radius_um[0];
    out.a.length = cal_.length_um[0];
    out.b.p = geometry::relative_position(cal_.J_u, u_a, u_b);
    out.b.d = axis(al_b);
    out.b.radius = cal_.radius_um[1];
    out.b.length = cal_.length_um[1];
    geometry::DistanceOptions opt = params_.distance;
    opt.on_failure = geometry::OnFailure::flag;
    const geometry::DistanceResult r = geometry::shortest_distance(out.a, out.b, opt);
    if (!r.certified) {
      out.reason = "shortest distance not certified";
      return out;
    }
    out.s = r.s;
    out.sph = r.sph;
    out.overlap = r.overlap;
    out.valid = true;
  } catch (const std::exception& e) {
    out.reason = e.what();
  }
  return out;
}

}  // namespace neuroservo::regions
