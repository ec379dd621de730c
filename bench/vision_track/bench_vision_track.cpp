/// bench_vision_track: how V1's teacher (regions::VisualCortexTeacher) fares along the
/// trajectories the teacher loop really drives, where the two silhouettes pass each other.
///
/// Per episode (sim::ScenarioSampler, --seed, episodes --first.. in the rig service's order) the
/// declared loop runs in-process (evaluation::InProcessLoop, the loop `neuroservo eval` and
/// `neuroservo dataset` run: the teacher regions, drive through the gateway's rules).
/// --perception truth (default) drives on the exact features and distance, and a V1 observer (built
/// by regions/backends.hpp like any V1) runs on both rendered frames (sim::Renderer,
/// --downscale), so every V1 result is compared with the truth on the same trajectory;
/// --perception vision closes the loop through V1 (x and valid flags from V1, s from VH on V1's
/// x), to see whether the goal is reached. The goal error is the episode rules' (max over the
/// position entries, loop/episode_rules.hpp).
///
/// Counted per episode: steps with any view invalid, the longest invalid run per view (a1, a2,
/// b1, b2), gross errors (a view marked valid but > --gross-px full-resolution px or
/// > --gross-rad from the truth; "swaps" are gross ones nearer the other object's truth), the std
/// of the non-gross valid errors (full-res px, rad), and the final |x_d − x| (true x, px of the
/// frames) and the smallest true gap.
#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "neuroservo/control/gains.hpp"
#include "neuroservo/evaluation/closed_loop.hpp"
#include "neuroservo/evaluation/exact_calibration.hpp"
#include "neuroservo/gateway/config.hpp"
#include "neuroservo/io/config.hpp"
#include "neuroservo/io/home.hpp"
#include "neuroservo/loop/episode_rules.hpp"
#include "neuroservo/regions/backends.hpp"
#include "neuroservo/regions/calibration.hpp"
#include "neuroservo/regions/visual_cortex.hpp"
#include "neuroservo/sim/render.hpp"
#include "neuroservo/sim/rig.hpp"
#include "neuroservo/sim/rig_service.hpp"
#include "neuroservo/sim/scenario.hpp"
#include "neuroservo/sim/truth_distance.hpp"

using namespace neuroservo;

