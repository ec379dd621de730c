/// neuroservo-gateway: binds gateway::Gateway to pfc/torque + cerebellum/torque (configurable)
/// and publishes gateway/command. Config keys: neuroservo/gateway/config.hpp.
#include <neuroservo/gateway/config.hpp>
#include <neuroservo/gateway/gateway.hpp>
#include <neuroservo/io/runtime.hpp>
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
        dds::Writer<msg::Command> command(ctx.node(), msg::topic::kCommand, "control");
        auto publish = [&](const gateway::CommandOut& out) {
          msg::Command c;
          c.header(msg::make_header(out.step, ctx.source()));
          c.mode(out.mode == gateway::Mode::Drive ? msg::COMMAND_DRIVE : msg::COMMAND_SAFE_STOP);
          for (int i = 0; i < 10; ++i) c.tau()[i] = out.tau[i];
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
          readers.emplace_back(ctx.node(), gw.params().inputs[i].topic, "control",
                               [&, i](const msg::Torque& t, const dds::SampleMeta&) {
                                 gateway::Drive tau;
                                 for (int k = 0; k < 10; ++k) tau[k] = t.tau()[k];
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
