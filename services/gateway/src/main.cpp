/// neuroservo-gateway: binds gateway::Gateway to pfc/torque + cerebellum/torque (configurable)
/// and publishes gateway/command. Config keys (all optional):
///   tau_max: 2000          norm bound (eq. 19)
///   axis_max: [10 numbers] per-axis bound (µm/s x6, rad/s x4)
///   deadline_s: 0.5        input deadline; a silent required input triggers a safe stop
///   inputs: [{name: pfc, topic: pfc/torque, required: true}, ...]
#include <neuroservo/gateway/gateway.hpp>
#include <neuroservo/io/runtime.hpp>
#include <neuroservo/service/service.hpp>

#include <spdlog/spdlog.h>

#include <mutex>
#include <thread>

using namespace neuroservo;

namespace {

gateway::GatewayParams load_params(io::ConfigReader& cfg) {
  gateway::GatewayParams p;
  p.tau_max = cfg.get_positive("tau_max", p.tau_max);
  const auto axes = cfg.get_vector("axis_max", std::vector<double>(p.axis_max.data(),
                                                                   p.axis_max.data() + 10), 10);
  for (int i = 0; i < 10; ++i) p.axis_max[i] = axes[i];
  p.deadline_s = cfg.get_positive("deadline_s", p.deadline_s);
  if (cfg.has("inputs")) {
    p.inputs.clear();
    const YAML::Node list = cfg.node()["inputs"];
    cfg.get<YAML::Node>("inputs", list);  // mark as read
    if (!list.IsSequence()) cfg.fail("inputs", "must be a list of {name, topic, required}");
    for (std::size_t i = 0; i < list.size(); ++i) {
      io::ConfigReader in(list[i], cfg.origin(), cfg.full_key("inputs[" + std::to_string(i) + "]"));
      gateway::InputSpec spec;
      spec.name = in.require<std::string>("name");
      spec.topic = in.require<std::string>("topic");
      spec.required = in.get<bool>("required", true);
      in.finish();
      p.inputs.push_back(spec);
    }
  }
  cfg.finish();
  p.validate();
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  return service::run(
      "gateway",
      "Manipulator gateway: sums the planning and cerebellum drives of a step, saturates them "
      "(norm, eq. 19, and per axis), never forwards NaN/Inf, and commands a safe stop when an "
      "input misses its deadline. Publishes gateway/command.",
      argc, argv, nullptr, [](service::Context& ctx) {
        gateway::Gateway gw(load_params(ctx.config));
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
