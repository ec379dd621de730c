// Shortest distance between cylinders: known cases, degenerate cases, certificate, and agreement
// with the exact alternating-projection method and with FCL on random pairs.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <limits>
#include <numbers>

#include "neuroservo/geometry/distance.hpp"
#include "neuroservo/geometry/projection.hpp"
#include "random_pairs.hpp"

using namespace neuroservo::geometry;
using Eigen::Vector3d;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = std::numbers::pi;

Cylinder cyl(Vector3d p, Vector3d d, double R, double L = kInf) {
  Cylinder c;
  c.p = p;
  c.d = d.normalized();
  c.radius = R;
  c.length = L;
  return c;
}

// Checks an answer against everything that must hold for any pair.
void expect_consistent(const Cylinder& a, const Cylinder& b, const DistanceResult& r) {
  EXPECT_TRUE(r.certified);
  EXPECT_LE(r.gap, 1e-3);
  EXPECT_GE(r.gap, 0.0);
  // On the sets to rounding: a few ulps of the coordinates (far points, e.g. 1e10 µm, have
  // ulps of 2e-6 µm).
  EXPECT_LE(distance_to(a, r.pa), 1e-6 + 1e-14 * r.pa.norm());
  EXPECT_LE(distance_to(b, r.pb), 1e-6 + 1e-14 * r.pb.norm());
  if (r.overlap) {
    EXPECT_EQ(r.r(), 0.0);
    EXPECT_EQ(r.s, Vector3d::Zero());
  } else {
    EXPECT_NEAR((r.pb - r.pa - r.s).norm(), 0.0, 1e-9);
    EXPECT_NEAR(r.s.norm(), r.r(), 1e-9 * (1.0 + r.r()));
    EXPECT_GT(r.r(), 0.0);
  }
}

}  // namespace

