// bench_vision_accuracy: accuracy of vision::FeatureExtractor against the simulator's ground truth.
//
// For N seeded scenarios of sim::ScenarioSampler (default zoom), two rig states each: the start
// poses (objects >= 500 µm apart) and an "approach" state on the straight start→goal path, the
// first one where the silhouettes overlap in a view while the objects do not touch in 3-D (or the
// closest non-touching one). Both cameras are rendered at each downscale. Every (object, camera)
// result is put in the class "separated" or "overlap" by whether the two silhouettes can meet in
// that view (capsule of radius R·k about each projected axis segment, so near-touching counts as
// overlap), and the errors of reliable results are summarised: mean and std of u, v and radius in
// full-resolution px, α in rad, the largest |error|, the fraction flagged unreliable and the number
// of "gross" reliable results (|Δu| or |Δv| > 5 px full-res, or |Δα| > 0.05 rad).
// Identities: each view alone, then vision::resolve_identities with the other view (heights agree).
// Views still ambiguous (the free ends passed each other in both views: a finite cylinder looks the
// same from both ends, and the simulator draws no holder) count as unreliable in the first two
// classes; they are run again with a hint (the truth of the same state, standing in for the
// previous frame of a tracker) and summarised in the classes "sep+hint" and "ovl+hint".
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <numbers>
#include <vector>

#include "neuroservo/sim/render.hpp"
#include "neuroservo/sim/scenario.hpp"
#include "neuroservo/vision/features.hpp"

using namespace neuroservo;

namespace {

struct Stat {
  double n = 0, s = 0, ss = 0, mx = 0;
  void add(double x) {
    n += 1;
    s += x;
    ss += x * x;
    mx = std::max(mx, std::abs(x));
  }
  double mean() const { return n > 0 ? s / n : NAN; }
  double std() const { return n > 1 ? std::sqrt(std::max(0.0, (ss - s * s / n) / (n - 1))) : NAN; }
};

struct Class {
  int total = 0, unreliable = 0, gross = 0;
  Stat u, v, a, r;  // reliable results that are not gross
  Stat u_all, v_all;  // all reliable results, gross included
};

/// Distance between 2-D segments [p1, q1], [p2, q2] (they do not cross when this is > 0).
double seg_dist(Eigen::Vector2d p1, Eigen::Vector2d q1, Eigen::Vector2d p2, Eigen::Vector2d q2) {
  auto pt_seg = [](const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    const Eigen::Vector2d ab = b - a;
    const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-12), 0.0, 1.0);
    return (a + t * ab - p).norm();
  };
  auto cross = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); };
  const double d1 = cross(q1 - p1, p2 - p1), d2 = cross(q1 - p1, q2 - p1);
  const double d3 = cross(q2 - p2, p1 - p2), d4 = cross(q2 - p2, q1 - p2);
  if (((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0))) return 0.0;
  return std::min({pt_seg(p1, p2, q2), pt_seg(q1, p2, q2), pt_seg(p2, p1, q1), pt_seg(q2, p1, q1)});
}

