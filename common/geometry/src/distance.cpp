#include "neuroservo/geometry/distance.hpp"

#include <ceres/ceres.h>
#include <ceres/tiny_solver.h>
#include <ceres/tiny_solver_autodiff_function.h>

#include <Eigen/Householder>
#include <Eigen/QR>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "neuroservo/geometry/projection.hpp"
#include "neuroservo/geometry/spherical.hpp"
#include "projection_impl.hpp"

namespace neuroservo::geometry {
namespace {

std::array<std::atomic<std::uint64_t>, 4> g_counters{};

void count(Path p) {
  if (static_cast<int>(p) < 4) g_counters[static_cast<int>(p)].fetch_add(1, std::memory_order_relaxed);
}

/// Residual ∇f(x) = 2x − P_A(x) − P_B(x) of f = ½(d_A² + d_B²); zero exactly at midpoints of
/// closest pairs (or at common points).
struct GradientResidual {
  const Cylinder* a;
  const Cylinder* b;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    const Eigen::Matrix<T, 3, 1> X(x[0], x[1], x[2]);
    const Eigen::Matrix<T, 3, 1> g = T(2.0) * X - detail::project<T>(*a, X) - detail::project<T>(*b, X);
    r[0] = g[0];
    r[1] = g[1];
    r[2] = g[2];
    return true;
  }
};

/// Residuals [x − P_A(x); x − P_B(x)]: the cost is f itself, so Levenberg–Marquardt descends on
/// a convex C¹ function whose only stationary points are the minimisers (Jᵀr = ∇f because
/// DP·(x − P(x)) = 0). Globally reliable but only linearly convergent (Gauss–Newton misses the
/// curvature term); used to re-solve what the Newton formulation left uncertified.
struct DistanceResiduals {
  const Cylinder* a;
  const Cylinder* b;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    const Eigen::Matrix<T, 3, 1> X(x[0], x[1], x[2]);
    const Eigen::Matrix<T, 3, 1> ga = X - detail::project<T>(*a, X);
    const Eigen::Matrix<T, 3, 1> gb = X - detail::project<T>(*b, X);
    for (int i = 0; i < 3; ++i) {
      r[i] = ga[i];
      r[3 + i] = gb[i];
    }
    return true;
  }
};

enum class Formulation { newton, least_squares };

/// Closest pair and certificate from candidate points on a and b.
DistanceResult evaluate_pair(const Cylinder& a, const Cylinder& b, const Eigen::Vector3d& pa,
                             const Eigen::Vector3d& pb, double gap_tolerance,
                             double overlap_tolerance) {
  DistanceResult res;
  const Eigen::Vector3d s = pb - pa;
  const double r = s.norm();
  if (r <= overlap_tolerance) {
    // Witness: the midpoint lies within r/2 of both sets; the true distance is in [0, r].
    res.overlap = true;
    res.pa = res.pb = 0.5 * (pa + pb);
    res.gap = r;
  } else {
    res.s = s;
    res.pa = pa;
    res.pb = pb;
    res.sph = to_spherical(s);
    res.gap = std::max(0.0, r - certified_lower_bound(a, b, s));  // < 0 only by rounding
  }
  res.certified = res.gap <= gap_tolerance;
  return res;
}

DistanceResult evaluate_midpoint(const Cylinder& a, const Cylinder& b, const Eigen::Vector3d& x,
                                 const DistanceOptions& o) {
  return evaluate_pair(a, b, project(a, x), project(b, x), o.gap_tolerance, o.overlap_tolerance);
}

/// Stops Ceres as soon as the current iterate is certified well inside the tolerance (or is a
/// common point): the certificate, not Ceres' relative tolerances, decides when we are done.
class CertificateCallback final : public ceres::IterationCallback {
 public:
  CertificateCallback(const Cylinder& a, const Cylinder& b, const Eigen::Vector3d& x,
                      const DistanceOptions& o)
      : a_(a), b_(b), x_(x), o_(o) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& it) override {
    if (!it.step_is_successful && it.iteration > 0) return ceres::SOLVER_CONTINUE;
    const DistanceResult r = evaluate_midpoint(a_, b_, x_, o_);
    // Below r = gap_tolerance the bound is trivial (gap = r), so only a common point stops it.
    if (r.overlap || (r.r() > o_.gap_tolerance && r.gap <= kStopFraction * o_.gap_tolerance))
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    return ceres::SOLVER_CONTINUE;
  }
  static constexpr double kStopFraction = 1e-2;

 private:
  const Cylinder& a_;
  const Cylinder& b_;
  const Eigen::Vector3d& x_;
  const DistanceOptions& o_;
};

