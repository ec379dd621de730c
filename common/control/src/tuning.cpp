#include "neuroservo/control/tuning.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>
#include <random>
#include <stdexcept>
#include <vector>

#include "checks.hpp"
#include "neuroservo/control/baseline.hpp"
#include "neuroservo/control/repulsion.hpp"
#include "neuroservo/control/saturation.hpp"

namespace neuroservo::control {
namespace {

/// Portable uniform [0, 1) from mt19937_64 (std:: distributions differ between standard
/// libraries, and the tuning must give the same gains everywhere for a seed).
struct Rng {
  std::mt19937_64 engine;
  explicit Rng(std::uint64_t seed) : engine(seed) {}
  double uniform() { return static_cast<double>(engine() >> 11) * 0x1.0p-53; }
  double normal() {  // Box–Muller
    const double u1 = 1.0 - uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }
  Eigen::Vector3d normal3() { return {normal(), normal(), normal()}; }
};

struct Episode {
  Eigen::Vector3d p_a, p_b, v_a, v_b;
};

std::vector<Episode> make_episodes(const RepulsionTuningOptions& o) {
  Rng rng(o.seed);
  std::vector<Episode> eps(static_cast<std::size_t>(o.episodes));
  for (Episode& e : eps) {
    const Eigen::Vector3d d = rng.normal3().normalized();
    const double r0 = o.s_T * (0.02 + 0.98 * rng.uniform());  // anywhere in the region
    const double closing = o.max_approach_speed * rng.uniform();
    e.p_a = 1000.0 * (2.0 * Eigen::Vector3d(rng.uniform(), rng.uniform(), rng.uniform()) -
                      Eigen::Vector3d::Ones());
    e.p_b = e.p_a + r0 * d;
    // Closing along d plus a tangential drift (the attraction that brought them here).
    e.v_a = 0.5 * closing * d + 0.25 * o.max_approach_speed * rng.normal3();
    e.v_b = -0.5 * closing * d + 0.25 * o.max_approach_speed * rng.normal3();
  }
  return eps;
}

void check_options(const RepulsionTuningOptions& o) {
  if (o.episodes < 1) throw std::invalid_argument("RepulsionTuningOptions.episodes must be >= 1");
  if (o.steps < 1) throw std::invalid_argument("RepulsionTuningOptions.steps must be >= 1");
  if (o.max_evaluations < 1) {
    throw std::invalid_argument("RepulsionTuningOptions.max_evaluations must be >= 1");
  }
  detail::check_non_negative("RepulsionTuningOptions.gamma_c", o.gamma_c);
  detail::check_positive("RepulsionTuningOptions.dt", o.dt);
  detail::check_positive("RepulsionTuningOptions.s_T", o.s_T);
  detail::check_positive("RepulsionTuningOptions.epsilon", o.epsilon);
  detail::check_positive("RepulsionTuningOptions.tau_max", o.tau_max);
  detail::check_non_negative("RepulsionTuningOptions.max_approach_speed", o.max_approach_speed);
  detail::check_positive("RepulsionTuningOptions.axis.time_constant_s", o.axis.time_constant_s);
  detail::check_positive("RepulsionTuningOptions.k_s0", o.k_s0);
  detail::check_positive("RepulsionTuningOptions.k_d0", o.k_d0);
}

/// Closed loop of one episode: controller `step(s) -> τ` drives the six translation axes.
struct EpisodeTrace {
  int exit_step = -1;  // first step with r ≥ s_T − 0.5 µm
  double final_r = 0.0;
};

template <typename Controller>
double episode_loss(Controller& ctrl, const Episode& ep, const RepulsionTuningOptions& o,
                    EpisodeTrace* trace = nullptr) {
  AxisState ax[6];
  for (int i = 0; i < 3; ++i) {
    ax[i] = {ep.p_a(i), ep.v_a(i)};
    ax[3 + i] = {ep.p_b(i), ep.v_b(i)};
  }
  double loss = 0.0;
  for (int t = 0; t < o.steps; ++t) {
    const Eigen::Vector3d s(ax[3].q - ax[0].q, ax[4].q - ax[1].q, ax[5].q - ax[2].q);
    const double r = s.norm();
    if (trace) {
      if (trace->exit_step < 0 && r >= o.s_T - 0.5) trace->exit_step = t;
      trace->final_r = r;
    }
    const Eigen::VectorXd tau = saturate_norm(ctrl.step(s), o.tau_max);
    if (r <= o.s_T) loss += (o.s_T - r) * (o.s_T - r) + o.gamma_c * tau.squaredNorm();  // eq. 7
    for (int i = 0; i < 6; ++i) ax[i] = step_axis(o.axis, ax[i], tau(i), o.dt);
  }
  return loss;
}

template <typename MakeController>
double mean_loss(const std::vector<Episode>& eps, const RepulsionTuningOptions& o,
                 MakeController&& make) {
  double sum = 0.0;
  for (const Episode& ep : eps) {
    auto ctrl = make();
    sum += episode_loss(ctrl, ep, o);
  }
  return sum / static_cast<double>(eps.size());
}

RepulsionParams repulsion_params_for(const Eigen::Matrix3d& K_rs, const Eigen::Matrix3d& K_rd,
                                     const RepulsionTuningOptions& o) {
  RepulsionParams p;
  p.K_rs = K_rs;
  p.K_rd = K_rd;
  p.s_T = o.s_T;
  p.epsilon = o.epsilon;
  p.dt = o.dt;
  return p;
}

BaselineParams baseline_params_for(double k_s, double k_d, const RepulsionTuningOptions& o) {
  BaselineParams p;
  p.k_s = k_s;
  p.k_d = k_d;
  p.s_T = o.s_T;
  p.dt = o.dt;
  return p;
}

struct NelderMeadResult {
  Eigen::VectorXd x;
  double f = 0.0;
  int evaluations = 0;
};

/// Nelder–Mead simplex minimiser (hand-written: no derivative-free optimiser among the project's
/// Debian packages; Ceres needs gradients). Standard coefficients (reflect 1, expand 2,
/// contract 0.5, shrink 0.5); deterministic; stops on the evaluation budget or when the simplex'
/// function values agree to 1e-9 relative.
NelderMeadResult nelder_mead(const std::function<double(const Eigen::VectorXd&)>& f,
                             const Eigen::VectorXd& x0, double step, int max_evals) {
  const int n = static_cast<int>(x0.size());
  std::vector<Eigen::VectorXd> xs(n + 1, x0);
  std::vector<double> fs(n + 1);
  int evals = 0;
  auto eval = [&](const Eigen::VectorXd& x) {
    ++evals;
    return f(x);
  };
  fs[0] = eval(xs[0]);
  for (int i = 0; i < n; ++i) {
    xs[i + 1](i) += step;
    fs[i + 1] = eval(xs[i + 1]);
  }
  std::vector<int> idx(n + 1);
  while (evals < max_evals) {
    std::iota(idx.begin(), idx.end(), 0);
    std::stable_sort(idx.begin(), idx.end(), [&](int a, int b) { return fs[a] < fs[b]; });
    const int best = idx[0], worst = idx[n], second = idx[n - 1];
    if (std::abs(fs[worst] - fs[best]) <= 1e-9 * (std::abs(fs[best]) + 1e-12)) break;
    Eigen::VectorXd c = Eigen::VectorXd::Zero(n);
    for (int i = 0; i < n; ++i) c += xs[idx[i]];
    c /= n;
    const Eigen::VectorXd xr = c + (c - xs[worst]);
    const double fr = eval(xr);
    if (fr < fs[best]) {
      const Eigen::VectorXd xe = c + 2.0 * (c - xs[worst]);
      const double fe = eval(xe);
      if (fe < fr) {
        xs[worst] = xe, fs[worst] = fe;
      } else {
        xs[worst] = xr, fs[worst] = fr;
      }
    } else if (fr < fs[second]) {
      xs[worst] = xr, fs[worst] = fr;
    } else {
      const bool outside = fr < fs[worst];
      const Eigen::VectorXd xc = outside ? Eigen::VectorXd(c + 0.5 * (xr - c))
                                         : Eigen::VectorXd(c + 0.5 * (xs[worst] - c));
      const double fc = eval(xc);
      if (fc < std::min(fr, fs[worst])) {
        xs[worst] = xc, fs[worst] = fc;
      } else {  // shrink towards the best vertex
        for (int i = 1; i <= n; ++i) {
          xs[idx[i]] = xs[best] + 0.5 * (xs[idx[i]] - xs[best]);
          fs[idx[i]] = eval(xs[idx[i]]);
        }
      }
    }
  }
  const int b = static_cast<int>(std::min_element(fs.begin(), fs.end()) - fs.begin());
  return {xs[b], fs[b], evals};
}

}  // namespace

double repulsion_loss(const Eigen::Matrix3d& K_rs, const Eigen::Matrix3d& K_rd,
                      const RepulsionTuningOptions& o) {
  check_options(o);
  const RepulsionParams p = repulsion_params_for(K_rs, K_rd, o);
  RepulsionController proto(p);  // validates once
  return mean_loss(make_episodes(o), o, [&] { return RepulsionController(proto.params()); });
}

double baseline_loss(double k_s, double k_d, const RepulsionTuningOptions& o) {
  check_options(o);
  const BaselineParams p = baseline_params_for(k_s, k_d, o);
  BaselineSpringDamper proto(p);
  return mean_loss(make_episodes(o), o, [&] { return BaselineSpringDamper(proto.params()); });
}

RepulsionTuningResult tune_repulsion(const RepulsionTuningOptions& o) {
  check_options(o);
  const std::vector<Episode> eps = make_episodes(o);  // common random numbers for every eval
  auto gains = [](const Eigen::VectorXd& x, int off) {
    return Eigen::Matrix3d(x.segment<3>(off).array().exp().matrix().asDiagonal());
  };
  auto f = [&](const Eigen::VectorXd& x) {
    const RepulsionParams p = repulsion_params_for(gains(x, 0), gains(x, 3), o);
    const double l = mean_loss(eps, o, [&] { return RepulsionController(p); });
    return std::isfinite(l) ? l : 1e300;
  };
  Eigen::VectorXd x0(6);
  x0 << Eigen::Vector3d::Constant(std::log(o.k_s0)), Eigen::Vector3d::Constant(std::log(o.k_d0));
  RepulsionTuningResult res;
  res.loss_initial = f(x0);
  const NelderMeadResult nm = nelder_mead(f, x0, 0.5, o.max_evaluations);
  res.K_rs = gains(nm.x, 0);
  res.K_rd = gains(nm.x, 3);
  res.loss = nm.f;
  res.evaluations = nm.evaluations + 1;
  return res;
}

BaselineTuningResult tune_baseline(const RepulsionTuningOptions& o) {
  check_options(o);
  const std::vector<Episode> eps = make_episodes(o);
  auto f = [&](const Eigen::VectorXd& x) {
    const BaselineParams p = baseline_params_for(std::exp(x(0)), std::exp(x(1)), o);
    const double l = mean_loss(eps, o, [&] { return BaselineSpringDamper(p); });
    return std::isfinite(l) ? l : 1e300;
  };
  const Eigen::Vector2d x0(std::log(o.k_s0), std::log(o.k_d0));
  BaselineTuningResult res;
  res.loss_initial = f(x0);
  const NelderMeadResult nm = nelder_mead(f, x0, 0.5, o.max_evaluations);
  res.k_s = std::exp(nm.x(0));
  res.k_d = std::exp(nm.x(1));
  res.loss = nm.f;
  res.evaluations = nm.evaluations + 1;
  return res;
}

ReactionStats reaction_stats(const ControlGains& g, bool baseline,
                             const RepulsionTuningOptions& options) {
  RepulsionTuningOptions o = options;
  o.dt = g.dt;
  o.epsilon = g.epsilon;
  check_options(o);
  ReactionStats st;
  st.episodes = o.episodes;
  st.final_r_min = 1e300;
  st.final_r_max = -1e300;
  double exit_sum = 0.0;
  for (const Episode& ep : make_episodes(o)) {
    EpisodeTrace tr;
    double loss = 0.0;
    if (baseline) {
      BaselineSpringDamper c(baseline_params_for(g.baseline_k_s, g.baseline_k_d, o));
      loss = episode_loss(c, ep, o, &tr);
    } else {
      RepulsionController c(repulsion_params_for(g.K_rs, g.K_rd, o));
      loss = episode_loss(c, ep, o, &tr);
    }
    st.mean_loss += loss / o.episodes;
    if (tr.exit_step < 0 || st.max_exit_steps < 0) {
      st.max_exit_steps = -1;
    } else {
      st.max_exit_steps = std::max(st.max_exit_steps, tr.exit_step);
    }
    exit_sum += tr.exit_step;
    st.final_r_min = std::min(st.final_r_min, tr.final_r);
    st.final_r_max = std::max(st.final_r_max, tr.final_r);
  }
  st.mean_exit_steps = exit_sum / o.episodes;
  return st;
}

Eigen::VectorXd p_only_step_response(double K, const ZieglerNicholsOptions& o) {
  detail::check_non_negative("K", K);
  detail::check_positive("ZieglerNicholsOptions.dt", o.dt);
  if (o.steps < 16) throw std::invalid_argument("ZieglerNicholsOptions.steps must be >= 16");
  Eigen::VectorXd e(o.steps);
  AxisState st;
  double u_prev = 0.0;  // positional command before the step: the loop was at rest at 0
  for (int t = 0; t < o.steps; ++t) {
    e(t) = 1.0 - st.q;
    const double u = K * e(t);
    st = step_axis(o.axis, st, (u - u_prev) / o.dt, o.dt);  // incremental drive
    u_prev = u;
  }
  return e;
}

namespace {
/// Late/early amplitude of the response's increments (the offset 1/(1+K) drops out): > 1 grows.
double growth(const Eigen::VectorXd& e) {
  const Eigen::Index n = e.size(), q = n / 4;
  const Eigen::VectorXd d = e.tail(n - 1) - e.head(n - 1);
  const double early = d.segment(q, q).cwiseAbs().maxCoeff();
  const double late = d.tail(q).cwiseAbs().maxCoeff();
  if (!(early > 1e-250)) return 0.0;
  return late / early;
}
}  // namespace

ZieglerNicholsResult ziegler_nichols(const ZieglerNicholsOptions& o) {
  detail::check_positive("ZieglerNicholsOptions.axis.time_constant_s", o.axis.time_constant_s);
  double lo = 0.0, hi = 0.05;
  while (growth(p_only_step_response(hi, o)) <= 1.0) {
    lo = hi;
    hi *= 2.0;
    if (hi > 1e6) throw std::runtime_error("ziegler_nichols: no ultimate gain below 1e6");
  }
  for (int i = 0; i < 100 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (growth(p_only_step_response(mid, o)) > 1.0 ? hi : lo) = mid;
  }
  ZieglerNicholsResult r;
  r.K_u = 0.5 * (lo + hi);
  // Period of the sustained oscillation: zero crossings of the increments over the second half.
  ZieglerNicholsOptions longer = o;
  longer.steps = std::max(o.steps, 400);
  const Eigen::VectorXd e = p_only_step_response(r.K_u, longer);
  const Eigen::VectorXd d = e.tail(e.size() - 1) - e.head(e.size() - 1);
  std::vector<double> crossings;
  for (Eigen::Index t = d.size() / 2; t + 1 < d.size(); ++t) {
    if ((d(t) < 0.0) != (d(t + 1) < 0.0)) {
      crossings.push_back(static_cast<double>(t) + d(t) / (d(t) - d(t + 1)));
    }
  }
  if (crossings.size() < 3) throw std::runtime_error("ziegler_nichols: no sustained oscillation");
  const double half_period_steps =
      (crossings.back() - crossings.front()) / static_cast<double>(crossings.size() - 1);
  r.T_u = 2.0 * half_period_steps * o.dt;
  r.K_p = 0.45 * r.K_u;  // Ziegler–Nichols PI rule
  r.T_i = r.T_u / 1.2;
  r.K_ap = r.K_p / o.dt;  // incremental form (eq. 16): τ Δt = K_p Δe + K_p Δt/T_i e
  r.K_ai = r.K_p / r.T_i;
  return r;
}

std::vector<IntrusionEpisode> random_intrusions(const RepulsionTuningOptions& options) {
  check_options(options);
  std::vector<IntrusionEpisode> out;
  for (const Episode& e : make_episodes(options)) out.push_back({e.p_a, e.p_b, e.v_a, e.v_b});
  return out;
}

}  // namespace neuroservo::control
