/// neuroservo-cerebellum: the cerebellum as a service. vh/distance + task/goal →
/// cerebellum/torque (τ_r), with the backend its config chooses (regions/backends.hpp; teacher:
/// the repulsion spring-damper of eqs. 13–15, gated off when r > s_T: zero drive with active =
/// false). One output per input step, with the input's header step; a re-published step gets the
/// same answer. task/goal sets s_T.
///
/// Config keys: regions::load_cerebellum_config (regions/service_config.hpp), the reader
/// `neuroservo eval` uses for the same file.
#include <neuroservo/io/runtime.hpp>
#include <neuroservo/msgs/convert.hpp>
#include <neuroservo/regions/backends.hpp>
#include <neuroservo/service/service.hpp>

#include <spdlog/spdlog.h>

#include <mutex>

using namespace neuroservo;

int main(int argc, char** argv) {
  return service::run(
      "cerebellum",
      "Cerebellum (backend teacher: repulsion spring-damper, eqs. 13-15, gated by r <= s_T): "
      "vh/distance + task/goal -> cerebellum/torque.",
      argc, argv, nullptr, [](service::Context& ctx) {
        auto& cfg = ctx.config;
        const auto cb = regions::make_cerebellum(regions::load_cerebellum_config(cfg));
        std::mutex mutex;

        auto goal_reader = service::input<msg::Goal>(
            ctx, "goal", [&](const msg::Goal& g, const dds::SampleMeta&) {
              std::lock_guard lock(mutex);
              try {
                cb->set_task(msg::task_of(g));
                spdlog::info("task/goal: s_T {} um", g.s_T());
              } catch (const std::invalid_argument& e) {
                ctx.health().report(msg::HEALTH_ERROR, std::string("bad task/goal: ") + e.what());
              }
            });
        auto distances = service::input<msg::Distance>(ctx, "distance");
        auto writer = service::output<msg::Torque>(ctx, "torque");
        service::ShadowReporter shadow(ctx, *cb);  // shadow: teacher (regions/shadow.hpp)
        ctx.health().report(msg::HEALTH_OK, "waiting for vh/distance");
        std::uint64_t answered = 0, active = 0;
        while (!io::shutdown_requested()) {
          auto d = distances.wait_take(std::chrono::milliseconds(50));
          if (!d) continue;
          const std::uint64_t k = d->header().step();
          regions::CerebellumOut r;
          {
            std::lock_guard lock(mutex);
            const regions::DistanceEstimate in = msg::from_message(*d);
            r = cb->step(k, in.s, in.valid);
            shadow.publish();
          }
          writer.write(msg::to_torque(r.tau, r.active, msg::make_header(k, ctx.source())));
          ++answered;
          if (r.active) ++active;
          if (!d->valid()) {
            ctx.health().report(msg::HEALTH_WARN, "no valid distance: gated off", k);
          } else {
            ctx.health().report(msg::HEALTH_OK, r.active ? "repelling" : "gated off", k);
          }
        }
        spdlog::info("answered {} steps ({} active)", answered, active);
        return 0;
      });
}
