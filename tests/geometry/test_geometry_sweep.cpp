// Large sweep (label slow): 100 000 random pairs per family against the projection oracle and
// FCL, with the path counters. Run by hand: ctest -L slow -R GeometrySweep --output-on-failure.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>

#include "fcl_peer.hpp"
#include "neuroservo/geometry/distance.hpp"
#include "random_pairs.hpp"

using namespace neuroservo::geometry;

namespace {

void sweep(const char* name, const std::vector<std::pair<Cylinder, Cylinder>>& pairs, bool with_fcl) {
  reset_path_counters();
  DistanceOptions o;
  o.on_failure = OnFailure::flag;
  double worst_ap = 0.0, worst_fcl = 0.0, worst_gap = 0.0;
  int ap_uncertified = 0, fcl_overlap_disagree = 0, ap_overlap_disagree = 0, uncertified = 0;
  for (const auto& [a, b] : pairs) {
    const auto r = shortest_distance(a, b, o);
    if (!r.certified) {
      ++uncertified;
      continue;
    }
    worst_gap = std::max(worst_gap, r.gap);
    const auto x = alternating_projections(a, b, 200000);
    if (!x.certified) {
      ++ap_uncertified;
    } else {
      ap_overlap_disagree += x.overlap != r.overlap;
      worst_ap = std::max(worst_ap, std::abs(x.r() - r.r()));
    }
    if (with_fcl) {
      const auto f = geomtest::fcl_distance(geomtest::fcl_object(a), geomtest::fcl_object(b));
      if (f.collide != r.overlap) ++fcl_overlap_disagree;
      else if (!f.collide) worst_fcl = std::max(worst_fcl, std::abs(f.distance - r.r()));
    }
  }
  const PathCounters c = path_counters();
  std::cout << name << " (" << pairs.size() << "): paths first_solve " << c.first_solve << ", resolve "
            << c.resolve << ", fallback " << c.fallback << ", uncertified " << c.uncertified
            << "; worst gap " << worst_gap << " µm; vs projections worst " << worst_ap << " µm ("
            << ap_uncertified << " not certified by them, " << ap_overlap_disagree
            << " overlap disagreements)";
  if (with_fcl) std::cout << "; vs FCL worst " << worst_fcl << " µm, " << fcl_overlap_disagree << " overlap disagreements";
  std::cout << "\n";
  EXPECT_LE(worst_ap, 1e-3);
  EXPECT_EQ(ap_overlap_disagree, 0);
  if (with_fcl) {
    EXPECT_LE(worst_fcl, 1e-2);
    EXPECT_EQ(fcl_overlap_disagree, 0);
  }
}

}  // namespace

TEST(GeometrySweep, RandomFinite) { sweep("random finite", geomtest::random_pairs(100000, 1001, true), true); }
TEST(GeometrySweep, RandomSemiInfinite) {
  sweep("random semi-infinite", geomtest::random_pairs(100000, 1002, false), false);
}
TEST(GeometrySweep, NearlyParallelFinite) {
  sweep("nearly parallel finite", geomtest::nearly_parallel_pairs(20000, 1003, true), true);
}
TEST(GeometrySweep, NearlyParallelSemiInfinite) {
  sweep("nearly parallel semi-infinite", geomtest::nearly_parallel_pairs(20000, 1004, false), false);
}