namespace {

constexpr int kMembers = 3, kHorizon = 3;
const char* const kView[4] = {"a1", "a2", "b1", "b2"};

struct Stats {
  int steps = 0, any_invalid = 0, gross = 0, swaps = 0, valid_n = 0;
  std::array<int, 4> invalid{}, longest{}, run{};
  double s_du = 0, s_du2 = 0, s_dv = 0, s_dv2 = 0, s_da = 0, s_da2 = 0;
  double max_invalid_err = 0;  // largest error of an invalid view's estimate [full-res px]
  double final_goal_px = NAN, min_gap = INFINITY;
  bool collided = false;
  int reached_step = -1;
  void add(double du, double dv, double da) {
    ++valid_n;
    s_du += du, s_du2 += du * du, s_dv += dv, s_dv2 += dv * dv, s_da += da, s_da2 += da * da;
  }
  static double sd(double s, double s2, int n) {
    return n > 1 ? std::sqrt(std::max(0.0, (s2 - s * s / n) / (n - 1))) : NAN;
  }
};

double goal_error_px(const sim::StateX& x, const sim::StateX& xd) { return loop::goal_error(x, xd).first; }

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"V1 teacher along teacher-loop trajectories of seeded scenarios"};
  std::uint64_t seed = 1;
  int first = 0, episodes = 10, steps = 300, verbose_episode = -1;
  double downscale = 4.0, gross_px = 5.0, gross_rad = 0.05, end_face_clear = -1,
         goal_px = loop::EpisodeRules{}.goal_tolerance_px;
  std::string gains_file = io::resolve_data("config/control/gains.yaml"), perception = "truth";
  std::string gateway_file = io::resolve_data("deploy/config/teacher/gateway.yaml");
  std::string rig_file = io::resolve_data("deploy/config/teacher/rig.yaml");
  app.add_option("--seed", seed, "scenario seed (sim::SamplerConfig.seed)");
  app.add_option("--first", first, "first episode index")->check(CLI::NonNegativeNumber);
  app.add_option("-n,--episodes", episodes, "episodes")->check(CLI::PositiveNumber);
  app.add_option("--steps", steps, "control steps per episode")->check(CLI::PositiveNumber);
  app.add_option("--downscale", downscale, "camera downscale (teacher loop: 4)")->check(CLI::Range(1.0, 64.0));
  app.add_option("--gains", gains_file, "control gains YAML")->capture_default_str();
  app.add_option("--rig", rig_file, "rig service config whose task (s_T, tau_max) the loop uses")
      ->capture_default_str();
  app.add_option("--gateway", gateway_file, "gateway config (its per-axis bound applies)")
      ->capture_default_str();
  app.add_option("--perception", perception, "truth: drive on exact features; vision: through V1")
      ->check(CLI::IsMember({"truth", "vision"}));
  app.add_option("--end-face-clear", end_face_clear,
                 "SamplerConfig.end_face_clear_px (default: the sampler's default)");
  int held_conflict = 0;
  double held_agree = 1.5;
  app.add_option("--held-conflict", held_conflict, "V1 Params.held_conflict_use_held (1) or unreliable (0)");
  app.add_option("--held-agree", held_agree, "V1 Params.held_agreement_px (0 = off)");
  std::string cal_file;
  app.add_option("--calibration", cal_file, "calibration YAML the regions use (default: the simulator's exact model)");
  app.add_option("--gross-px", gross_px, "gross error threshold [full-res px]");
  app.add_option("--gross-rad", gross_rad, "gross angle error threshold [rad]");
  app.add_option("--goal-px", goal_px,
                 "goal reached when every position entry of |x_d − x| <= this [frame px]");
  app.add_option("--verbose-episode", verbose_episode, "print every step of this episode");
  std::string dump_dir;
  app.add_option("--dump", dump_dir, "with --verbose-episode: write its frames as PNG here");
  CLI11_PARSE(app, argc, argv);

  const control::ControlGains g = control::load_gains(gains_file);
  io::ConfigReader rig_reader = io::ConfigReader::from_file(rig_file);
  const task::TaskParams task = sim::load_rig_service_config(rig_reader).task;
  sim::RigConfig rig_cfg;
  for (auto& c : rig_cfg.cameras) c.downscale = downscale;
  sim::Rig rig(rig_cfg);
  regions::Calibration cal = evaluation::exact_calibration(rig);
  io::ConfigReader gateway_reader = io::ConfigReader::from_file(gateway_file);
  const gateway::Drive axis_max = gateway::load_params(gateway_reader).axis_max;
  if (!cal_file.empty()) cal = regions::load_calibration(cal_file);
  sim::SamplerConfig sc_cfg;
  sc_cfg.seed = seed;
  sc_cfg.s_T_um = task.s_T;
  sc_cfg.image_margin_px = 160.0 / downscale;
  if (end_face_clear >= 0) sc_cfg.end_face_clear_px = end_face_clear;
  sim::ScenarioSampler sampler(rig_cfg, sc_cfg);
  sampler.set_closest_distance(sim::certified_closest_distance());
  for (int e = 0; e < first; ++e) sampler.sample();

  sim::Renderer renderer(rig_cfg.render);
  cv::Mat f1, f2;
  std::printf("bench_vision_track: seed %llu, episodes %d..%d, %d steps, downscale %g, perception %s, "
              "end_face_clear_px %g\n",
              (unsigned long long)seed, first, first + episodes - 1, steps, downscale, perception.c_str(),
              sc_cfg.end_face_clear_px);
  std::printf("  gross: valid but > %g full-res px or > %g rad from truth; errors in full-res px\n",
              gross_px, gross_rad);
  std::printf("%4s %5s %6s | %5s %5s %5s %5s | %5s %5s %5s %5s | %5s %5s | %6s %6s %7s | %7s %7s %6s %4s\n", "ep",
              "cross", "anyInv", "inv" "a1", "a2", "b1", "b2", "run" "a1", "a2", "b1", "b2", "gross",
              "swap", "sd_du", "sd_dv", "sd_da", "maxInvE", "goal_px", "minGap", "hit");
  Stats total;
  int reached = 0, collided = 0;
  for (int ep = first; ep < first + episodes; ++ep) {
    const sim::Scenario sc = sampler.sample();
    evaluation::LoopConfig lc;
    lc.rig = rig_cfg;
    lc.calibration = cal;
    lc.gains = g;
    lc.period_s = g.dt;
    lc.task = task;
    lc.axis_max = axis_max;
    lc.v1.held_conflict_use_held = held_conflict != 0;
    lc.v1.held_agreement_px = held_agree;
    lc.predictor.horizon = kHorizon;
    lc.summary.horizon = kHorizon;
    lc.summary.expected_members = kMembers;
    lc.render_seed = seed * 1000003ull + ep * 10007ull;  // one noise sequence per episode
    lc.record_trace = false;
    const bool vision = perception == "vision";
    evaluation::InProcessLoop loop(lc, evaluation::Controller::predictive,
                                   vision ? evaluation::Perception::vision
                                          : evaluation::Perception::truth);
    loop.start(sc);
    const sim::StateX x_d = loop.goal();
    // With --perception truth, V1 observes the trajectory without steering it.
    std::unique_ptr<regions::PrimaryVisualCortex> observer;
    if (!vision) {
      regions::VisualCortexServiceConfig teacher;  // backend: teacher
      teacher.calibration = cal;
      teacher.params = lc.v1;
      observer = regions::make_primary_visual_cortex(teacher);
    }
    Stats st;
    for (int k = 0; k < steps; ++k) {
      const evaluation::LoopStep& ls = loop.decide();
      const sim::Truth& t = ls.truth;
      if (!t.x.allFinite()) break;
      regions::VisualState vs = ls.seen;
      if (observer) {
        const std::uint64_t noise = lc.render_seed * 1000003u + static_cast<std::uint64_t>(k);
        renderer.render(loop.rig(), 0, noise, f1);
        renderer.render(loop.rig(), 1, noise, f2);
        vs = observer->step(static_cast<std::uint64_t>(k), f1, f2);
      }
      const auto* v1 = dynamic_cast<const regions::VisualCortexTeacher*>(
          observer ? observer.get() : loop.v1());
      ++st.steps;
      bool any = false;
      std::string line;
      for (int o = 0; o < task::kObjects; ++o) for (int c = 0; c < task::kCameras; ++c) {
        const int i = task::view(o, c);
        const Eigen::Vector2d uv = vs.x.uv(o, c), tuv = t.x.uv(o, c), ouv = t.x.uv(1 - o, c);
        const double a = vs.x.alpha(o, c), ta = t.x.alpha(o, c);
        const double e_uv = (uv - tuv).norm() * downscale;
        const double e_a = std::abs(std::remainder(a - ta, 2 * M_PI));
        char buf[96];
        std::snprintf(buf, sizeof buf, " %s:%c%6.1f/%5.3f", kView[i], vs.valid[i] ? 'V' : '-',
                      std::isfinite(e_uv) ? e_uv : -1.0, std::isfinite(e_a) ? e_a : -1.0);
        line += buf;
        if (!vs.valid[i]) {
          any = true;
          ++st.invalid[i];
          st.longest[i] = std::max(st.longest[i], ++st.run[i]);
          if (std::isfinite(e_uv)) st.max_invalid_err = std::max(st.max_invalid_err, e_uv);
          continue;
        }
        st.run[i] = 0;
        if (!(e_uv <= gross_px) || !(e_a <= gross_rad)) {
          ++st.gross;
          if ((uv - ouv).norm() < (uv - tuv).norm()) ++st.swaps;
        } else {
          st.add((uv - tuv).x() * downscale, (uv - tuv).y() * downscale, std::remainder(a - ta, 2 * M_PI));
        }
      }
      st.any_invalid += any;
      if (t.closest) {
        st.min_gap = std::min(st.min_gap, t.closest->r);
        st.collided = st.collided || t.closest->overlap;
      }
      st.final_goal_px = goal_error_px(t.x, x_d);
      if (st.reached_step < 0 && st.final_goal_px <= goal_px) st.reached_step = k;
      if (ep == verbose_episode) {
        if (!dump_dir.empty()) {
          cv::Mat d1 = f1, d2 = f2;
          if (d1.empty()) {  // --perception vision: the loop rendered its own; render this pose
            const std::uint64_t noise = lc.render_seed * 1000003u + static_cast<std::uint64_t>(k);
            renderer.render(loop.rig(), 0, noise, d1);
            renderer.render(loop.rig(), 1, noise, d2);
          }
          cv::imwrite(dump_dir + "/k" + std::to_string(k) + "_c1.png", d1);
          cv::imwrite(dump_dir + "/k" + std::to_string(k) + "_c2.png", d2);
        }
        std::printf("  k %3d goal %7.2f gap %7.1f%s\n", k, st.final_goal_px,
                    t.closest ? t.closest->r : -1.0, line.c_str());
        for (int c = 0; c < 2; ++c) {
          if (!v1) break;
          const auto& lf = v1->last_features()[c];
          if (!lf) continue;
          for (int o = 0; o < 2; ++o) {
            const auto& of = lf->object[o];
            const Eigen::Vector2d tuv = t.x.uv(o, c);
            std::printf("      cam%d %c: raw (%.1f %.1f %.3f) truth (%.1f %.1f %.3f) %s err %.1f px %.3f rad%s %s\n",
                        c + 1, "ab"[o], of.uv.x(), of.uv.y(), of.alpha_rad, tuv.x(), tuv.y(),
                        t.x.alpha(o, c), of.reliable ? "reliable" : "unreliable", (of.uv - tuv).norm() * downscale,
                        std::abs(std::remainder(of.alpha_rad - t.x.alpha(o, c), 2 * M_PI)),
                        lf->identity_ambiguous ? " (ambiguous)" : "", of.reason.c_str());
          }
        }
      }

      loop.advance();
    }
    reached += st.reached_step >= 0 && st.final_goal_px <= goal_px;
    collided += st.collided;
    std::printf("%4d %5d %6d | %5d %5d %5d %5d | %5d %5d %5d %5d | %5d %5d | %6.3f %6.3f %7.4f | %7.1f %7.2f %6.0f %4d\n",
                ep, int(sc.crossing), st.any_invalid, st.invalid[0], st.invalid[1], st.invalid[2],
                st.invalid[3], st.longest[0], st.longest[1], st.longest[2], st.longest[3], st.gross,
                st.swaps, Stats::sd(st.s_du, st.s_du2, st.valid_n), Stats::sd(st.s_dv, st.s_dv2, st.valid_n),
                Stats::sd(st.s_da, st.s_da2, st.valid_n), st.max_invalid_err, st.final_goal_px,
                st.min_gap, st.reached_step);
    std::fflush(stdout);
    total.steps += st.steps;
    total.any_invalid += st.any_invalid;
    total.gross += st.gross;
    total.swaps += st.swaps;
    for (int i = 0; i < 4; ++i) {
      total.invalid[i] += st.invalid[i];
      total.longest[i] = std::max(total.longest[i], st.longest[i]);
    }
    total.valid_n += st.valid_n;
    total.s_du += st.s_du, total.s_du2 += st.s_du2, total.s_dv += st.s_dv, total.s_dv2 += st.s_dv2;
    total.s_da += st.s_da, total.s_da2 += st.s_da2;
    total.max_invalid_err = std::max(total.max_invalid_err, st.max_invalid_err);
  }
  std::printf("all: %d steps, any view invalid %d (%.1f %%), invalid a1 %d a2 %d b1 %d b2 %d, longest run "
              "a1 %d a2 %d b1 %d b2 %d, gross %d (swaps %d), sd du %.3f dv %.3f px da %.4f rad, max "
              "invalid-estimate error %.1f px; goal reached (<= %g px, kept to the end) %d/%d, collided %d\n",
              total.steps, total.any_invalid, 100.0 * total.any_invalid / std::max(total.steps, 1),
              total.invalid[0], total.invalid[1], total.invalid[2], total.invalid[3], total.longest[0],
              total.longest[1], total.longest[2], total.longest[3], total.gross, total.swaps,
              Stats::sd(total.s_du, total.s_du2, total.valid_n), Stats::sd(total.s_dv, total.s_dv2, total.valid_n),
              Stats::sd(total.s_da, total.s_da2, total.valid_n), total.max_invalid_err, goal_px, reached,
              episodes, collided);
  return 0;
}