TEST(GeometryDistance, OptionsAreValidatedWithTheParameterName) {
  const Cylinder a, b = cyl({0, 2000, 0}, {0, 1, 0}, 492.5);
  auto msg = [&](DistanceOptions o) {
    try {
      shortest_distance(a, b, o);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  DistanceOptions o;
  o.gap_tolerance = 0.0;
  EXPECT_NE(msg(o).find("gap_tolerance"), std::string::npos);
  o = {};
  o.overlap_tolerance = -1.0;
  EXPECT_NE(msg(o).find("overlap_tolerance"), std::string::npos);
  o = {};
  o.max_iterations = 0;
  EXPECT_NE(msg(o).find("max_iterations"), std::string::npos);
  o = {};
  o.fallback_iterations = 0;
  EXPECT_NE(msg(o).find("fallback_iterations"), std::string::npos);
}

TEST(GeometryDistance, CylindersAreValidatedWithTheParameterName) {
  const Cylinder good;
  auto msg = [&](Cylinder a, Cylinder b) {
    try {
      shortest_distance(a, b);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  Cylinder bad = good;
  bad.d = Vector3d(1, 1, 0);
  EXPECT_NE(msg(bad, good).find("a.d"), std::string::npos);
  bad.d = Vector3d::Zero();
  EXPECT_NE(msg(good, bad).find("b.d"), std::string::npos);
  bad = good;
  bad.radius = 0.0;
  EXPECT_NE(msg(good, bad).find("b.radius"), std::string::npos);
  bad = good;
  bad.length = -1.0;
  EXPECT_NE(msg(bad, good).find("a.length"), std::string::npos);
  bad = good;
  bad.p.x() = std::nan("");
  EXPECT_NE(msg(bad, good).find("a.p"), std::string::npos);
}

TEST(GeometryDistance, SpecExamplePerpendicularTipToSide) {
  // a along +x from the origin, b's end face 2000 µm up the y axis, pointing away (+y).
  const Cylinder a = cyl({0, 0, 0}, {1, 0, 0}, 492.5);
  const Cylinder b = cyl({0, 2000, 0}, {0, 1, 0}, 492.5, 5000);
  const auto r = shortest_distance(a, b);
  expect_consistent(a, b, r);
  EXPECT_NEAR(r.r(), 2000 - 492.5, 1e-6);
  EXPECT_NEAR(r.sph.theta, kPi / 2, 1e-6);
  EXPECT_NEAR(r.sph.phi, kPi / 2, 1e-6);
  EXPECT_FALSE(r.overlap);
  EXPECT_GT(r.s.y(), 0.0);  // s points from a to b
}

TEST(GeometryDistance, ParallelAndAntiParallelSides) {
  const Cylinder a = cyl({0, 0, 0}, {1, 0, 0}, 100, 1000);
  for (const Cylinder& b : {cyl({500, 300, 0}, {1, 0, 0}, 100, 1000),
                            cyl({1500, 300, 0}, {-1, 0, 0}, 100, 1000),
                            cyl({500, 300, 0}, {1, 0, 0}, 100)}) {
    const auto r = shortest_distance(a, b);
    expect_consistent(a, b, r);
    EXPECT_NEAR(r.r(), 100.0, 1e-6);
    EXPECT_NEAR(r.s.normalized().dot(Vector3d::UnitY()), 1.0, 1e-9);
    EXPECT_GE(r.pa.x(), 500 - 1e-6);  // inside the common axial range
    EXPECT_LE(r.pa.x(), 1000 + 1e-6);
  }
}

TEST(GeometryDistance, TipToTip) {
  // Coaxial, faces towards each other (semi-infinite, anti-parallel): r = 1000 along −x.
  const Cylinder a = cyl({0, 0, 0}, {1, 0, 0}, 492.5);
  const Cylinder b = cyl({-1000, 0, 0}, {-1, 0, 0}, 300);
  auto r = shortest_distance(a, b);
  expect_consistent(a, b, r);
  EXPECT_NEAR(r.r(), 1000.0, 1e-6);
  EXPECT_NEAR(r.sph.theta, kPi, 1e-9);  // −π is reported as π
  EXPECT_NEAR(r.sph.phi, kPi / 2, 1e-9);
  // Coaxial, same direction: a's back face to b's front face.
  const Cylinder c = cyl({0, 0, 0}, {0, 0, 1}, 100, 1000);
  const Cylinder d = cyl({0, 50, 1500}, {0, 0, 1}, 100, 1000);
  r = shortest_distance(c, d);
  expect_consistent(c, d, r);
  EXPECT_NEAR(r.r(), 500.0, 1e-6);
  EXPECT_NEAR(r.sph.phi, 0.0, 1e-9);
}

TEST(GeometryDistance, TipToSideAndRimToRim) {
  const Cylinder a = cyl({0, 0, 0}, {1, 0, 0}, 100);
  const Cylinder b = cyl({500, 0, 300}, {0, 0, 1}, 100);  // b's face 200 µm above a's side
  auto r = shortest_distance(a, b);
  expect_consistent(a, b, r);
  EXPECT_NEAR(r.r(), 200.0, 1e-6);
  EXPECT_NEAR(r.sph.phi, 0.0, 1e-6);
  // Rim to rim: a ends at x = 1000 (rim radius 100); b starts at x = 1100 offset 300 in y.
  const Cylinder c = cyl({0, 0, 0}, {1, 0, 0}, 100, 1000);
  const Cylinder d = cyl({1100, 300, 0}, {1, 0, 0}, 100, 1000);
  r = shortest_distance(c, d);
  expect_consistent(c, d, r);
  EXPECT_NEAR(r.r(), std::sqrt(2.0) * 100.0, 1e-6);
  EXPECT_NEAR((r.pa - Vector3d(1000, 100, 0)).norm(), 0.0, 1e-5);
  EXPECT_NEAR((r.pb - Vector3d(1100, 200, 0)).norm(), 0.0, 1e-5);
}

TEST(GeometryDistance, TouchingAndOverlappingGiveZeroAndTheFlag) {
  const Cylinder a = cyl({0, 0, 0}, {1, 0, 0}, 100, 1000);
  for (const Cylinder& b : {cyl({500, 200, 0}, {1, 0, 0}, 100, 1000),   // sides touch
                            cyl({1000, 0, 0}, {1, 0, 0}, 100, 1000),    // faces touch
                            cyl({500, -300, 0}, {0, 1, 0}, 100, 1000),  // crossing through
                            cyl({200, 0, 0}, {1, 0, 0}, 50, 100),       // b inside a
                            a}) {
    const auto r = shortest_distance(a, b);
    expect_consistent(a, b, r);
    EXPECT_TRUE(r.overlap);
    EXPECT_EQ(r.r(), 0.0);
  }
  // Just apart: not an overlap.
  const auto r = shortest_distance(a, cyl({500, 200.001, 0}, {1, 0, 0}, 100, 1000));
  EXPECT_FALSE(r.overlap);
  EXPECT_NEAR(r.r(), 0.001, 1e-6);
}

TEST(GeometryDistance, NearlyParallelSemiInfiniteFarAway) {
  // b's axis runs at height 1200 and drifts towards a's axis by 1e-4 per µm: the closest points
  // are 2e7 µm (20 m) down the axes; the distance is the axes' distance minus both radii.
  const Cylinder a = cyl({0, 0, 0}, {1, 0, 0}, 492.5);
  const Cylinder b = cyl({0, 2000, 1200}, {1, -1e-4, 0}, 492.5);
  const auto r = shortest_distance(a, b);
  expect_consistent(a, b, r);
  EXPECT_NEAR(r.r(), 1200.0 - 985.0, 1e-6);
  EXPECT_NEAR(r.pa.x(), 2e7, 1.0);
  EXPECT_NEAR(r.sph.phi, 0.0, 1e-6);
  // Same, but the axes meet far away: overlap.
  const Cylinder c = cyl({0, 2000, 0}, {1, -1e-4, 0}, 492.5);
  const auto q = shortest_distance(a, c);
  expect_consistent(a, c, q);
  EXPECT_TRUE(q.overlap);
  // Finite bodies do not reach there: they are 2000 − 985 µm apart at their end faces.
  const auto f = shortest_distance(cyl({0, 0, 0}, {1, 0, 0}, 492.5, 5000),
                                   cyl({0, 2000, 0}, {1, -1e-4, 0}, 492.5, 5000));
  EXPECT_FALSE(f.overlap);
  EXPECT_NEAR(f.r(), 2000.0 - 0.5 - 985.0, 1.0);
}

TEST(GeometryDistance, ProjectionIsClosedFormAndIdempotent) {
  const Cylinder c = cyl({0, 0, 0}, {0, 0, 1}, 100, 1000);
  EXPECT_EQ(project(c, Vector3d(10, 20, 500)), Vector3d(10, 20, 500));  // inside
  EXPECT_NEAR((project(c, Vector3d(300, 0, 500)) - Vector3d(100, 0, 500)).norm(), 0, 1e-12);
  EXPECT_NEAR((project(c, Vector3d(0, 300, -50)) - Vector3d(0, 100, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR((project(c, Vector3d(30, 0, 2000)) - Vector3d(30, 0, 1000)).norm(), 0, 1e-12);
  EXPECT_NEAR(distance_to(c, Vector3d(400, 0, 1400)), 500.0, 1e-9);
}

TEST(GeometryDistance, SupportFunctionLowerBoundNeverExceedsTheDistance) {
  const auto pairs = geomtest::random_pairs(200, 7, true);
  std::mt19937_64 rng(3);
  for (const auto& [a, b] : pairs) {
    const auto r = shortest_distance(a, b);
    for (int k = 0; k < 20; ++k)
      EXPECT_LE(support_lower_bound(a, b, geomtest::random_unit(rng)), r.r() + 1e-9);
  }
  // Semi-infinite: directions along the axis make the support infinite, the bound −∞.
  const Cylinder s = cyl({0, 0, 0}, {1, 0, 0}, 100);
  EXPECT_EQ(support(s, Vector3d::UnitX()), kInf);
  EXPECT_NEAR(support(s, -Vector3d::UnitX()), 0.0, 1e-12);
}

namespace {

struct Agreement {
  double worst = 0.0;
  double worst_gap = 0.0;
  int overlaps = 0;
  int disagree_overlap = 0;
};

Agreement compare_with_projections(bool finite, std::uint64_t seed, std::size_t n) {
  Agreement out;
  for (const auto& [a, b] : geomtest::random_pairs(n, seed, finite)) {
    const auto r = shortest_distance(a, b);
    const auto x = alternating_projections(a, b);
    EXPECT_TRUE(r.certified);
    EXPECT_LE(r.gap, 1e-3);
    out.worst_gap = std::max(out.worst_gap, r.gap);
    if (!x.certified) {
      ADD_FAILURE() << "projections did not certify (gap " << x.gap << ")";
      continue;
    }
    if (r.overlap != x.overlap) ++out.disagree_overlap;
    out.overlaps += r.overlap;
    out.worst = std::max(out.worst, std::abs(r.r() - x.r()));
  }
  return out;
}

}  // namespace

TEST(GeometryDistance, AgreesWithAlternatingProjectionsOnRandomFinitePairs) {
  const Agreement g = compare_with_projections(true, 11, 10000);
  std::cout << "finite: worst |r - r_projections| = " << g.worst << " µm, worst gap = " << g.worst_gap
            << " µm, overlaps " << g.overlaps << "/10000\n";
  EXPECT_LE(g.worst, 1e-3);
  EXPECT_EQ(g.disagree_overlap, 0);
}

TEST(GeometryDistance, AgreesWithAlternatingProjectionsOnRandomSemiInfinitePairs) {
  const Agreement g = compare_with_projections(false, 12, 10000);
  std::cout << "semi-infinite: worst |r - r_projections| = " << g.worst << " µm, worst gap = "
            << g.worst_gap << " µm, overlaps " << g.overlaps << "/10000\n";
  EXPECT_LE(g.worst, 1e-3);
  EXPECT_EQ(g.disagree_overlap, 0);
}

TEST(GeometryDistance, PathCountersCountEveryCall) {
  reset_path_counters();
  for (const auto& [a, b] : geomtest::random_pairs(10000, 14, true)) shortest_distance(a, b);
  const PathCounters c = path_counters();
  std::cout << "paths over 10000 finite pairs: first_solve " << c.first_solve << ", resolve "
            << c.resolve << ", fallback " << c.fallback << ", uncertified " << c.uncertified << "\n";
  EXPECT_EQ(c.total(), 10000u);
  EXPECT_EQ(c.uncertified, 0u);
}

TEST(GeometryDistance, UncertifiedAnswerIsFlaggedOrThrown) {
  // One iteration per Ceres solve and one projection sweep cannot certify 1e-12 µm for curved
  // contacts (rims), where no step is exact; those must come back flagged or thrown.
  DistanceOptions o;
  o.gap_tolerance = 1e-12;
  o.max_iterations = 1;
  o.fallback_iterations = 1;
  int thrown = 0;
  for (const auto& [a, b] : geomtest::random_pairs(300, 5, true)) {
    reset_path_counters();
    o.on_failure = OnFailure::raise;
    try {
      shortest_distance(a, b, o);
      continue;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("certificate"), std::string::npos);
    }
    ++thrown;
    o.on_failure = OnFailure::flag;
    const auto r = shortest_distance(a, b, o);
    EXPECT_FALSE(r.certified);
    EXPECT_GT(r.gap, o.gap_tolerance);
    EXPECT_EQ(r.path, Path::uncertified);
    EXPECT_EQ(path_counters().uncertified, 2u);
  }
  EXPECT_GT(thrown, 0);
}

TEST(GeometryDistance, NearlyParallelFinitePairsAreCertified) {
  // Axes 1e-1 … 1e-8 rad from (anti-)parallel: the axial position of the closest points is
  // ill-conditioned and alternating projections crawl; every answer must still be certified.
  int compared = 0;
  double worst = 0.0;
  for (const auto& [a, b] : geomtest::nearly_parallel_pairs(1000, 6, true)) {
    const auto r = shortest_distance(a, b);
    expect_consistent(a, b, r);
    const auto x = alternating_projections(a, b, 20000);
    if (!x.certified) continue;
    ++compared;
    EXPECT_EQ(r.overlap, x.overlap);
    worst = std::max(worst, std::abs(r.r() - x.r()));
  }
  std::cout << "nearly parallel finite: worst |r - r_projections| = " << worst << " µm over "
            << compared << "/1000 pairs the projections certified\n";
  EXPECT_LE(worst, 1e-3);
  EXPECT_GT(compared, 500);
}

TEST(GeometryDistance, NearlyParallelSemiInfiniteAreCertifiedOrFlagged) {
  // Closest points can lie 1e8–1e11 µm away, where doubles cannot place them well enough to
  // certify 1e-3 µm: such answers must come back flagged, never certified and wrong.
  DistanceOptions o;
  o.on_failure = OnFailure::flag;
  o.fallback_iterations = 20000;
  int flagged = 0, compared = 0;
  double worst = 0.0;
  for (const auto& [a, b] : geomtest::nearly_parallel_pairs(500, 5, false)) {
    const auto r = shortest_distance(a, b, o);
    if (!r.certified) {
      ++flagged;
      EXPECT_EQ(r.path, Path::uncertified);
      EXPECT_GT(r.gap, o.gap_tolerance);
      continue;
    }
    expect_consistent(a, b, r);
    const auto x = alternating_projections(a, b, 20000);
    if (!x.certified) continue;
    ++compared;
    worst = std::max(worst, std::abs(r.r() - x.r()));
  }
  std::cout << "nearly parallel semi-infinite: flagged " << flagged << "/500, worst |r - r_projections| = "
            << worst << " µm over " << compared << " pairs both certified\n";
  EXPECT_LE(worst, 1e-3);
  EXPECT_LE(flagged, 5);
}
