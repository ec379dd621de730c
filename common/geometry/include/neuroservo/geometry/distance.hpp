#pragma once
/// @file distance.hpp
/// Shortest distance between two solid cylinders (SPEC §3, eq. 11), solved with Ceres and
/// certified by the support-function lower bound.
///
/// Formulation (why it is right every time): for closed convex sets A, B and any point x,
/// d_A(x) + d_B(x) ≥ dist(A, B), so f(x) = ½(d_A(x)² + d_B(x)²) ≥ dist²/4 with equality exactly at
/// midpoints of closest pairs. f is convex and C¹ on all of R³ (∇f = 2x − P_A(x) − P_B(x), with
/// the closed-form projections P), so there are no bounds, no local minima that are not global
/// and no kink in ∇f. Ceres solves the zero-residual equation ∇f(x) = 0 with Levenberg–Marquardt
/// started as plain Newton (3 unknowns, 3 residuals, autodiff through the projections: the
/// Jacobian is the generalised Hessian 2I − DP_A − DP_B). Closest points are P_A(x*), P_B(x*).
///
/// Every answer is certified: gap = r − max(0, −(h_a(n) + h_b(−n))) ≤ gap_tolerance, with n = s/|s|
/// and a few other valid n (axial parts removed, the axes' common normal, n moved into the cone
/// where a semi-infinite support is finite). Paths, each counted (path_counters()):
///  1. first_solve: Newton from the midpoint of the axes' closest points (ceres::TinySolver, or
///     ceres::Problem with a callback that stops once certified).
///  2. resolve: (a) the closed-form side-to-side candidate (feet of the axes' common normal);
///     (b) Newton (ceres::Problem) from other starts: 64 sweeps of alternating projections, the
///     centres, each end face; (c) the least-squares formulation [x − P_A; x − P_B] (descends on
///     f itself, so it passes the kinks of |∇f|² where Newton's LM can stall), polished by Newton.
///  3. fallback: long alternating projections.
///  4. uncertified: thrown (OnFailure::raise, default) or returned flagged (OnFailure::flag).
/// Overlap: |P_A(x) − P_B(x)| ≤ overlap_tolerance at the solution; the midpoint is then a common
/// point of both (to that tolerance), r = 0, and touching counts as overlap.
///
/// Known limit (measured, see tests/geometry): semi-infinite pairs within ~1e-7 rad of parallel
/// whose closest points lie 1e8–1e11 µm away can stay uncertified (1 in 20 000 of the
/// nearly-parallel test family): doubles cannot place such points well enough. Use the physical
/// length (SPEC §1).
#include <Eigen/Core>

#include <cstdint>

#include "neuroservo/geometry/cylinder.hpp"

namespace neuroservo::geometry {

/// Which way an answer was obtained.
enum class Path {
  first_solve,  ///< Newton (Ceres) from the midpoint of the axes' closest points; certified
  resolve,      ///< closed-form side-to-side, other starts, or least squares; certified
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

/// Exact independent method (test oracle), hand-written (no library in the stack provides it):
/// alternating projections a ← P_A(P_B(a)), which for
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
