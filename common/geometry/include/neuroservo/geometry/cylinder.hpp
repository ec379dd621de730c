#pragma once
/// @file cylinder.hpp
/// The object model of SPEC.md §1: a solid cylinder that starts at its end-surface centre `p` and
/// extends a length `L` along the unit axis `d` (from the end face into the body, towards its
/// holder). Units: µm.
#include <Eigen/Core>
#include <limits>

namespace neuroservo::geometry {

struct Cylinder {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();   ///< end-surface centre [µm]
  Eigen::Vector3d d = Eigen::Vector3d::UnitX();  ///< unit axis, end face -> body
  double radius = 492.5;                         ///< R [µm] (paper: diameter 985 µm)
  double length = std::numeric_limits<double>::infinity();  ///< L [µm]; infinity = semi-infinite
};

/// Spherical form of a Cartesian vector s (SPEC §1): r = |s|, θ azimuth in the xy plane from +x in
/// (−π, π], φ polar angle from +z in [0, π].
struct Spherical {
  double r = 0.0;
  double theta = 0.0;
  double phi = 0.0;
};

}  // namespace neuroservo::geometry
