/// neuroservo-gateway: binds gateway::Gateway (common/gateway) to pfc/torque + cerebellum/torque
/// (configurable) and publishes gateway/command. τ_max is the task's, from task/goal: every step
/// before it arrived gets a safe stop. Config keys: neuroservo/gateway/config.hpp.
#include <neuroservo/gateway/config.hpp>
#include <neuroservo/gateway/gateway.hpp>
#include <neuroservo/io/runtime.hpp>
#include <neuroservo/msgs/convert.hpp>
#include <neuroservo/service/service.hpp>

#include <spdlog/spdlog.h>

#include <mutex>
#include <thread>

using namespace neuroservo;

int main(int argc, char** argv) {
  return service::run(
      "gateway",
      "Manipulator gateway: sums the planning and cerebellum drives of a step, saturates them "
      "(norm, eq. 19, and per axis), never forwards NaN/Inf, and commands a safe stop when an "
      "input misses its deadline. Publishes gateway/command.",
      argc, argv, nullptr, [](service::Context& ctx) {
        gateway::Gateway gw(gateway::load_params(ctx.config));
        std::mutex mutex;
        auto command = service::output<msg::Command>(ctx, "command");
        auto goal_reader = service::input<msg::Goal>(
            ctx, "goal", [&](const msg::Goal& g, const dds::SampleMeta&) {
              std::lock_guard lock(mutex);
              try {
                gw.set_task(msg::task_of(g));
                spdlog::info("task/goal: tau_max {}", g.tau_max());
              } catch (const std::invalid_argument& e) {
                ctx.health().report(msg::HEALTH_ERROR, std::string("bad task/goal: ") + e.what());
              }
            });
        auto publish = [&](const gateway::CommandOut& out) {
          msg::Command c;
          c.header(msg::make_header(out.step, ctx.source()));
          c.mode(out.mode == gateway::Mode::Drive ? msg::COMMAND_DRIVE : msg::COMMAND_SAFE_STOP);
          msg::put_drive(out.tau, c.tau());
          c.saturated(out.saturated);
          command.write(c);
          if (out.mode == gateway::Mode::SafeStop) {
            ctx.health().report(msg::HEALTH_ERROR, out.reason, out.step);
          } else {
            ctx.health().report(msg::HEALTH_OK, "driving", out.step);
          }
        };
        std::vector<dds::Reader<msg::Torque>> readers;
        readers.reserve(gw.params().inputs.size());
        for (std::size_t i = 0; i < gw.params().inputs.size(); ++i) {
          // An input's topic is the config's; its QoS is the one the loop declares for it.
          const std::string& topic = gw.params().inputs[i].topic;
          const loop::Topic* declared = nullptr;
          for (const auto& t : loop::Declaration::get().topics())
            if (t.name == topic) declared = &t;
          if (declared && declared->message != "Torque")
            throw io::ConfigError(ctx.config.origin() + ": key 'inputs[" + std::to_string(i) +
                                  "].topic': " + topic + " carries " + declared->message +
                                  ", not Torque");
          readers.emplace_back(ctx.node(), topic, declared ? declared->qos : "control",
                               [&, i](const msg::Torque& t, const dds::SampleMeta&) {
                                 const gateway::Drive tau = msg::to_drive(t.tau());
                                 std::lock_guard lock(mutex);
                                 if (auto out = gw.on_input(i, t.header().step(), tau,
                                                            gateway::Clock::now())) {
                                   publish(*out);
                                 }
                               });
          spdlog::info("input '{}' on {} ({})", gw.params().inputs[i].name,
                       gw.params().inputs[i].topic,
                       gw.params().inputs[i].required ? "required" : "optional");
        }
        ctx.health().report(msg::HEALTH_OK, "waiting for inputs");
        const auto tick = std::chrono::duration<double>(gw.params().deadline_s / 20.0);
        while (!io::shutdown_requested()) {
          {
            std::lock_guard lock(mutex);
            if (auto out = gw.poll(gateway::Clock::now())) publish(*out);
          }
          std::this_thread::sleep_for(
              std::min<std::chrono::duration<double>>(tick, std::chrono::milliseconds(5)));
        }
        spdlog::info("safe stops {}, rejected inputs {}", gw.safe_stops(), gw.rejected_inputs());
        readers.clear();
        return 0;
      });
}
