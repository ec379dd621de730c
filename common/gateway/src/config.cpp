#include <yaml-cpp/yaml.h>

#include "neuroservo/gateway/config.hpp"

namespace neuroservo::gateway {

GatewayParams load_params(io::ConfigReader& cfg) {
  GatewayParams p;
  if (cfg.has("tau_max"))
    cfg.fail("tau_max", "is the task's, not the gateway's: set task.tau_max in the rig's config "
                        "(the gateway takes it from task/goal)");
  p.task_from_goal = true;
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
      InputSpec spec;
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

}  // namespace neuroservo::gateway
