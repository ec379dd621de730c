/// neuroservo-pfc_plan: PFC planning as a service. v1/state + task/goal + pfc/prediction →
/// pfc/torque (τ_p), with the backend its config chooses (regions/backends.hpp; teacher:
/// eqs. 16–19; snn: regions/planning_snn.hpp). For each
/// state of step k it uses the prediction summary of step k if that arrives within deadline_s,
/// else plans without prediction (attraction only) and says so in health; so it answers every
/// step exactly once (the gateway waits for pfc/torque of every step) and a re-published step
/// again. Until task/goal arrives, the goal is the current state (hold still).
///
/// Config keys: regions::load_planning_config (regions/service_config.hpp), the reader
/// `neuroservo eval` uses for the same file.
#include <neuroservo/io/runtime.hpp>
#include <neuroservo/msgs/convert.hpp>
#include <neuroservo/regions/backends.hpp>
#include <neuroservo/service/service.hpp>

#include <spdlog/spdlog.h>

#include <map>
#include <mutex>
#include <thread>

using namespace neuroservo;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  return service::run(
      "pfc_plan",
      "PFC planning (teacher backend: attraction eq. 16 + predictive repulsion eqs. 17-18, "
      "saturated eq. 19; snn backend: three trained subnetworks for the same terms, model: "
      "FILE with {subnet}, regions/planning_snn.hpp): v1/state + task/goal + pfc/prediction -> "
      "pfc/torque.",
      argc, argv, nullptr, [](service::Context& ctx) {
        auto& cfg = ctx.config;
        const regions::PlanningServiceConfig pc = regions::load_planning_config(cfg);
        const auto planner = regions::make_planning(pc);
        const auto deadline = std::chrono::duration_cast<Clock::duration>(
            std::chrono::duration<double>(pc.deadline_s));

        std::mutex mutex;
        std::optional<task::StateX> goal;
        struct Pending {
          task::StateX x;
          task::ViewFlags views{};
          bool valid;
          Clock::time_point until;
        };
        std::map<std::uint64_t, Pending> pending;
        std::map<std::uint64_t, regions::SummaryOut> summaries;
        std::uint64_t planned = 0, without_prediction = 0, invalid = 0;
        auto writer = service::output<msg::Torque>(ctx, "torque");
        service::ShadowReporter shadow(ctx, *planner);  // shadow: teacher (regions/shadow.hpp)

        auto plan = [&](std::uint64_t k, const Pending& st,
                        const regions::SummaryOut* summary) {  // under mutex
          msg::Torque out = msg::to_torque(task::Drive::zero(), false, msg::make_header(k, ctx.source()));
          if (!st.valid) {
            ++invalid;
            ctx.health().report(msg::HEALTH_WARN, "state not finite: zero drive", k);
          } else {
            const task::StateX x_d = goal ? *goal : st.x;
            std::optional<regions::SummaryOut> s;
            if (summary) s = *summary;
            const auto r = planner->step(k, st.x, x_d, s, st.views);
            shadow.publish();
            out = msg::to_torque(r.tau_p, true, msg::make_header(k, ctx.source()));
            const regions::Planning::Status status = planner->status();
            if (!goal) {
              ctx.health().report(msg::HEALTH_WARN, "no task/goal yet: holding still", k);
            } else if (status.retreating) {
              ctx.health().report(msg::HEALTH_WARN,
                                  "an object seen by no camera too long: retreating from the "
                                  "other to see them again",
                                  k);
            } else if (status.suspended[0] || status.suspended[1]) {
              ctx.health().report(msg::HEALTH_WARN,
                                  "object blind too long (v1 views unreliable): attraction "
                                  "suspended",
                                  k);
            } else if (!summary) {
              ++without_prediction;
              ctx.health().report(msg::HEALTH_WARN,
                                  "planned without prediction (pfc/prediction missed its deadline)",
                                  k);
            } else {
              ctx.health().report(msg::HEALTH_OK, "planning with prediction", k);
            }
          }
          writer.write(out);
          ++planned;
        };

        auto goal_reader = service::input<msg::Goal>(
            ctx, "goal", [&](const msg::Goal& g, const dds::SampleMeta&) {
              std::lock_guard lock(mutex);
              try {
                planner->set_task(msg::task_of(g));
                goal = msg::to_state(g.x_d());
                spdlog::info("goal received (s_T {} um, tau_max {})", g.s_T(), g.tau_max());
              } catch (const std::invalid_argument& e) {
                ctx.health().report(msg::HEALTH_ERROR, std::string("bad task/goal: ") + e.what());
              }
            });
        auto summary_reader = service::input<msg::PredictionSummary>(
            ctx, "summary", [&](const msg::PredictionSummary& m, const dds::SampleMeta&) {
              const regions::SummaryOut s = msg::from_message(m);
              std::lock_guard lock(mutex);
              summaries[s.step] = s;
              while (summaries.size() > 32) summaries.erase(summaries.begin());
              auto it = pending.find(s.step);
              if (it != pending.end()) {
                plan(s.step, it->second, &summaries[s.step]);
                pending.erase(it);
              }
            });
        auto state_reader = service::input<msg::ObjectState>(
            ctx, "state", [&](const msg::ObjectState& m, const dds::SampleMeta&) {
              Pending st;
              const regions::VisualState v = msg::from_message(m);
              st.x = v.x;
              st.valid = st.x.allFinite();
              st.views = v.valid;
              st.until = Clock::now() + deadline;
              const std::uint64_t k = m.header().step();
              std::lock_guard lock(mutex);
              auto it = summaries.find(k);
              if (it != summaries.end() || !st.valid) {
                plan(k, st, it != summaries.end() ? &it->second : nullptr);
              } else {
                pending[k] = st;
              }
            });
        ctx.health().report(msg::HEALTH_OK, "waiting for v1/state");
        while (!io::shutdown_requested()) {
          {
            std::lock_guard lock(mutex);
            const auto now = Clock::now();
            for (auto it = pending.begin(); it != pending.end();) {
              if (now >= it->second.until) {
                plan(it->first, it->second, nullptr);
                it = pending.erase(it);
              } else {
                ++it;
              }
            }
          }
          std::this_thread::sleep_for(std::chrono::milliseconds(2));
        }
        spdlog::info("planned {} steps ({} without prediction, {} with an invalid state)", planned,
                     without_prediction, invalid);
        return 0;
      });
}
