#pragma once
/// @file distance.hpp
/// Shortest distance between two solid cylinders (SPEC §3, eq. 11), solved with Ceres and
/// certified by the support-function lower bound.
///
/// Formulation (why it is right every time): for closed convex sets A, B and any point x,
/// d_A(x) + d_B(x) ≥ dist(A, B), so f(x) = ½(d_A(x)² + d_B(x)²) ≥ dist²/4 with equality exactly at
/// midpoints of closest pairs. f is convex and C¹ on all of R³ (∇f = 2x − P_A(x) − P_B(x), with
/// the closed-form projections P), so there are no bounds, no spurious local minima and no kinks
/// in the residual. Ceres solves the zero-residual equation ∇f(x) = 0 with Levenberg–Marquardt
/// (3 unknowns, 3 residuals, autodiff through the projections: its Jacobian is the exact
/// generalised Hessian 2I − DP_A − DP_B, so Newton converges fast even when the closest points
/// are far away). Closest points are P_A(x*), P_B(x*). Every answer is then certified:
/// r − max(0, −(h_a(n) + h_b(−n))) ≤ gap_tolerance with n = s/|s|.
#include <Eigen/Core>

#include <cstdint>

#include "neuroservo/geometry/cylinder.hpp"

namespace neuroservo::geometry {

/// Which way an answer was obtained.
enum class Path {
  first_solve,  ///< Ceres from the midpoint of the axes' closest points; certified
  resolve,      ///< Ceres again from other starts (projections, centres); certified
  fallback,     ///< long alternating projections; certified
  uncertified,  ///< nothing passed the certificate (returned only with OnFailure::flag)
  projections,  ///< result of alternating_projections() itself
};

const char* to_string(Path p);

/// Which Ceres solver runs the first Newton solve: ceres::TinySolver (fast, no Problem to build)
/// or ceres::Problem + ceres::Solve with a certificate callback that stops as soon as the
/// iterate is certified. Re-solves always use ceres::Problem.
enum class CeresSolver { tiny_solver, problem };

/// What shortest_distance does when no method passes the certificate.
enum class OnFailure { raise, flag };

struct DistanceOptions {
  double gap_tolerance = 1e-3;      ///< µm; certificate bound on r − lower bound (> 0)
  double overlap_tolerance = 1e-6;  ///< µm; closest points closer than this count as contact
  int max_iterations = 100;         ///< Ceres iterations per solve (≥ 1)
  int fallback_iterations = 200000;  ///< alternating-projection sweeps in the fallback (≥ 1)
  OnFailure on_failure = OnFailure::raise;
  CeresSolver solver = CeresSolver::tiny_solver;
  /// Throws std::invalid_argument naming the field and its allowed range.
  void validate() const;
};

struct DistanceResult {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();   ///< p_b* − p_a* [µm]; zero on overlap
  Eigen::Vector3d pa = Eigen::Vector3d::Zero();  ///< closest point on a (common point on overlap)
  Eigen::Vector3d pb = Eigen::Vector3d::Zero();  ///< closest point on b (= pa on overlap)
  Spherical sph;                                  ///< [r, θ, φ] of s
  bool overlap = false;  ///< a common point (within overlap_tolerance) was found; r = 0
  /// Certified width of the interval holding the true distance: r − max(0, lower bound) when
  /// separated; on overlap, |P_A(x) − P_B(x)| at the witness x (true r ∈ [0, gap]).
  double gap = 0.0;
  bool certified = false;  ///< gap ≤ gap_tolerance
  Path path = Path::first_solve;
  int iterations = 0;      ///< Ceres iterations (summed over solves) or projection sweeps
  double r() const { return sph.r; }
};

/// Shortest distance between two solid cylinders (finite or semi-infinite). Validates both
/// (std::invalid_argument naming "a.*"/"b.*"). Thread-safe: one ceres::Problem per call.
/// Throws std::runtime_error if no answer is certified and options.on_failure == raise.
DistanceResult shortest_distance(const Cylinder& a, const Cylinder& b,
                                 const DistanceOptions& options = {});

/// Exact independent method (test oracle): alternating projections a ← P_A(P_B(a)), which for
/// two closed convex sets converges to a closest pair (Cheney–Goldstein 1959), started from the
/// axes' closest points and stopped once the certificate gap ≤ target_gap or after
/// max_sweeps. Dykstra's variant is not needed: it finds the projection onto an intersection,
/// not the distance. Slow (linear rate) when the sets are nearly parallel or nearly touching;
/// check `certified`. Result path = Path::projections.
DistanceResult alternating_projections(const Cylinder& a, const Cylinder& b,
                                       int max_sweeps = 1000000, double target_gap = 1e-6,
                                       double overlap_tolerance = 1e-6);

/// Certificate lower bound −(h_a(n) + h_b(−n)) for a unit n (may be −∞ or negative).
double support_lower_bound(const Cylinder& a, const Cylinder& b, const Eigen::Vector3d& n);

/// Best certificate lower bound for a candidate s: the bound at n = s/|s| and, when a cylinder is
/// semi-infinite, at n projected into the cone where both supports are finite (s/|s| of a side
/// contact falls outside it by rounding). Any unit n gives a valid bound, so this only tightens
/// it. Returns max(0, bound).
double certified_lower_bound(const Cylinder& a, const Cylinder& b, const Eigen::Vector3d& s);

/// How often each path was taken by shortest_distance since start or the last reset
/// (process-wide, thread-safe).
struct PathCounters {
  std::uint64_t first_solve = 0;
  std::uint64_t resolve = 0;
  std::uint64_t fallback = 0;
  std::uint64_t uncertified = 0;
  std::uint64_t total() const { return first_solve + resolve + fallback + uncertified; }
};
PathCounters path_counters();
void reset_path_counters();

}  // namespace neuroservo::geometry
