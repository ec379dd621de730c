// Agreement with FCL 0.7 (GJK/libccd) on random finite pairs, in µm.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>

#include "fcl_peer.hpp"
#include "neuroservo/geometry/distance.hpp"
#include "random_pairs.hpp"

using namespace neuroservo::geometry;

TEST(GeometryFcl, AgreesWithFclOnRandomFinitePairs) {
  double worst = 0.0;
  int disagree = 0, overlaps = 0;
  for (const auto& [a, b] : geomtest::random_pairs(10000, 13, true)) {
    const auto r = shortest_distance(a, b);
    const auto f = geomtest::fcl_distance(geomtest::fcl_object(a), geomtest::fcl_object(b));
    if (f.collide != r.overlap) {
      ++disagree;
      continue;
    }
    overlaps += r.overlap;
    if (!r.overlap) worst = std::max(worst, std::abs(r.r() - f.distance));
  }
  std::cout << "FCL: worst |r - r_fcl| = " << worst << " µm over " << 10000 - overlaps
            << " separated pairs; overlap disagreements " << disagree << "\n";
  EXPECT_EQ(disagree, 0);
  EXPECT_LE(worst, 1e-2);
}


TEST(GeometryFcl, AgreesWithFclOnNearlyParallelFinitePairs) {
  double worst = 0.0;
  int disagree = 0;
  for (const auto& [a, b] : geomtest::nearly_parallel_pairs(2000, 16, true)) {
    const auto r = shortest_distance(a, b);
    const auto f = geomtest::fcl_distance(geomtest::fcl_object(a), geomtest::fcl_object(b));
    if (f.collide != r.overlap) {
      ++disagree;
      continue;
    }
    if (!r.overlap) worst = std::max(worst, std::abs(r.r() - f.distance));
  }
  std::cout << "FCL, nearly parallel: worst |r - r_fcl| = " << worst << " µm; overlap disagreements "
            << disagree << "/2000\n";
  EXPECT_EQ(disagree, 0);
  EXPECT_LE(worst, 1e-2);
}
