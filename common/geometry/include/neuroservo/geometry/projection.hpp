#pragma once
/// @file projection.hpp
/// Closed-form Euclidean projection onto a solid cylinder, its support function, and input
/// validation. A solid cylinder is the orthogonal product [0, L] (axial) × disk(R) (cross-
/// section), so its projection is the product of the two projections: clamp the axial
/// coordinate to [0, L] and the radial vector to length R. Hand-written (a few lines of closed
/// form): FCL and Eigen offer no point-to-solid-cylinder projection or support function.
#include <Eigen/Core>

#include <string>

#include "neuroservo/geometry/cylinder.hpp"

namespace neuroservo::geometry {

/// Throws std::invalid_argument naming `name` + field unless p is finite, |d| = 1 within 1e-9,
/// radius is finite and > 0, and length is > 0 (finite or +infinity).
void validate(const Cylinder& c, const std::string& name = "cylinder");

/// Closest point of the solid cylinder to x (x itself if x is inside).
Eigen::Vector3d project(const Cylinder& c, const Eigen::Vector3d& x);

/// Euclidean distance from x to the solid cylinder (0 inside).
double distance_to(const Cylinder& c, const Eigen::Vector3d& x);

/// Rounding allowance of the semi-infinite support: n·d ≤ this counts as n·d ≤ 0. A computed
/// dot product carries ~1e-16 of rounding, so without it no n exactly on the cone boundary
/// (where side contacts put the optimal n) could be used.
inline constexpr double kSupportDotRounding = 1e-15;

/// Support function h(n) = max_{x ∈ C} n·x = n·p + R|n − (n·d)d| + L·max(n·d, 0) (SPEC §3);
/// +infinity for a semi-infinite cylinder when n·d > kSupportDotRounding.
double support(const Cylinder& c, const Eigen::Vector3d& n);

/// Closest points of the two axes (segments [0, L], rays for L = ∞), as axial parameters
/// (t_a, t_b). Parallel axes give one of the closest pairs.
Eigen::Vector2d axis_closest_parameters(const Cylinder& a, const Cylinder& b);

}  // namespace neuroservo::geometry
