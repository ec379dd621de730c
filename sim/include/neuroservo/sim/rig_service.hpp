#pragma once
/// @file rig_service.hpp
/// The rig service's config file (deploy/config/*/rig.yaml), read by neuroservo-rig and by the
/// in-process loop of `neuroservo eval` (evaluation::load_deployment), so both play the same rig,
/// scenario and task.
///
/// Keys: mode, period_s, steps, seed, frames, command_timeout_s, max_command_age (realtime only:
/// the staleness bound, sim/realtime_commands.hpp), rig (sim/config.hpp), scenario
/// (sim/scenario.hpp keys plus `episode`: which sample of the seeded sequence), task {s_T, tau_max}.
#include <cstdint>
#include <optional>
#include <string>

#include <neuroservo/io/param.hpp>
#include <neuroservo/task/task.hpp>
#include <neuroservo/sim/config.hpp>
#include <neuroservo/sim/scenario.hpp>

namespace neuroservo::sim {

struct RigServiceConfig {
  std::string mode = "lockstep";  ///< lockstep | realtime
  double period_s = 0.05;         ///< simulated (lockstep) or wall (realtime) time per step [s]
  std::uint64_t steps = 0;        ///< 0: run until stopped
  std::uint64_t seed = 1;         ///< sensor noise seed
  bool frames = true;
  double command_timeout_s = 0.5;
  /// realtime: the oldest command applied [periods]: one computed for step j is refused (the
  /// stages halt) at step k when k - j > this (sim::RealtimeCommands). 2 = 100 ms at 20 Hz: the
  /// paper's slowest response path (74 ms) plus a period of jitter; beyond it the drive answers
  /// a state the rig has left (docs/faults.md, "Soak").
  std::uint64_t max_command_age = 2;
  RigConfig rig;
  std::optional<SamplerConfig> scenario;  ///< s_T_um set from the task
  std::uint64_t episode = 0;
  /// The task (s_T, τ_max): its one source, published with the goal on task/goal.
  task::TaskParams task;

  /// The file's own keys (mode ... max_command_age, task.*), declared once (task.* by
  /// task::TaskParams::table()); `rig` and `scenario` read with sim's tables.
  static const io::Table<RigServiceConfig>& table();
};

/// Reads and checks every key (unknown keys and bad values throw io::ConfigError naming the key).
RigServiceConfig load_rig_service_config(io::ConfigReader& cfg);

}  // namespace neuroservo::sim