DistanceResult ceres_solve(const Cylinder& a, const Cylinder& b, const Eigen::Vector3d& x0,
                           const DistanceOptions& o, Formulation form = Formulation::newton) {
  Eigen::Vector3d x = x0;
  ceres::Problem problem;
  if (form == Formulation::newton)
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<GradientResidual, 3, 3>(
                                 new GradientResidual{&a, &b}),
                             nullptr, x.data());
  else
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<DistanceResiduals, 6, 3>(
                                 new DistanceResiduals{&a, &b}),
                             nullptr, x.data());
  CertificateCallback callback(a, b, x, o);
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = o.max_iterations;
  so.function_tolerance = 1e-16;
  so.gradient_tolerance = 1e-30;
  so.parameter_tolerance = 1e-15;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  so.num_threads = 1;
  so.update_state_every_iteration = true;
  // Start as (semi-smooth) Newton: with nearly parallel axes the Hessian's smallest eigenvalue
  // is ~angle², and the default damping (1/1e4) would freeze the step along the axes.
  so.initial_trust_region_radius = 1e16;
  // Undamped steps on a nearly singular Hessian can fail to solve; each failure shrinks the
  // trust region, so allow enough of them to reach a damped step (Ceres logs an error if not).
  so.max_num_consecutive_invalid_steps = 40;
  so.callbacks.push_back(&callback);
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  DistanceResult res = evaluate_midpoint(a, b, x, o);
  // A run that stopped on the iteration limit is not trusted when its r is below the
  // tolerance: the certificate is then trivial, but the overlap flag could be wrong.
  if (summary.termination_type == ceres::NO_CONVERGENCE && !res.overlap &&
      res.r() <= o.gap_tolerance)
    res.certified = false;
  res.iterations = static_cast<int>(summary.iterations.size());
  return res;
}

/// The same Newton formulation with ceres::TinySolver (header-only LM for small dense
/// problems, no bounds, which this formulation does not need): no Problem to build, so about
/// 4× faster per label. It has no iteration callback, so it runs to its own tolerances and the
/// certificate is checked afterwards; what fails goes to the re-solve chain as usual.
DistanceResult tiny_solve(const Cylinder& a, const Cylinder& b, const Eigen::Vector3d& x0,
                          const DistanceOptions& o) {
  using Function = ceres::TinySolverAutoDiffFunction<GradientResidual, 3, 3>;
  const GradientResidual residual{&a, &b};
  Function f(residual);
  ceres::TinySolver<Function> solver;
  solver.options.max_num_iterations = o.max_iterations;
  solver.options.gradient_tolerance = 0.0;
  solver.options.parameter_tolerance = 1e-15;
  solver.options.function_tolerance = 0.0;  // TinySolver's is absolute: off
  solver.options.initial_trust_region_radius = 1e16;  // start as Newton (see ceres_solve)
  // |∇f| cannot get below a few ulps of the coordinates.
  const double floor = 1e-14 * (1e3 + x0.norm());
  solver.options.cost_threshold = 0.5 * floor * floor;
  Eigen::Vector3d x = x0;
  const auto& summary = solver.Solve(f, &x);
  DistanceResult res = evaluate_midpoint(a, b, x, o);
  if (summary.status == ceres::TinySolver<Function>::HIT_MAX_ITERATIONS && !res.overlap &&
      res.r() <= o.gap_tolerance)
    res.certified = false;
  res.iterations = summary.iterations;
  // Certified but loosely (TinySolver stops on its own tolerances): continue with the
  // Problem-based solve, whose callback runs until the gap is well inside the tolerance.
  if (!res.overlap && res.gap > CertificateCallback::kStopFraction * o.gap_tolerance) {
    DistanceResult more = ceres_solve(a, b, x, o);
    more.iterations += res.iterations;
    if (more.gap < res.gap) res = more;
  }
  return res;
}

Eigen::Vector3d axis_midpoint(const Cylinder& a, const Cylinder& b) {
  const Eigen::Vector2d t = axis_closest_parameters(a, b);
  return 0.5 * (a.p + t[0] * a.d + b.p + t[1] * b.d);
}

