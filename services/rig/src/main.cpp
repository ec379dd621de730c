/// neuroservo-rig: the simulated rig as a service. Publishes both camera frames of a step on
/// rig/frames and the exact ground truth on rig/truth; applies gateway/command.
///
/// Modes:
///  - lockstep: step k+1 is simulated only after the command for step k arrived (a safe-stop
///    command of any step counts as the command for k). Deterministic for a given seed. If no
///    command arrives within command_timeout_s, step k is published again (late joiners catch up).
///  - realtime: a fixed frame rate of 1/period_s; the latest command is applied, late commands are
///    late, but never older than max_command_age periods (the staleness bound,
///    sim/realtime_commands.hpp, where the rig is said to be the place for it): a command computed
///    for step j that arrives at step k > j + max_command_age is refused and the stages halt, and
///    a held drive is dropped (halt) when it grows that old before a newer command. Refused
///    commands and dropped drives are counted in the log lines and reported on the health topic
///    (warn while the loop is refused). Overruns (a step that took longer than its period) are
///    counted and logged. With no command for command_timeout_s the rig halts (zero drive) until
///    the next one. The ages of the drive commands taken are logged at the end.
///  A safe-stop command halts the stages (sim::Rig::halt: velocity zero at once), so nothing
///  coasts while an input of the loop is missing.
///
/// Start and goal: with a `scenario` section (sim/scenario.hpp keys, plus `episode`: which sample
/// of the seeded sequence), the objects start at the sampled start poses and the sampled goal is
/// published on task/goal; without one they start at rig.objects[*].initial and the goal is to
/// stay there. task/goal also carries s_T and tau_max (`task` section).
///
/// Episodes in a row (--episodes, for soaks: bench/soak): with a scenario, when an episode ends
/// (its goal held within the episode rules' tolerance for settle_steps steps, or after their
/// max_steps; the rules of --episode-rules, the episode monitor's file), the rig places the objects
/// at the next seeded episode's start, at rest, and publishes its goal on task/goal; the regions
/// take a new goal as they take the first. Each episode's end is logged (goal, steps, min r,
/// collisions) from the truth, as the monitor scores it.
///
/// Config keys: sim::load_rig_service_config (sim/rig_service.hpp), the reader `neuroservo eval`
/// uses for the same file.
#include <neuroservo/io/runtime.hpp>
#include <neuroservo/loop/episode_rules.hpp>
#include <neuroservo/msgs/convert.hpp>
#include <neuroservo/sim/realtime_commands.hpp>
#include <neuroservo/sim/rig_service.hpp>
#include <neuroservo/service/service.hpp>
#include <neuroservo/sim/render.hpp>
#include <neuroservo/sim/rig.hpp>
#include <neuroservo/sim/scenario.hpp>
#include <neuroservo/sim/truth_distance.hpp>
#include <yaml-cpp/yaml.h>

#include <spdlog/spdlog.h>

#include <cmath>
#include <functional>
#include <string>
#include <thread>

#include "rig_messages.hpp"

using namespace neuroservo;

