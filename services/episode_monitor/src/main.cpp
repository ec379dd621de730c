/// neuroservo-episode-monitor: watches one closed-loop episode from rig/truth and task/goal (it is
/// an evaluation tool: it reads ground truth, which no brain region may) and ends it: when the
/// goal is reached (every image position within goal_tolerance_px and every image angle within
/// goal_tolerance_rad of x_d, for settle_steps steps in a row) or after max_steps. Prints a
/// summary (steps, goal reached, final |x_d − x| in px, min distance r, steps inside s_T,
/// collisions) and exits 0 when the goal was reached without collision, else 1. As the launch's
/// `main` service, its exit ends the launch.
///
/// Config keys: loop::load_episode_monitor_config (loop/episode_rules.hpp), the rules
/// `neuroservo eval` scores with.
#include <neuroservo/loop/episode_rules.hpp>
#include <neuroservo/io/runtime.hpp>
#include <neuroservo/msgs/convert.hpp>
#include <neuroservo/service/service.hpp>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <Eigen/Core>
#include <cmath>
#include <algorithm>
#include <fstream>
#include <iostream>
#include <mutex>
#include <vector>

using namespace neuroservo;

int main(int argc, char** argv) {
  long long max_steps_override = -1;
  return service::run(
      "episode_monitor",
      "Ends a closed-loop episode when the goal is reached or after max_steps, and prints its "
      "summary (from rig/truth: steps, goal error, min distance, collisions).",
      argc, argv,
      [&](CLI::App& app) {
        app.add_option("--max-steps", max_steps_override, "override config: max_steps (> 0)")
            ->check(CLI::PositiveNumber);
      },
      [&](service::Context& ctx) {
        auto& cfg = ctx.config;
        const loop::EpisodeMonitorConfig mc = loop::load_episode_monitor_config(cfg);
        const loop::EpisodeRules& rules = mc.rules;
        const std::string& summary_file = mc.summary;
        const std::uint64_t max_steps = static_cast<std::uint64_t>(
            max_steps_override > 0 ? max_steps_override : rules.max_steps);

        std::mutex mutex;
        std::optional<task::StateX> goal;
        double s_T = 400.0;
        auto goal_reader = service::input<msg::Goal>(
            ctx, "goal", [&](const msg::Goal& g, const dds::SampleMeta&) {
              std::lock_guard lock(mutex);
              goal = msg::to_state(g.x_d());
              s_T = g.s_T();
            });
        auto truth = service::input<msg::RigTruth>(ctx, "truth");

        std::optional<std::uint64_t> first, last;
        // The loop's step time: the rig's stamps of consecutive rig/truth steps (one clock, the
        // rig's, so it holds across hosts too).
        std::vector<double> step_ms;
        std::int64_t last_stamp_ns = 0;
        std::uint64_t steps = 0, inside = 0, collisions = 0, in_tol = 0;
        double r_min = INFINITY, r_start = NAN, err_px = NAN, err_rad = NAN, err_px0 = NAN;
        bool reached = false;
        ctx.health().report(msg::HEALTH_OK, "watching");
        while (!io::shutdown_requested()) {
          auto t = truth.wait_take(std::chrono::milliseconds(50));
          if (!t) continue;
          const std::uint64_t k = t->header().step();
          if (last && k <= *last) continue;  // re-published or stale
          if (!first) first = k;
          if (last && k == *last + 1 && last_stamp_ns > 0)
            step_ms.push_back((t->header().stamp_ns() - last_stamp_ns) * 1e-6);
          last_stamp_ns = t->header().stamp_ns();
          last = k;
          std::optional<task::StateX> xd;
          {
            std::lock_guard lock(mutex);
            xd = goal;
          }
          if (t->distance_valid()) {
            if (std::isnan(r_start)) r_start = t->r();
            r_min = std::min(r_min, t->r());
            if (t->r() <= s_T) ++inside;
            if (t->overlap() || t->r() <= 0.0) ++collisions;
          }
          if (xd) {
            const auto [e_px, e_rad] = loop::goal_error(msg::to_state(t->x()), *xd);
            if (std::isnan(err_px0)) err_px0 = e_px;
            err_px = e_px;
            err_rad = e_rad;
            in_tol = rules.within_tolerance(e_px, e_rad) ? in_tol + 1 : 0;
            if (in_tol >= static_cast<std::uint64_t>(rules.settle_steps)) reached = true;
          }
          steps = k - *first;
          if (reached || steps >= max_steps) break;
        }
        nlohmann::json j;
        j["steps"] = steps;
        j["goal_reached"] = reached;
        j["goal_error_px_start"] = std::isnan(err_px0) ? nlohmann::json(nullptr) : nlohmann::json(err_px0);
        j["goal_error_px"] = std::isnan(err_px) ? nlohmann::json(nullptr) : nlohmann::json(err_px);
        j["goal_error_rad"] = std::isnan(err_rad) ? nlohmann::json(nullptr) : nlohmann::json(err_rad);
        j["r_start_um"] = std::isnan(r_start) ? nlohmann::json(nullptr) : nlohmann::json(r_start);
        j["r_min_um"] = std::isfinite(r_min) ? nlohmann::json(r_min) : nlohmann::json(nullptr);
        j["s_T_um"] = s_T;
        j["steps_inside_s_T"] = inside;
        j["collisions"] = collisions;
        auto percentile = [&](double q) -> nlohmann::json {
          if (step_ms.empty()) return nullptr;
          std::vector<double> v = step_ms;
          const auto i = static_cast<std::size_t>(q / 100.0 * static_cast<double>(v.size() - 1) + 0.5);
          std::nth_element(v.begin(), v.begin() + static_cast<long>(i), v.end());
          return v[i];
        };
        j["step_ms_p50"] = percentile(50);
        j["step_ms_p99"] = percentile(99);
        std::cout << "episode summary: " << j.dump() << std::endl;
        std::cout << "  steps " << steps << ", goal " << (reached ? "reached" : "NOT reached")
                  << ", max |x_d - x| " << err_px0 << " -> " << err_px << " px (angles " << err_rad
                  << " rad), min r " << r_min << " um (s_T " << s_T << "), steps inside s_T "
                  << inside << ", collisions " << collisions << std::endl;
        if (!summary_file.empty()) std::ofstream(summary_file) << j.dump(2) << "\n";
        return reached && collisions == 0 ? 0 : 1;
      });
}