Eigen::Vector3d centre(const Cylinder& c) {
  return c.p + (std::isfinite(c.length) ? 0.5 * c.length : c.radius) * c.d;
}

bool better(const DistanceResult& x, const DistanceResult& y) { return x.gap < y.gap; }

}  // namespace

const char* to_string(Path p) {
  switch (p) {
    case Path::first_solve: return "first_solve";
    case Path::resolve: return "resolve";
    case Path::fallback: return "fallback";
    case Path::uncertified: return "uncertified";
    case Path::projections: return "projections";
  }
  return "unknown";
}

void DistanceOptions::validate() const {
  if (!(gap_tolerance > 0.0) || !std::isfinite(gap_tolerance))
    throw std::invalid_argument("gap_tolerance: must be finite and > 0 µm, got " +
                                std::to_string(gap_tolerance));
  if (!(overlap_tolerance >= 0.0) || !std::isfinite(overlap_tolerance))
    throw std::invalid_argument("overlap_tolerance: must be finite and >= 0 µm, got " +
                                std::to_string(overlap_tolerance));
  if (max_iterations < 1)
    throw std::invalid_argument("max_iterations: must be >= 1, got " + std::to_string(max_iterations));
  if (solver != CeresSolver::tiny_solver && solver != CeresSolver::problem)
    throw std::invalid_argument("solver: must be tiny_solver or problem");
  if (fallback_iterations < 1)
    throw std::invalid_argument("fallback_iterations: must be >= 1, got " +
                                std::to_string(fallback_iterations));
}

double support_lower_bound(const Cylinder& a, const Cylinder& b, const Eigen::Vector3d& n) {
  return -(support(a, n) + support(b, -n));
}

namespace {

/// Orthonormal basis Q of R³ from a Householder QR of [d_a, d_b]: Q's first two columns span
/// the axes' plane, the third is their common normal. Householder QR is backward stable, so a
/// vector built from Q's columns has dot products with d_a, d_b exact to ~1e-16 even when the
/// axes are nearly parallel (a cross product or Gram–Schmidt loses ~1e-16/angle there).
struct AxesFrame {
  Eigen::Matrix3d Q;
  Eigen::Vector2d da;  ///< d_a in Q's first two coordinates
  Eigen::Vector2d db;  ///< d_b in Q's first two coordinates
};

AxesFrame axes_frame(const Cylinder& a, const Cylinder& b) {
  Eigen::Matrix<double, 3, 2> D;
  D << a.d, b.d;
  Eigen::HouseholderQR<Eigen::Matrix<double, 3, 2>> qr(D);
  AxesFrame f;
  f.Q = qr.householderQ();
  const Eigen::Matrix<double, 3, 2> R = f.Q.transpose() * D;
  f.da = R.col(0).head<2>();
  f.db = R.col(1).head<2>();
  return f;
}

/// Moves a unit n into the cone where both supports are finite ({n·d_a ≤ 0} if a is
/// semi-infinite, {n·d_b ≥ 0} if b is) by Euclidean projection, done in the axes' frame where
/// the cone is a 2-D cone (the common-normal coordinate is free). Side contacts of semi-infinite
/// cylinders have the optimal n on the cone's boundary, so a computed s/|s| falls outside it by
/// rounding, and by more when nearly parallel axes make the axial position ill-conditioned.
std::optional<Eigen::Vector3d> into_finite_cone(const Cylinder& a, const Cylinder& b,
                                                const AxesFrame& f, const Eigen::Vector3d& n) {
  const Eigen::Vector3d c = f.Q.transpose() * n;
  const Eigen::Vector2d x = c.head<2>();
  // Half-planes g·x ≤ 0 with unit normals g (d_a for a, −d_b for b).
  std::array<Eigen::Vector2d, 2> g;
  int m = 0;
  if (!std::isfinite(a.length)) g[m++] = f.da.normalized();
  if (!std::isfinite(b.length)) g[m++] = -f.db.normalized();
  auto feasible = [&](const Eigen::Vector2d& y) {
    for (int i = 0; i < m; ++i)
      if (g[i].dot(y) > 1e-300) return false;
    return true;
  };
  Eigen::Vector2d best = Eigen::Vector2d::Zero();  // the apex is always feasible
  double best_d = x.squaredNorm();
  if (feasible(x)) {
    best = x;
    best_d = 0.0;
  }
  for (int i = 0; i < m; ++i) {
    Eigen::Vector2d y = x - g[i].dot(x) * g[i];
    y -= g[i].dot(y) * g[i];  // second pass: on the line to rounding
    if (i == 0 && m == 2 && g[1].dot(y) > 0.0) continue;
    if (i == 1 && g[0].dot(y) > 0.0) continue;
    if ((y - x).squaredNorm() < best_d) {
      best = y;
      best_d = (y - x).squaredNorm();
    }
  }
  const Eigen::Vector3d out = f.Q * Eigen::Vector3d(best.x(), best.y(), c.z());
  const double norm = out.norm();
  if (!(norm > 1e-6)) return std::nullopt;
  return out / norm;
}

}  // namespace

