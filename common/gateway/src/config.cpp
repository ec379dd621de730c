#include "neuroservo/gateway/config.hpp"

namespace neuroservo::gateway {

GatewayParams load_params(io::ConfigReader& cfg) {
  GatewayParams p;
  if (cfg.has("tau_max"))
    cfg.fail("tau_max", "is the task's, not the gateway's: set task.tau_max in the rig's config "
                        "(the gateway takes it from task/goal)");
  p.task_from_goal = true;
  GatewayParams::table().read(cfg, p);
  if (cfg.has("inputs")) {
    const auto& t = InputSpec::table();
    p.inputs.clear();
    for (auto& in : cfg.list("inputs")) {
      InputSpec spec;
      spec.name = io::require(in, t.spec<std::string>("name"));
      spec.topic = io::require(in, t.spec<std::string>("topic"));
      spec.required = io::read(in, t.spec<bool>("required"), spec.required);
      in.finish();
      p.inputs.push_back(spec);
    }
  }
  cfg.finish();
  cfg.check([&](const std::string& owner) { p.validate(owner); });
  return p;
}

}  // namespace neuroservo::gateway
