#pragma once
// Random cylinder pairs shared by the geometry tests and bench_geometry (deterministic seeds).
#include <Eigen/Core>

#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "neuroservo/geometry/cylinder.hpp"

namespace neuroservo::geometry::geomtest {

inline Eigen::Vector3d random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d v;
  do v = Eigen::Vector3d(n(rng), n(rng), n(rng));
  while (v.norm() < 1e-6);
  return v.normalized();
}

/// Positions in a ±`box` µm cube, radii 100–700 µm, lengths 200–6000 µm (or semi-infinite):
/// a mix of overlapping, near and far pairs in all relative orientations.
inline std::vector<std::pair<Cylinder, Cylinder>> random_pairs(std::size_t n, std::uint64_t seed,
                                                               bool finite, double box = 2500.0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> pos(-box, box), rad(100.0, 700.0), len(200.0, 6000.0);
  auto one = [&] {
    Cylinder c;
    c.p = Eigen::Vector3d(pos(rng), pos(rng), pos(rng));
    c.d = random_unit(rng);
    c.radius = rad(rng);
    c.length = finite ? len(rng) : std::numeric_limits<double>::infinity();
    return c;
  };
  std::vector<std::pair<Cylinder, Cylinder>> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    Cylinder a = one();
    Cylinder b = one();
    out.emplace_back(a, b);
  }
  return out;
}

}  // namespace neuroservo::geometry::geomtest

namespace neuroservo::geometry::geomtest {

/// Nearly parallel or anti-parallel pairs: b's axis is a's turned by 10^-U(1, 8) rad (half of
/// them reversed), b's end face within ±`box` of a's: the hard case for every method.
inline std::vector<std::pair<Cylinder, Cylinder>> nearly_parallel_pairs(std::size_t n,
                                                                        std::uint64_t seed,
                                                                        bool finite,
                                                                        double box = 2500.0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> pos(-box, box), rad(100.0, 700.0), len(200.0, 6000.0),
      expo(1.0, 8.0), coin(0.0, 1.0);
  std::vector<std::pair<Cylinder, Cylinder>> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    Cylinder a, b;
    a.p = Eigen::Vector3d(pos(rng), pos(rng), pos(rng));
    a.d = random_unit(rng);
    const Eigen::Vector3d perp = random_unit(rng).cross(a.d).normalized();
    const double angle = std::pow(10.0, -expo(rng));
    b.d = (std::cos(angle) * a.d + std::sin(angle) * perp).normalized();
    if (coin(rng) < 0.5) b.d = -b.d;
    b.p = a.p + Eigen::Vector3d(pos(rng), pos(rng), pos(rng));
    a.radius = rad(rng);
    b.radius = rad(rng);
    a.length = finite ? len(rng) : std::numeric_limits<double>::infinity();
    b.length = finite ? len(rng) : std::numeric_limits<double>::infinity();
    out.emplace_back(a, b);
  }
  return out;
}

}  // namespace neuroservo::geometry::geomtest