namespace {

/// Closed-form candidate for side-to-side contact: the feet of the axes' common normal, moved out
/// to each lateral surface (or, if the axes are closer than R_a + R_b there, a common point on
/// that normal). Valid only when both feet lie on the bodies (0 ≤ t ≤ L). Solved in the
/// Householder axes frame by Cramer's rule, whose determinant is ∝ the axes' angle θ (not θ²
/// as in the textbook 1 − (d_a·d_b)² form), so nearly parallel axes with far-away feet stay
/// accurate. The certificate then decides whether it is the answer.
std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> side_to_side(const Cylinder& a,
                                                                        const Cylinder& b) {
  const AxesFrame f = axes_frame(a, b);
  const Eigen::Vector3d c = f.Q.transpose() * (b.p - a.p);
  const double det = f.da.x() * (-f.db.y()) - f.da.y() * (-f.db.x());  // det[da, −db]
  if (!(std::abs(det) > 1e-300)) return std::nullopt;
  const double ta = (c.x() * (-f.db.y()) - c.y() * (-f.db.x())) / det;
  const double tb = (f.da.x() * c.y() - f.da.y() * c.x()) / det;
  if (!(ta >= 0.0 && ta <= a.length && tb >= 0.0 && tb <= b.length)) return std::nullopt;
  const Eigen::Vector3d u = c.z() >= 0.0 ? Eigen::Vector3d(f.Q.col(2)) : Eigen::Vector3d(-f.Q.col(2));
  const double dist = std::abs(c.z());
  const Eigen::Vector3d fa = a.p + ta * a.d, fb = b.p + tb * b.d;
  if (dist <= a.radius + b.radius) {
    const Eigen::Vector3d m = fa + std::min(a.radius, dist) * u;
    return std::make_pair(m, m);
  }
  return std::make_pair(Eigen::Vector3d(fa + a.radius * u), Eigen::Vector3d(fb - b.radius * u));
}

}  // namespace

double certified_lower_bound(const Cylinder& a, const Cylinder& b, const Eigen::Vector3d& s) {
  const double r = s.norm();
  if (!(r > 0.0)) return 0.0;
  const Eigen::Vector3d n = s / r;
  double best = support_lower_bound(a, b, n);
  auto also = [&](const Eigen::Vector3d& m) {
    const double norm = m.norm();
    if (norm > 1e-6) best = std::max(best, support_lower_bound(a, b, m / norm));
  };
  // Side contacts have n ⊥ d; with nearly parallel axes the axial position of the closest
  // points is ill-conditioned, which tilts s/|s| out of that plane while r stays accurate. So
  // also try n with the axial parts removed, and the common normal of the axes, signed like s.
  // Any unit n gives a valid bound, so extra candidates only tighten it.
  also(n - n.dot(a.d) * a.d);
  also(n - n.dot(b.d) * b.d);
  const AxesFrame f = axes_frame(a, b);
  const Eigen::Vector3d u = f.Q.col(2);
  const Eigen::Vector3d us = n.dot(u) >= 0.0 ? u : Eigen::Vector3d(-u);
  also(us);
  if (!std::isfinite(a.length) || !std::isfinite(b.length))
    for (const Eigen::Vector3d& m : {n, us})
      if (const auto k = into_finite_cone(a, b, f, m)) best = std::max(best, support_lower_bound(a, b, *k));
  return std::max(0.0, best);
}