int main(int argc, char** argv) {
  std::string mode_override;
  long long steps_override = -1;
  int wait_readers = 0;
  int wait_goal_readers = 0;
  long long episodes = 1;
  std::string episode_rules_file;
  return service::run(
      "rig",
      "Simulated microscope rig: two cylinders on two 5-axis manipulators under two cameras. "
      "Publishes rig/frames and rig/truth each step, applies gateway/command (lockstep, or real "
      "time with a staleness bound: a command more than max_command_age periods old is refused "
      "and the stages halt).",
      argc, argv,
      [&](CLI::App& app) {
        app.add_option("--mode", mode_override, "override config: lockstep or realtime")
            ->check(CLI::IsMember({"lockstep", "realtime"}));
        app.add_option("--steps", steps_override, "override config: steps to run (0: unlimited)")
            ->check(CLI::NonNegativeNumber);
        app.add_option("--wait-readers", wait_readers,
                       "before the first step, wait (up to 60 s) until this many readers of "
                       "rig/truth are matched, so observers see the episode from step 0")
            ->check(CLI::NonNegativeNumber);
        app.add_option("--wait-goal-readers", wait_goal_readers,
                       "before the first step, wait (up to 60 s) until this many readers of "
                       "task/goal are matched and have acknowledged the goal, so no region plans "
                       "step 0 without it")
            ->check(CLI::NonNegativeNumber);
        app.add_option("--episodes", episodes,
                       "episodes in a row (0: until stopped); after one ends the next seeded "
                       "episode starts (needs a scenario section)")
            ->check(CLI::NonNegativeNumber);
        app.add_option("--episode-rules", episode_rules_file,
                       "with --episodes: when an episode ends (the episode monitor's config file; "
                       "default: its default rules)")
            ->check(CLI::ExistingFile);
      },
      [&](service::Context& ctx) {
        sim::RigServiceConfig cfg = sim::load_rig_service_config(ctx.config);
        if (!mode_override.empty()) cfg.mode = mode_override;
        if (steps_override >= 0) cfg.steps = static_cast<std::uint64_t>(steps_override);
        if (episodes != 1 && !cfg.scenario)
          throw io::ConfigError(ctx.config.origin() +
                                ": --episodes needs a 'scenario' section (the seeded episodes)");
        loop::EpisodeRules rules;
        if (!episode_rules_file.empty()) {
          auto rc = io::ConfigReader::from_file(episode_rules_file);
          rules = loop::load_episode_monitor_config(rc).rules;
        }
        sim::Rig rig(cfg.rig);
        sim::Renderer renderer(cfg.rig.render);
        rig.set_closest_distance(sim::certified_closest_distance());
        // Start and goal poses.
        std::array<sim::Pose, 2> goal{rig.pose(0), rig.pose(1)};
        std::optional<sim::ScenarioSampler> sampler;
        std::uint64_t episode = cfg.episode;
        // Places the objects at the start of the sampler's next episode (at rest); its goal.
        auto start_episode = [&]() {
          const sim::Scenario sc = sampler->sample();
          rig.set_pose(0, sc.start[0]);
          rig.set_pose(1, sc.start[1]);
          goal = sc.goal;
          spdlog::info("scenario seed {} episode {}: {} (straight-path gap {:.0f} um)",
                       cfg.scenario->seed, episode, sc.crossing ? "crossing" : "not crossing",
                       sc.min_path_gap_um);
        };
        if (cfg.scenario) {
          sampler.emplace(cfg.rig, *cfg.scenario);
          sampler->set_closest_distance(sim::certified_closest_distance());
          for (std::uint64_t e = 0; e < cfg.episode; ++e) sampler->sample();
          start_episode();
        }
        msg::Goal goal_msg;
        task::StateX x_d;
        auto make_goal = [&]() {
          sim::Rig at_goal(cfg.rig);
          at_goal.set_pose(0, goal[0]);
          at_goal.set_pose(1, goal[1]);
          x_d = at_goal.state_x();
          goal_msg = msg::to_goal(x_d, cfg.task, msg::MessageHeader{});
        };
        make_goal();
        auto goal_writer = service::output<msg::Goal>(ctx, "goal");

        auto frames = service::output<msg::CameraPair>(ctx, "frames");
        auto truth = service::output<msg::RigTruth>(ctx, "truth");
        auto commands = service::input<msg::Command>(ctx, "command");
        const bool lockstep = cfg.mode == "lockstep";
        spdlog::info("mode {}, period {} s, {} steps, seed {}, frames {}x{} + {}x{}{}", cfg.mode,
                     cfg.period_s, cfg.steps == 0 ? std::string("unlimited") : std::to_string(cfg.steps),
                     cfg.seed, rig.camera(0).width(), rig.camera(0).height(),
                     rig.camera(1).width(), rig.camera(1).height(),
                     lockstep ? std::string()
                              : ", max command age " + std::to_string(cfg.max_command_age) +
                                    " periods");

        msg::CameraPair pair;
        sim::Drive last_drive = sim::Drive::Zero();
        auto publish = [&](std::uint64_t k) {
          const auto header = msg::make_header(k, ctx.source());
          truth.write(rig::to_message(rig.truth(), last_drive, header));
          if (cfg.frames) {
            pair.header(header);
            // The noise seed depends on the step, so a re-published step is the same frame.
            rig::fill_image(pair.camera1(), rig, 0, renderer.render(rig, 0, cfg.seed * 1000003u + k));
            rig::fill_image(pair.camera2(), rig, 1, renderer.render(rig, 1, cfg.seed * 1000003u + k));
            frames.write(pair);
          }
        };
        auto to_drive = [](const msg::Command& c) {
          sim::Drive tau = sim::Drive::Zero();
          if (c.mode() == msg::COMMAND_DRIVE) tau = msg::to_drive(c.tau());
          if (!tau.allFinite()) tau.setZero();  // the gateway never sends this; be safe anyway
          return tau;
        };
        // realtime: the staleness bound (lockstep takes only the command of its own step).
        sim::RealtimeCommands intake(cfg.max_command_age);

        goal_msg.header(msg::make_header(0, ctx.source()));
        goal_writer.write(goal_msg);
        // The waits before step 0 go in 50 ms slices, so SIGTERM/SIGINT ends them (readers on
        // other hosts may never come: a cut link).
        auto wait_sliced = [&](const std::function<bool(std::chrono::milliseconds)>& step,
                               std::chrono::steady_clock::time_point until) {
          while (!io::shutdown_requested()) {
            if (step(std::chrono::milliseconds(50))) return true;
            if (std::chrono::steady_clock::now() >= until) return false;
          }
          return false;
        };
        if (wait_goal_readers > 0) {
          spdlog::info("waiting for {} task/goal readers to hold the goal", wait_goal_readers);
          const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
          const bool held =
              wait_sliced([&](auto t) { return goal_writer.wait_for_matched(wait_goal_readers, t); },
                          until) &&
              wait_sliced([&](auto t) { return goal_writer.wait_for_acknowledgments(t); }, until);
          if (io::shutdown_requested()) {
            spdlog::info("stopped before step 0");
            return 0;
          }
          if (!held) {
            spdlog::warn("only {} of {} task/goal readers hold the goal after 60 s: starting anyway",
                         goal_writer.matched(), wait_goal_readers);
          }
        }
        if (wait_readers > 0) {
          spdlog::info("waiting for {} rig/truth readers", wait_readers);
          const bool matched =
              wait_sliced([&](auto t) { return truth.wait_for_matched(wait_readers, t); },
                          std::chrono::steady_clock::now() + std::chrono::seconds(60));
          if (io::shutdown_requested()) {
            spdlog::info("stopped before step 0");
            return 0;
          }
          if (!matched) {
            spdlog::warn("only {} of {} rig/truth readers after 60 s: starting anyway",
                         truth.matched(), wait_readers);
          }
        }
        ctx.health().report(msg::HEALTH_OK, "running " + cfg.mode);
        std::uint64_t k = 0, overruns = 0, republished = 0, safe_stops = 0, watchdog_halts = 0;
        // The current episode, scored as the episode monitor scores it (loop::EpisodeRules).
        std::uint64_t done_episodes = 0, goals = 0, all_collisions = 0, episode_start = 0,
                      in_tol = 0, collisions = 0;
        double r_min = INFINITY;
        bool halt = false;
        auto last_command = std::chrono::steady_clock::now();
        publish(k);
        auto next = std::chrono::steady_clock::now();
        const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
            std::chrono::duration<double>(cfg.period_s));
        while (!io::shutdown_requested() && (cfg.steps == 0 || k < cfg.steps)) {
          if (lockstep) {
            std::optional<msg::Command> cmd;
            const auto timeout = std::chrono::duration<double>(cfg.command_timeout_s);
            const auto until = std::chrono::steady_clock::now() + timeout;
            while (!io::shutdown_requested() && std::chrono::steady_clock::now() < until) {
              auto c = commands.wait_take(std::chrono::milliseconds(20));
              if (!c) continue;
              if (c->mode() == msg::COMMAND_SAFE_STOP || c->header().step() == k) {
                if (c->mode() == msg::COMMAND_SAFE_STOP && c->header().step() < episode_start)
                  continue;  // a safe stop of the last episode's steps
                cmd = std::move(c);
                break;
              }
              // Stale command for an earlier step: drop it.
            }
            if (io::shutdown_requested()) break;
            if (!cmd) {
              ++republished;
              spdlog::debug("no command for step {} after {} s: publishing it again", k,
                            cfg.command_timeout_s);
              publish(k);
              continue;
            }
            halt = cmd->mode() == msg::COMMAND_SAFE_STOP;
            if (halt) ++safe_stops;
            last_drive = to_drive(*cmd);
          } else {
            next += period;
            const auto now = std::chrono::steady_clock::now();
            if (now > next) {
              ++overruns;
              next = now;  // do not try to catch up: a real rig's frames are simply late
            } else if (io::sleep_or_shutdown(next - now)) {
              break;
            }
            std::uint64_t refused_now = 0;
            while (auto c = commands.take()) {
              if (c->header().step() < episode_start) continue;  // the last episode's
              const bool stop = c->mode() == msg::COMMAND_SAFE_STOP;
              const sim::TimedCommand tc{c->header().step(), stop,
                                         stop ? sim::Drive::Zero() : to_drive(*c)};
              const auto taken = intake.take(k, tc);
              if (taken == sim::RealtimeCommands::Taken::Refused) {
                ++refused_now;
                spdlog::debug("step {}: command of step {} refused ({} periods old, bound {})", k,
                              c->header().step(), k - c->header().step(), cfg.max_command_age);
              }
              last_command = std::chrono::steady_clock::now();
            }
            // The rig's own watchdog: with no command for command_timeout_s (the gateway gone),
            // the rig halts. (A drive held that long has already aged out: the watchdog counts
            // a halt only when the bound is that wide.)
            if (std::chrono::steady_clock::now() - last_command >
                std::chrono::duration<double>(cfg.command_timeout_s)) {
              if (intake.stop()) {
                spdlog::warn("no command for {} s: halting", cfg.command_timeout_s);
                ++watchdog_halts;
              }
            }
            const std::uint64_t aged_before = intake.aged_out();
            const auto apply = intake.apply(k);
            last_drive = apply.tau;
            halt = apply.halt;
            safe_stops = intake.safe_stops();
            // Health: warn while the bound stops the loop, ok again at the first fresh drive.
            if (refused_now > 0 || intake.aged_out() > aged_before)
              ctx.health().report(msg::HEALTH_WARN,
                                  "stale commands: halted (bound " +
                                      std::to_string(cfg.max_command_age) + " periods)",
                                  k);
            else if (!apply.tau.isZero())
              ctx.health().report(msg::HEALTH_OK, "running " + cfg.mode, k);
          }
          // A safe stop halts the stages at once; a zero drive alone lets them coast.
          if (halt) rig.halt();
          halt = false;
          rig.step(last_drive, cfg.period_s);
          ++k;
          publish(k);
          // The counters too, so a long run (bench/soak) can be followed from the log.
          if (k % 100 == 0)
            spdlog::info("step {}: {} safe-stop commands, {} re-published, {} overruns, {} "
                         "watchdog halts, {} stale commands refused, {} stale drives dropped", k,
                         safe_stops, republished, overruns, watchdog_halts, intake.refused(),
                         intake.aged_out());
          if (episodes == 1) continue;
          const sim::Truth t = rig.truth();
          if (t.closest) {
            r_min = std::min(r_min, t.closest->r);
            if (t.closest->overlap || t.closest->r <= 0.0) ++collisions;
          }
          const auto [e_px, e_rad] = loop::goal_error(t.x, x_d);
          in_tol = rules.within_tolerance(e_px, e_rad) ? in_tol + 1 : 0;
          const bool reached = in_tol >= static_cast<std::uint64_t>(rules.settle_steps);
          if (!reached && k - episode_start < static_cast<std::uint64_t>(rules.max_steps)) continue;
          ++done_episodes;
          goals += reached ? 1 : 0;
          all_collisions += collisions;
          spdlog::info("episode {} ended at step {}: goal {}, {} steps, min r {:.1f} um, {} "
                       "collisions ({} episodes, {} goals so far)",
                       episode, k, reached ? "reached" : "NOT reached", k - episode_start, r_min,
                       collisions, done_episodes, goals);
          if (episodes > 0 && done_episodes >= static_cast<std::uint64_t>(episodes)) break;
          ++episode;
          start_episode();
          make_goal();
          // The new episode's first step gets a new number, so every command computed from the
          // old episode (steps < episode_start) is told apart and dropped.
          last_drive.setZero();
          ++k;
          episode_start = k;
          intake.restart(k);
          goal_msg.header(msg::make_header(k, ctx.source()));
          goal_writer.write(goal_msg);
          in_tol = collisions = 0;
          r_min = INFINITY;
          publish(k);
        }
        spdlog::info("done: {} steps, {} safe-stop commands, {} re-published, {} overruns, {} "
                     "watchdog halts, {} stale commands refused, {} stale drives dropped", k,
                     safe_stops, republished, overruns, watchdog_halts, intake.refused(),
                     intake.aged_out());
        if (!lockstep) {
          std::string ages;
          for (std::size_t a = 0; a < intake.ages().size(); ++a)
            ages += (a ? ", " : "") + std::to_string(a) +
                    (a + 1 == intake.ages().size() ? "+" : "") + ": " +
                    std::to_string(intake.ages()[a]);
          spdlog::info("drive command ages on arrival [periods]: {} (bound {})", ages,
                       cfg.max_command_age);
        }
        if (episodes != 1)
          spdlog::info("episodes: {} ended, {} goals reached, {} collision steps", done_episodes,
                       goals, all_collisions);
        // Give reliable readers a moment to fetch the last samples before the writers go.
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
        return 0;
      });
}
