#include "neuroservo/sim/rig_service.hpp"

namespace neuroservo::sim {

const io::Table<RigServiceConfig>& RigServiceConfig::table() {
  using C = RigServiceConfig;
  const auto& task_table = task::TaskParams::table();
  static const io::Table<C> t{
      "RigServiceConfig",
      {{&C::mode, {"mode", {"lockstep", "realtime"},
                   "lockstep: one step per command; realtime: on the clock"}},
       {&C::period_s, {"period_s", io::positive(), "s",
                       "simulated (lockstep) or wall (realtime) time per step"}},
       {&C::steps, {"steps", io::non_negative(), "", "steps to run (0: until stopped)"}},
       {&C::seed, {"seed", io::non_negative(), "", "sensor noise seed"}},
       {&C::frames, {"frames", "publish rendered frames"}},
       {&C::command_timeout_s, {"command_timeout_s", io::positive(), "s",
                                "lockstep: re-publish a step whose command did not arrive "
                                "within this; realtime: halt after this long without a command"}},
       {&C::max_command_age, {"max_command_age", io::in(0, 1000), "periods",
                              "realtime: refuse (and halt the stages on) a command computed for "
                              "step j at step k when k - j exceeds this; a held drive is dropped "
                              "so too; lockstep: unused (it applies only step k's command)"}},
       {[](C& c) -> double& { return c.task.s_T; }, task_table.spec<double>("s_T"), "task"},
       {[](C& c) -> double& { return c.task.tau_max; }, task_table.spec<double>("tau_max"), "task"}}};
  return t;
}

RigServiceConfig load_rig_service_config(io::ConfigReader& cfg) {
  RigServiceConfig c;
  RigServiceConfig::table().read(cfg, c);
  auto rig = cfg.section("rig");
  c.rig = read_rig_config(rig);
  const bool has_scenario = cfg.has("scenario");
  auto scenario = cfg.section("scenario");
  if (has_scenario) {
    // One source per task parameter: the scenario's s_T_um is the task's, set below.
    if (scenario.has("s_T_um"))
      scenario.fail("s_T_um", "is the task's, not the scenario's: set task.s_T (the scenarios "
                              "take it from there)");
    static const io::Spec<std::uint64_t> kEpisode{"episode", io::non_negative(), "",
                                                  "which sample of the seeded sequence"};
    c.episode = io::read(scenario, kEpisode, c.episode);
    c.scenario = read_sampler_config(scenario);
  }
  if (c.scenario) c.scenario->s_T_um = c.task.s_T;
  cfg.finish();
  return c;
}

}  // namespace neuroservo::sim
