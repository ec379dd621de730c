#include "neuroservo/sim/rig_service.hpp"

#include <yaml-cpp/yaml.h>

namespace neuroservo::sim {

RigServiceConfig load_rig_service_config(io::ConfigReader& cfg) {
  RigServiceConfig c;
  c.mode = cfg.get_choice("mode", c.mode, {"lockstep", "realtime"});
  c.period_s = cfg.get_positive("period_s", c.period_s);
  const auto steps = cfg.get<long long>("steps", 0);
  if (steps < 0) cfg.fail("steps", "must be >= 0 (0: run until stopped), got " + std::to_string(steps));
  c.steps = static_cast<std::uint64_t>(steps);
  c.seed = cfg.get<std::uint64_t>("seed", c.seed);
  c.frames = cfg.get<bool>("frames", c.frames);
  c.command_timeout_s = cfg.get_positive("command_timeout_s", c.command_timeout_s);
  if (auto node = cfg.raw("rig")) {
    try {
      c.rig = from_yaml(*node);
    } catch (const std::invalid_argument& e) {
      throw io::ConfigError(cfg.origin() + ": key 'rig': " + e.what());
    }
  }
  if (auto node = cfg.raw("scenario")) {
    YAML::Node copy = YAML::Clone(*node);
    if (copy.IsMap() && copy["episode"]) {
      const long long e = copy["episode"].as<long long>();
      if (e < 0) cfg.fail("scenario.episode", "must be >= 0, got " + std::to_string(e));
      c.episode = static_cast<std::uint64_t>(e);
      copy.remove("episode");
    }
    try {
      c.scenario = sampler_from_yaml(copy);
    } catch (const std::invalid_argument& e) {
      throw io::ConfigError(cfg.origin() + ": key 'scenario': " + e.what());
    }
  }
  auto task = cfg.section("task");
  c.task.s_T = task.get_positive("s_T", c.task.s_T);
  c.task.tau_max = task.get_positive("tau_max", c.task.tau_max);
  task.finish();
  if (c.scenario) c.scenario->s_T_um = c.task.s_T;
  cfg.finish();
  return c;
}

}  // namespace neuroservo::sim
