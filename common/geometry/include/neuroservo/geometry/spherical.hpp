#pragma once
/// @file spherical.hpp
/// Spherical form of the distance vector (SPEC §1) and its direction d_s (eq. 12).
#include <Eigen/Core>

#include "neuroservo/geometry/cylinder.hpp"

namespace neuroservo::geometry {

/// Cartesian -> spherical: r = |s|, θ = atan2(y, x) in (−π, π] (−π is mapped to π),
/// φ = atan2(|(x, y)|, z) in [0, π] (atan2 rather than acos: accurate near the poles).
/// The zero vector gives {0, 0, 0}. Throws std::invalid_argument if s is not finite.
Spherical to_spherical(const Eigen::Vector3d& s);

/// Spherical -> Cartesian, r · d_s(θ, φ). Throws std::invalid_argument naming the parameter if
/// r < 0, θ ∉ (−π, π] or φ ∉ [0, π] (or any is not finite).
Eigen::Vector3d to_cartesian(const Spherical& sph);

/// Eq. 12: d_s = [sin φ cos θ, sin φ sin θ, cos φ]. Same range checks as to_cartesian.
Eigen::Vector3d direction(double theta, double phi);

}  // namespace neuroservo::geometry
