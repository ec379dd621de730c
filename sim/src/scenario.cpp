#include "neuroservo/sim/scenario.hpp"

#include <neuroservo/task/task.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>
#include <sstream>
#include <stdexcept>

namespace neuroservo::sim {

namespace {

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

/// Distance between segments [p1, q1] and [p2, q2] (Ericson §5.1.9).
double segment_distance(const Eigen::Vector3d& p1, const Eigen::Vector3d& q1,
                        const Eigen::Vector3d& p2, const Eigen::Vector3d& q2) {
  const Eigen::Vector3d d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  constexpr double eps = 1e-12;
  double s = 0, t = 0;
  if (a <= eps && e <= eps) return r.norm();
  if (a <= eps) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= eps) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > eps * a * e ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return (p1 + s * d1 - (p2 + t * d2)).norm();
}

/// Convex hull (Andrew's monotone chain), counter-clockwise in (u, v), no repeated points.
std::vector<Eigen::Vector2d> convex_hull(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() != b.x() ? a.x() < b.x() : a.y() < b.y();
  });
  if (p.size() < 3) return p;
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  std::vector<Eigen::Vector2d> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  h.resize(k - 1);
  return h;
}

double point_segment(const Eigen::Vector2d& q, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double t = ab.squaredNorm() > 0 ? std::clamp((q - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
  return (a + t * ab - q).norm();
}

/// Distance between two convex polygons (0 when they intersect): separating-axis test on the
/// edge normals, else the closest vertex–edge pair (for disjoint convex sets the minimum is
/// reached at a vertex of one of them).
double polygon_distance(const std::vector<Eigen::Vector2d>& A, const std::vector<Eigen::Vector2d>& B) {
  auto separated = [](const std::vector<Eigen::Vector2d>& P, const std::vector<Eigen::Vector2d>& Q) {
    for (std::size_t i = 0; i < P.size(); ++i) {
      const Eigen::Vector2d e = P[(i + 1) % P.size()] - P[i];
      const Eigen::Vector2d n(e.y(), -e.x());
      double pmin = 1e300, pmax = -1e300, qmin = 1e300, qmax = -1e300;
      for (const auto& x : P) pmin = std::min(pmin, n.dot(x)), pmax = std::max(pmax, n.dot(x));
      for (const auto& x : Q) qmin = std::min(qmin, n.dot(x)), qmax = std::max(qmax, n.dot(x));
      if (pmax < qmin || qmax < pmin) return true;
    }
    return false;
  };
  if (!separated(A, B) && !separated(B, A)) return 0.0;
  double d = std::numeric_limits<double>::infinity();
  for (int pass = 0; pass < 2; ++pass) {
    const auto& P = pass ? B : A;
    const auto& Q = pass ? A : B;
    for (const auto& q : P) {
      for (std::size_t i = 0; i < Q.size(); ++i) d = std::min(d, point_segment(q, Q[i], Q[(i + 1) % Q.size()]));
    }
  }
  return d;
}

/// Projected disc (centre c, normal d, radius R) as a polygon of n vertices on its ellipse
/// (inscribed: inside the true outline by at most R·k·(1 − cos(π/n)), 0.2 px at R·k = 25 px, n = 32).
void disc_outline(const Camera& cam, const Eigen::Vector3d& c, const Eigen::Vector3d& d, double R,
                  std::vector<Eigen::Vector2d>& out, int n = 32) {
  const Eigen::Vector3d helper = std::abs(d.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d e1 = d.cross(helper).normalized(), e2 = d.cross(e1);
  for (int i = 0; i < n; ++i) {
    const double t = 2.0 * std::numbers::pi * i / n;
    out.push_back(cam.project(c + R * (std::cos(t) * e1 + std::sin(t) * e2)));
  }
}

}  // namespace

const io::Table<SamplerConfig>& SamplerConfig::table() {
  using S = SamplerConfig;
  static const io::Table<S> t{
      "SamplerConfig",
      {{&S::seed, {"seed", io::non_negative(), "", "same seed, same sequence of scenarios"}},
       {&S::image_margin_px, {"image_margin_px", io::non_negative(), "px",
                              "silhouettes keep this far inside both images"}},
       {&S::min_clearance_um, {"min_clearance_um", io::non_negative(), "µm",
                               "smallest gap between the objects at start and goal"}},
       {&S::s_T_um, task::TaskParams::table().spec<double>("s_T").renamed(
                        "s_T_um", "too-close threshold s_T (the task's)")},
       {&S::crossing_fraction, {"crossing_fraction", io::in(0, 1), "",
                                "fraction of episodes built to cross"}},
       {&S::yaw_center_rad, {"yaw_center_rad", io::finite(), "rad",
                             "centre of a's and b's yaw draws [a, b]"}},
       {&S::yaw_spread_rad, {"yaw_spread_rad", io::non_negative(), "rad",
                             "yaw drawn in centre ± spread"}},
       {&S::pitch_min_rad, {"pitch_min_rad", io::finite(), "rad",
                            "pitch draws, lower limit (within the pitch travel)"}},
       {&S::pitch_max_rad, {"pitch_max_rad", io::finite(), "rad",
                            "pitch draws, upper limit (within the pitch travel)"}},
       {&S::workspace_half_extent_um, {"workspace_half_extent_um", io::positive(), "µm",
                                       "end-face centres are drawn in this box [x, y, z]"}},
       {&S::min_travel_um, {"min_travel_um", io::non_negative(), "µm",
                            "smallest |goal - start| of each end face"}},
       {&S::end_face_clear_px, {"end_face_clear_px", io::non_negative(), "px",
                                "end disc to the other silhouette at start and goal (0: off)"}},
       {&S::path_samples, {"path_samples", io::in(2, 100000), "", "points checked along a path"}},
       {&S::max_attempts, {"max_attempts", io::at_least(1), "",
                           "tries per scenario before giving up"}}}};
  return t;
}

void validate(const SamplerConfig& c, const std::string& n) {
  SamplerConfig::table().check(c, n);
  if (!(c.pitch_min_rad <= c.pitch_max_rad)) {
    throw io::ParamError(io::join_key(n, "pitch_min_rad"),
                         "must be <= pitch_max_rad (" + num(c.pitch_max_rad) + "), got " +
                             num(c.pitch_min_rad));
  }
}

SamplerConfig read_sampler_config(io::ConfigReader& cfg) {
  SamplerConfig c;
  SamplerConfig::table().read(cfg, c);
  cfg.finish();
  cfg.check([&](const std::string& owner) { validate(c, owner); });
  return c;
}

ScenarioSampler::ScenarioSampler(const RigConfig& rig, const SamplerConfig& cfg)
    : rig_((validate(rig), rig)),
      cfg_((validate(cfg), cfg)),
      cams_{Camera(rig.cameras[0]), Camera(rig.cameras[1])},
      gen_(cfg.seed) {
  const auto& ax = rig_.axes;
  if (cfg_.pitch_min_rad < ax.pitch_min_rad || cfg_.pitch_max_rad > ax.pitch_max_rad) {
    throw std::invalid_argument("SamplerConfig.pitch_min_rad/pitch_max_rad must lie within the "
                                "pitch travel [" + num(ax.pitch_min_rad) + ", " +
                                num(ax.pitch_max_rad) + "]");
  }
}

double ScenarioSampler::uniform(double lo, double hi) {
  const double u = double(gen_() >> 11) * (1.0 / 9007199254740992.0);  // [0, 1)
  return lo + (hi - lo) * u;
}

Pose ScenarioSampler::interpolate(const Pose& a, const Pose& b, double s) {
  Pose p;
  p.position_um = a.position_um + s * (b.position_um - a.position_um);
  p.yaw_rad = a.yaw_rad + s * (b.yaw_rad - a.yaw_rad);
  p.pitch_rad = a.pitch_rad + s * (b.pitch_rad - a.pitch_rad);
  return p;
}

double ScenarioSampler::gap(const Pose& pa, const Pose& pb) const {
  std::array<geometry::Cylinder, 2> c;
  const Pose* p[2] = {&pa, &pb};
  for (int o = 0; o < 2; ++o) {
    c[o].p = p[o]->position_um;
    c[o].d = p[o]->direction();
    c[o].radius = rig_.objects[o].radius_um;
    c[o].length = rig_.objects[o].length_um;
  }
  if (closest_) {
    if (auto r = closest_(c[0], c[1])) return r->overlap ? 0.0 : r->r;
  }
  const double La = std::isfinite(c[0].length) ? c[0].length : 1e7;
  const double Lb = std::isfinite(c[1].length) ? c[1].length : 1e7;
  const double dist = segment_distance(c[0].p, c[0].p + La * c[0].d, c[1].p, c[1].p + Lb * c[1].d);
  return std::max(0.0, dist - c[0].radius - c[1].radius);
}

bool ScenarioSampler::in_limits(const Pose& p) const {
  const auto& ax = rig_.axes;
  for (int i = 0; i < 3; ++i) {
    if (!(p.position_um[i] >= ax.translation_min_um[i] && p.position_um[i] <= ax.translation_max_um[i])) {
      return false;
    }
  }
  return p.yaw_rad >= ax.yaw_min_rad && p.yaw_rad <= ax.yaw_max_rad &&
         p.pitch_rad >= ax.pitch_min_rad && p.pitch_rad <= ax.pitch_max_rad;
}

bool ScenarioSampler::in_view(int o, const Pose& p) const {
  const Eigen::Vector3d d = p.direction();
  const double R = rig_.objects[o].radius_um, L = rig_.objects[o].length_um;
  for (const Camera& cam : cams_) {
    const auto& J = cam.jacobian();
    // Projected disc (centre c, normal d, radius R): half-extent along image row i is
    // R·sqrt(|J_i|² − (J_i·d)²).
    Eigen::Vector2d half;
    for (int i = 0; i < 2; ++i) {
      half[i] = R * std::sqrt(std::max(0.0, J.row(i).squaredNorm() - std::pow(J.row(i).dot(d), 2)));
    }
    const int ends = std::isfinite(L) ? 2 : 1;  // a semi-infinite body runs off the image anyway
    for (int e = 0; e < ends; ++e) {
      const Eigen::Vector2d c = cam.project(p.position_um + (e == 0 ? 0.0 : L) * d);
      for (int sx = -1; sx <= 1; sx += 2) {
        for (int sy = -1; sy <= 1; sy += 2) {
          if (!cam.in_image(c + Eigen::Vector2d(sx * half.x(), sy * half.y()), cfg_.image_margin_px)) {
            return false;
          }
        }
      }
    }
  }
  return true;
}

double ScenarioSampler::end_face_clearance(const Pose& pa, const Pose& pb) const {
  const Pose* p[2] = {&pa, &pb};
  double clear = std::numeric_limits<double>::infinity();
  for (const Camera& cam : cams_) {
    std::array<std::vector<Eigen::Vector2d>, 2> face, body;
    for (int o = 0; o < 2; ++o) {
      const Eigen::Vector3d d = p[o]->direction();
      const double R = rig_.objects[o].radius_um, L = rig_.objects[o].length_um;
      disc_outline(cam, p[o]->position_um, d, R, face[o]);
      body[o] = face[o];
      // A semi-infinite body: its far disc well outside any image stands in for infinity.
      disc_outline(cam, p[o]->position_um + (std::isfinite(L) ? L : 1e7) * d, d, R, body[o]);
      face[o] = convex_hull(face[o]);
      body[o] = convex_hull(body[o]);
    }
    for (int o = 0; o < 2; ++o) clear = std::min(clear, polygon_distance(face[o], body[1 - o]));
  }
  return clear;
}

double ScenarioSampler::min_path_gap(const Scenario& s) const {
  double g = std::numeric_limits<double>::infinity();
  for (int i = 0; i < cfg_.path_samples; ++i) {
    const double t = double(i) / (cfg_.path_samples - 1);
    g = std::min(g, gap(interpolate(s.start[0], s.goal[0], t), interpolate(s.start[1], s.goal[1], t)));
  }
  return g;
}

Pose ScenarioSampler::random_orientation(int o, const Eigen::Vector3d& position) {
  Pose p;
  p.position_um = position;
  p.yaw_rad = cfg_.yaw_center_rad[o] + uniform(-cfg_.yaw_spread_rad, cfg_.yaw_spread_rad);
  p.pitch_rad = uniform(cfg_.pitch_min_rad, cfg_.pitch_max_rad);
  return p;
}

bool ScenarioSampler::valid_endpoints(const Scenario& s) const {
  for (int o = 0; o < 2; ++o) {
    for (const Pose* p : {&s.start[o], &s.goal[o]}) {
      if (!in_limits(*p) || !in_view(o, *p)) return false;
    }
    if ((s.goal[o].position_um - s.start[o].position_um).norm() < cfg_.min_travel_um) return false;
  }
  if (cfg_.end_face_clear_px > 0 &&
      (end_face_clearance(s.start[0], s.start[1]) < cfg_.end_face_clear_px ||
       end_face_clearance(s.goal[0], s.goal[1]) < cfg_.end_face_clear_px)) {
    return false;
  }
  return gap(s.start[0], s.start[1]) >= cfg_.min_clearance_um &&
         gap(s.goal[0], s.goal[1]) >= cfg_.min_clearance_um;
}

Scenario ScenarioSampler::sample() {
  const bool want_cross = uniform(0.0, 1.0) < cfg_.crossing_fraction;
  const Eigen::Vector3d& h = cfg_.workspace_half_extent_um;
  auto random_point = [&](double shrink) {
    return Eigen::Vector3d(uniform(-h.x(), h.x()) * shrink, uniform(-h.y(), h.y()) * shrink,
                           uniform(-h.z(), h.z()) * shrink);
  };
  for (int attempt = 0; attempt < cfg_.max_attempts; ++attempt) {
    Scenario s;
    if (!want_cross) {
      for (int o = 0; o < 2; ++o) {
        s.start[o] = random_orientation(o, random_point(1.0));
        s.goal[o] = random_orientation(o, random_point(1.0));
      }
    } else {
      // Both end faces pass near a meeting point C at the same progress s*; orientations are
      // drawn at the end points and the meeting offset uses the interpolated ones.
      const double sm = uniform(0.3, 0.7);
      const Eigen::Vector3d C = random_point(0.6);
      for (int o = 0; o < 2; ++o) {
        s.start[o] = random_orientation(o, Eigen::Vector3d::Zero());
        s.goal[o] = random_orientation(o, Eigen::Vector3d::Zero());
      }
      // b's end face sits beside a's at s*: offset along a random direction, tips nearly touching.
      Eigen::Vector3d off(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
      if (off.norm() < 1e-6) continue;
      const double Ra = rig_.objects[0].radius_um, Rb = rig_.objects[1].radius_um;
      off = off.normalized() * uniform(0.0, Ra + Rb + 0.5 * cfg_.s_T_um);
      const Eigen::Vector3d meet[2] = {C, C + off};
      for (int o = 0; o < 2; ++o) {
        Eigen::Vector3d u(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
        if (u.norm() < 1e-6) u = Eigen::Vector3d::UnitX();
        u.normalize();
        const double D = uniform(cfg_.min_travel_um, 2.0 * h.head<2>().norm());
        s.start[o].position_um = meet[o] - sm * D * u;
        s.goal[o].position_um = meet[o] + (1.0 - sm) * D * u;
      }
    }
    if (!valid_endpoints(s)) continue;
    s.min_path_gap_um = min_path_gap(s);
    s.crossing = s.min_path_gap_um < cfg_.s_T_um;
    if (want_cross && !s.crossing) continue;
    return s;
  }
  throw std::runtime_error("ScenarioSampler::sample: no valid scenario in " +
                           std::to_string(cfg_.max_attempts) +
                           " attempts; widen workspace_half_extent_um, lower the magnification or "
                           "image_margin_px, or shorten the objects");
}

}  // namespace neuroservo::sim