bool overlap_in_view(const sim::Rig& rig, int cam) {
  const sim::Camera& c = rig.camera(cam);
  std::array<Eigen::Vector2d, 2> p, q;
  double rr = 0;
  for (int o = 0; o < 2; ++o) {
    const auto cyl = rig.cylinder(o);
    p[o] = c.project(cyl.p);
    q[o] = c.project(cyl.p + cyl.length * cyl.d);
    rr += cyl.radius * c.px_per_um();
  }
  return seg_dist(p[0], q[0], p[1], q[1]) < rr;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Accuracy of the classical feature extractor on simulated frames"};
  int n = 200;
  std::uint64_t seed = 1;
  std::vector<double> downscales = {1.0, 4.0};
  app.add_option("-n,--scenes", n, "scenarios (two rig states each)")->check(CLI::Range(1, 100000));
  app.add_option("--seed", seed, "scenario sampler seed");
  app.add_option("--downscale", downscales, "camera downscales to evaluate")->check(CLI::Range(1.0, 64.0));
  bool verbose = false;
  app.add_flag("-v,--verbose", verbose, "print every gross reliable result");
  CLI11_PARSE(app, argc, argv);

  std::printf("bench_vision_accuracy: %d scenarios x 2 states x 2 cameras, seed %llu, default zoom\n", n,
              static_cast<unsigned long long>(seed));
  for (double ds : downscales) {
    sim::RigConfig cfg;
    for (auto& c : cfg.cameras) c.downscale = ds;
    sim::Rig rig(cfg);
    sim::SamplerConfig sc;
    sc.seed = seed;
    sim::ScenarioSampler sampler(cfg, sc);
    sim::Renderer renderer(cfg.render);
    vision::FeatureExtractor fx;
    // 0 separated, 1 overlap (single views, identities settled with the other view where it can);
    // 2, 3: the views left ambiguous, run again with a hint.
    std::array<Class, 4> cls;
    std::array<std::map<std::string, int>, 4> reasons;
    double t_extract = 0;
    int frames = 0;
    vision::VerticalCalibration cal;
    for (int c = 0; c < 2; ++c) {
      cal.v0_px[c] = rig.camera(c).principal_point().y();
      cal.px_per_um[c] = rig.camera(c).px_per_um();
    }
    auto tally = [&](Class& C, std::map<std::string, int>& why, const sim::Truth& truth,
                     const vision::Features& f, int c, double ds, int i, int state, const char* name) {
      for (int o = 0; o < 2; ++o) {
        ++C.total;
        const auto& ob = f.object[o];
        if (!ob.reliable) {
          ++C.unreliable;
          ++why[ob.reason.substr(0, ob.reason.find_first_of("0123456789("))];
          continue;
        }
        const double du = (ob.uv.x() - truth.x.u(o, c)) * ds;
        const double dv = (ob.uv.y() - truth.x.v(o, c)) * ds;
        const double da = std::remainder(ob.alpha_rad - truth.x.alpha(o, c), 2 * std::numbers::pi);
        const double dr = (ob.radius_px - truth.radius_px(o, c)) * ds;
        C.u_all.add(du);
        C.v_all.add(dv);
        const bool gross = std::abs(du) > 5 || std::abs(dv) > 5 || std::abs(da) > 0.05;
        if (!gross) {
          C.u.add(du);
          C.v.add(dv);
          C.a.add(da);
          C.r.add(dr);
        }
        if (gross) {
          ++C.gross;
          if (verbose) {
            std::printf("  gross: ds %g scene %d state %d camera %d object %c (%s): du %.1f dv %.1f "
                        "da %.3f | edge rms %.3f cap rms %.3f\n", ds, i, state, c + 1, "ab"[o], name,
                        du, dv, da, ob.edge_rms_px, ob.cap_rms_px);
          }
        }
      }
    };
    for (int i = 0; i < n; ++i) {
      const sim::Scenario s = sampler.sample();
      // Approach state: first path point with overlapping silhouettes in a view and a 3-D gap.
      std::array<sim::Pose, 2> approach = s.start;
      double best_gap = sampler.gap(s.start[0], s.start[1]);
      for (int k = 1; k <= 64; ++k) {
        const double t = k / 64.0;
        const sim::Pose pa = sim::ScenarioSampler::interpolate(s.start[0], s.goal[0], t);
        const sim::Pose pb = sim::ScenarioSampler::interpolate(s.start[1], s.goal[1], t);
        const double g = sampler.gap(pa, pb);
        if (g <= 0) break;
        rig.set_pose(0, pa);
        rig.set_pose(1, pb);
        if (overlap_in_view(rig, 0) || overlap_in_view(rig, 1)) {
          approach = {pa, pb};
          break;
        }
        if (g < best_gap) {
          best_gap = g;
          approach = {pa, pb};
        }
      }
      for (int state = 0; state < 2; ++state) {
        const auto& poses = state == 0 ? s.start : approach;
        rig.set_pose(0, poses[0]);
        rig.set_pose(1, poses[1]);
        const sim::Truth truth = rig.truth();
        std::array<vision::Features, 2> f;
        std::array<cv::Mat, 2> img;
        for (int c = 0; c < 2; ++c) {
          img[c] = renderer.render(rig, c, 1000 * std::uint64_t(i) + 10 * state + c);
          const auto t0 = std::chrono::steady_clock::now();
          f[c] = fx.extract(img[c]);
          t_extract += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          ++frames;
        }
        vision::resolve_identities(f[0], f[1], cal);
        for (int c = 0; c < 2; ++c) {
          const int k = overlap_in_view(rig, c) ? 1 : 0;
          tally(cls[k], reasons[k], truth, f[c], c, ds, i, state, k ? "overlap" : "separated");
          if (f[c].identity_ambiguous) {
            // Stand-in for tracking: the previous result, here the truth of this very state.
            vision::Features h;
            for (int o = 0; o < 2; ++o) {
              h.object[o].reliable = true;
              h.object[o].uv = Eigen::Vector2d(truth.x.u(o, c), truth.x.v(o, c));
              h.object[o].alpha_rad = truth.x.alpha(o, c);
            }
            tally(cls[2 + k], reasons[2 + k], truth, fx.extract(img[c], &h), c, ds, i, state,
                  k ? "overlap, hint" : "separated, hint");
          }
        }
      }
    }
    const sim::Camera& cam = rig.camera(0);
    std::printf("\ndownscale %g (%dx%d px, R = %.1f px), %d frames, mean extract time %.1f ms\n", ds,
                cam.width(), cam.height(), cfg.objects[0].radius_um * cam.px_per_um(), frames,
                1e3 * t_extract / frames);
    std::printf("  non-gross reliable results: mean/std and max|error|; last: std of du, dv with gross ones\n");
    std::printf("  %-9s %6s %7s %5s | %-17s %-17s %-19s %-17s | max|du| max|dv| max|da| max|dr| | std du,dv all\n",
                "class", "n", "unrel", "gross", "du mean/std px", "dv mean/std px", "da mean/std rad",
                "dr mean/std px");
    const char* names[4] = {"separated", "overlap", "sep+hint", "ovl+hint"};
    for (int k = 0; k < 4; ++k) {
      const Class& C = cls[k];
      std::printf("  %-9s %6d %6.1f%% %5d | %+7.3f %8.3f  %+7.3f %8.3f  %+8.5f %9.5f  %+7.3f %8.3f  | %7.2f %7.2f %7.4f %7.2f | %7.2f %7.2f\n",
                  names[k], C.total,
                  C.total ? 100.0 * C.unreliable / C.total : 0.0, C.gross, C.u.mean(), C.u.std(),
                  C.v.mean(), C.v.std(), C.a.mean(), C.a.std(), C.r.mean(), C.r.std(), C.u.mx, C.v.mx,
                  C.a.mx, C.r.mx, C.u_all.std(), C.v_all.std());
      for (const auto& [why, cnt] : reasons[k]) std::printf("      unreliable %4d x %s\n", cnt, why.c_str());
    }
  }
  return 0;
}
