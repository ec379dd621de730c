/// neuroservo-pfc_plan: PFC planning as a service. v1/state + task/goal + pfc/prediction →
/// pfc/torque (τ_p), with the teacher backend (regions::PlanningTeacher: eqs. 16–19). For each
/// state of step k it uses the prediction summary of step k if that arrives within deadline_s,
/// else plans without prediction (attraction only) and says so in health; so it answers every
/// step exactly once (the gateway waits for pfc/torque of every step) and a re-published step
/// again. Until task/goal arrives, the goal is the current state (hold still).
///
/// Config keys (all optional):
///   backend: teacher
///   calibration: FILE    relative to this file (default deploy/config/calibration.yaml)
///   gains: FILE          relative to this file (default config/control/gains.yaml)
///   deadline_s: 0.2      wait for pfc/prediction of the same step at most this long
///   saturation: priority   eq. 19 bound: priority | attraction_first | joint (regions/planning.hpp)
///   blind_policy: observed  attraction of an object a camera does not see: observed | suspend
///   max_blind_steps: 10  no attraction for an object whose views stay unreliable longer
///   stall_steps: 10      retreat when an object is seen by no camera longer (0: never)
///   retreat_steps: 10    steps a retreat lasts
///   retreat_drive: 500   drive of each object while retreating, in [0, 1e6]
///   max_retreats: 6      retreats in a row before both objects are seen again
///   retreat_along: s     retreat direction: s | both_views (regions/planning.hpp)
#include <neuroservo/io/runtime.hpp>
#include <neuroservo/regions/planning.hpp>
#include <neuroservo/regions/service_config.hpp>
#include <neuroservo/service/service.hpp>

#include <spdlog/spdlog.h>

#include <map>
#include <mutex>
#include <thread>

using namespace neuroservo;
using Vec12 = Eigen::Matrix<double, 12, 1>;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  return service::run(
      "pfc_plan",
      "PFC planning (teacher backend: attraction eq. 16 + predictive repulsion eqs. 17-18, "
      "saturated eq. 19): v1/state + task/goal + pfc/prediction -> pfc/torque.",
      argc, argv, nullptr, [](service::Context& ctx) {
        auto& cfg = ctx.config;
        regions::read_backend(cfg);
        const regions::Calibration cal = regions::read_calibration(cfg);
        regions::PlanningTeacher::Params p;
        p.gains = regions::read_gains(cfg);
        p.s_T = p.gains.s_T;
        p.tau_max = p.gains.tau_max;
        const double deadline_s = cfg.get_positive("deadline_s", 0.2);
        p.max_blind_steps =
            static_cast<int>(cfg.get_in("max_blind_steps", p.max_blind_steps, 0, 10000));
        p.blind_policy = cfg.get_choice("blind_policy", p.blind_policy, {"observed", "suspend"});
        p.stall_steps = static_cast<int>(cfg.get_in("stall_steps", p.stall_steps, 0, 10000));
        p.retreat_steps = static_cast<int>(cfg.get_in("retreat_steps", p.retreat_steps, 1, 10000));
        p.retreat_drive = cfg.get_in("retreat_drive", p.retreat_drive, 0, 1e6);
        p.max_retreats = static_cast<int>(cfg.get_in("max_retreats", p.max_retreats, 0, 10000));
        p.retreat_along = cfg.get_choice("retreat_along", p.retreat_along, {"s", "both_views"});
        p.saturation = cfg.get_choice("saturation", p.saturation,
                                      {"priority", "attraction_first", "joint"});
        cfg.finish();
        regions::PlanningTeacher planner(cal, p);
        const auto deadline = std::chrono::duration_cast<Clock::duration>(
            std::chrono::duration<double>(deadline_s));

        std::mutex mutex;
        std::optional<Vec12> goal;
        struct Pending {
          Vec12 x;
          std::array<bool, 4> views{};
          bool valid;
          Clock::time_point until;
        };
        std::map<std::uint64_t, Pending> pending;
        std::map<std::uint64_t, regions::SummaryOut> summaries;
        std::uint64_t planned = 0, without_prediction = 0, invalid = 0;
        dds::Writer<msg::Torque> writer(ctx.node(), msg::topic::kPlanTorque, "control");

        auto plan = [&](std::uint64_t k, const Pending& st,
                        const regions::SummaryOut* summary) {  // under mutex
          msg::Torque out;
          out.header(msg::make_header(k, ctx.source()));
          for (int i = 0; i < 10; ++i) out.tau()[i] = 0.0;
          out.active(false);
          if (!st.valid) {
            ++invalid;
            ctx.health().report(msg::HEALTH_WARN, "state not finite: zero drive", k);
          } else {
            const Vec12 x_d = goal ? *goal : st.x;
            std::optional<regions::SummaryOut> s;
            if (summary) s = *summary;
            const auto r = planner.step(k, st.x, x_d, s, st.views);
            for (int i = 0; i < 10; ++i) out.tau()[i] = r.tau_p[i];
            out.active(true);
            if (!goal) {
              ctx.health().report(msg::HEALTH_WARN, "no task/goal yet: holding still", k);
            } else if (planner.retreating()) {
              ctx.health().report(msg::HEALTH_WARN,
                                  "an object seen by no camera too long: retreating from the "
                                  "other to see them again",
                                  k);
            } else if (planner.suspended()[0] || planner.suspended()[1]) {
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

        dds::Reader<msg::Goal> goal_reader(
            ctx.node(), msg::topic::kGoal, "latched", [&](const msg::Goal& g, const dds::SampleMeta&) {
              Vec12 xd;
              for (int i = 0; i < 12; ++i) xd[i] = g.x_d()[i];
              std::lock_guard lock(mutex);
              auto q = planner.params();
              q.s_T = g.s_T();
              q.tau_max = g.tau_max();
              try {
                planner.set_params(q);
                goal = xd;
                spdlog::info("goal received (s_T {} um, tau_max {})", g.s_T(), g.tau_max());
              } catch (const std::invalid_argument& e) {
                ctx.health().report(msg::HEALTH_ERROR, std::string("bad task/goal: ") + e.what());
              }
            });
        dds::Reader<msg::PredictionSummary> summary_reader(
            ctx.node(), msg::topic::kPrediction, "state",
            [&](const msg::PredictionSummary& m, const dds::SampleMeta&) {
              regions::SummaryOut s;
              s.step = m.header().step();
              s.members = static_cast<int>(m.members());
              s.horizon = static_cast<int>(m.horizon());
              for (std::size_t j = 0; j + 2 < m.mean().size(); j += 3)
                s.mean.emplace_back(m.mean()[j], m.mean()[j + 1], m.mean()[j + 2]);
              s.sigma.assign(m.sigma().begin(), m.sigma().end());
              std::lock_guard lock(mutex);
              summaries[s.step] = s;
              while (summaries.size() > 32) summaries.erase(summaries.begin());
              auto it = pending.find(s.step);
              if (it != pending.end()) {
                plan(s.step, it->second, &summaries[s.step]);
                pending.erase(it);
              }
            });
        dds::Reader<msg::ObjectState> state_reader(
            ctx.node(), msg::topic::kState, "state",
            [&](const msg::ObjectState& m, const dds::SampleMeta&) {
              Pending st;
              for (int i = 0; i < 12; ++i) st.x[i] = m.x()[i];
              st.valid = st.x.allFinite();
              for (int i = 0; i < 4; ++i) st.views[i] = m.valid()[i];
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