DistanceResult alternating_projections(const Cylinder& a, const Cylinder& b, int max_sweeps,
                                       double target_gap, double overlap_tolerance) {
  validate(a, "a");
  validate(b, "b");
  const Eigen::Vector2d t = axis_closest_parameters(a, b);
  Eigen::Vector3d pa = project(a, b.p + t[1] * b.d);
  Eigen::Vector3d pb = project(b, pa);
  DistanceResult res;
  int sweep = 0;
  for (;;) {
    ++sweep;
    pa = project(a, pb);
    pb = project(b, pa);
    if (sweep % 8 == 0 || sweep >= max_sweeps) {
      res = evaluate_pair(a, b, pa, pb, target_gap, overlap_tolerance);
      if (res.certified || sweep >= max_sweeps) break;
    }
  }
  res.iterations = sweep;
  res.path = Path::projections;
  return res;
}

DistanceResult shortest_distance(const Cylinder& a, const Cylinder& b, const DistanceOptions& o) {
  o.validate();
  validate(a, "a");
  validate(b, "b");
  int iterations = 0;
  auto done = [&](DistanceResult r, Path p) {
    r.path = p;
    r.iterations = iterations;
    count(p);
    return r;
  };

  DistanceResult best = o.solver == CeresSolver::tiny_solver ? tiny_solve(a, b, axis_midpoint(a, b), o)
                                                               : ceres_solve(a, b, axis_midpoint(a, b), o);
  iterations += best.iterations;
  if (best.certified) return done(best, Path::first_solve);

  // Re-solve. The Newton residual ∇f is continuous but only piecewise smooth, so LM can stall
  // on a kink of |∇f|² (rim regions; measured: 3 in 10 000 random finite pairs). Other starts
  // (a short run of alternating projections, the centres) usually avoid the kink; if not, the
  // least-squares formulation (which descends on f itself) gets past it and Newton polishes.
  if (const auto pair = side_to_side(a, b)) {
    DistanceResult r = evaluate_pair(a, b, pair->first, pair->second, o.gap_tolerance, o.overlap_tolerance);
    if (r.certified) return done(r, Path::resolve);
    if (better(r, best)) best = r;
  }
  const DistanceResult ap = alternating_projections(a, b, 64, o.gap_tolerance, o.overlap_tolerance);
  // Starts near each end face too: with nearly parallel axes f is nearly flat along them and
  // the minimum sits where one body ends.
  std::vector<Eigen::Vector3d> starts = {0.5 * (ap.pa + ap.pb), 0.5 * (centre(a) + centre(b))};
  for (const auto* c : {&a, &b}) {
    const Cylinder& other = c == &a ? b : a;
    for (double t : {0.0, c->length}) {
      if (!std::isfinite(t)) continue;
      const Eigen::Vector3d e = c->p + t * c->d;
      starts.push_back(0.5 * (e + project(other, e)));
    }
  }
  for (const Eigen::Vector3d& x0 : starts) {
    DistanceResult r = ceres_solve(a, b, x0, o);
    iterations += r.iterations;
    if (r.certified) return done(r, Path::resolve);
    if (better(r, best)) best = r;
  }
  {
    DistanceOptions slow = o;
    slow.max_iterations = 10 * o.max_iterations;
    DistanceResult r = ceres_solve(a, b, axis_midpoint(a, b), slow, Formulation::least_squares);
    iterations += r.iterations;
    if (!r.certified) {
      const int before = r.iterations;
      r = ceres_solve(a, b, 0.5 * (r.pa + r.pb), o);
      iterations += r.iterations;
      r.iterations += before;
    }
    if (r.certified) return done(r, Path::resolve);
    if (better(r, best)) best = r;
  }

  DistanceResult fb = alternating_projections(a, b, o.fallback_iterations, 0.1 * o.gap_tolerance,
                                              o.overlap_tolerance);
  iterations += fb.iterations;
  fb.certified = fb.gap <= o.gap_tolerance;
  if (fb.certified) return done(fb, Path::fallback);
  if (better(fb, best)) best = fb;

  if (o.on_failure == OnFailure::raise) {
    count(Path::uncertified);
    throw std::runtime_error("shortest_distance: no answer passed the certificate (best gap " +
                             std::to_string(best.gap) + " µm > gap_tolerance " +
                             std::to_string(o.gap_tolerance) + " µm)");
  }
  best.certified = false;
  return done(best, Path::uncertified);
}

PathCounters path_counters() {
  PathCounters c;
  c.first_solve = g_counters[0].load();
  c.resolve = g_counters[1].load();
  c.fallback = g_counters[2].load();
  c.uncertified = g_counters[3].load();
  return c;
}

void reset_path_counters() {
  for (auto& c : g_counters) c.store(0);
}

}  // namespace neuroservo::geometry
