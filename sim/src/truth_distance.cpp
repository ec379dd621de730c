#include "neuroservo/sim/truth_distance.hpp"

#include <neuroservo/geometry/distance.hpp>

namespace neuroservo::sim {

ClosestDistanceFn certified_closest_distance() {
  return [](const geometry::Cylinder& a,
            const geometry::Cylinder& b) -> std::optional<ClosestDistance> {
    geometry::DistanceOptions opt;
    opt.on_failure = geometry::OnFailure::flag;
    const auto r = geometry::shortest_distance(a, b, opt);
    if (!r.certified) return std::nullopt;
    ClosestDistance c;
    c.s = r.s;
    c.pa = r.pa;
    c.pb = r.pb;
    c.r = r.r();
    c.overlap = r.overlap;
    return c;
  };
}

}  // namespace neuroservo::sim
