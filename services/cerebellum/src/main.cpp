/// neuroservo-cerebellum: the cerebellum as a service. vh/distance + task/goal →
/// cerebellum/torque (τ_r), with the teacher backend (regions::CerebellumTeacher: the repulsion
/// spring-damper of eqs. 13–15, gated off when r > s_T: zero drive with active = false). One
/// output per input step, with the input's header step; a re-published step gets the same
/// answer. task/goal sets s_T.
///
/// Config keys (all optional):
///   backend: teacher
///   gains: FILE     relative to this file (default config/control/gains.yaml)
#include <neuroservo/io/runtime.hpp>
#include <neuroservo/regions/cerebellum.hpp>
#include <neuroservo/regions/service_config.hpp>
#include <neuroservo/service/service.hpp>

#include <spdlog/spdlog.h>

#include <mutex>

using namespace neuroservo;

int main(int argc, char** argv) {
  return service::run(
      "cerebellum",
      "Cerebellum (teacher backend: repulsion spring-damper, eqs. 13-15, gated by r <= s_T): "
      "vh/distance + task/goal -> cerebellum/torque.",
      argc, argv, nullptr, [](service::Context& ctx) {
        auto& cfg = ctx.config;
        regions::read_backend(cfg);
        const control::ControlGains gains = regions::read_gains(cfg);
        cfg.finish();
        regions::CerebellumTeacher::Params p;
        p.repulsion = gains.repulsion_params();
        regions::CerebellumTeacher cb(p);
        std::mutex mutex;

        dds::Reader<msg::Goal> goal_reader(
            ctx.node(), msg::topic::kGoal, "latched", [&](const msg::Goal& g, const dds::SampleMeta&) {
              std::lock_guard lock(mutex);
              auto q = cb.params();
              q.repulsion.s_T = g.s_T();
              try {
                cb.set_params(q);
                spdlog::info("task/goal: s_T {} um", g.s_T());
              } catch (const std::invalid_argument& e) {
                ctx.health().report(msg::HEALTH_ERROR, std::string("bad task/goal: ") + e.what());
              }
            });
        dds::Reader<msg::Distance> distances(ctx.node(), msg::topic::kDistance, "state");
        dds::Writer<msg::Torque> writer(ctx.node(), msg::topic::kCerebellumTorque, "control");
        ctx.health().report(msg::HEALTH_OK, "waiting for vh/distance");
        std::uint64_t answered = 0, active = 0;
        while (!io::shutdown_requested()) {
          auto d = distances.wait_take(std::chrono::milliseconds(50));
          if (!d) continue;
          const std::uint64_t k = d->header().step();
          regions::CerebellumOut r;
          {
            std::lock_guard lock(mutex);
            r = cb.step(k, Eigen::Vector3d(d->s()[0], d->s()[1], d->s()[2]), d->valid());
          }
          msg::Torque out;
          out.header(msg::make_header(k, ctx.source()));
          for (int i = 0; i < 10; ++i) out.tau()[i] = r.tau[i];
          out.active(r.active);
          writer.write(out);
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
