#pragma once
/// @file episode_rules.hpp
/// When an episode has reached its goal and when it is ended: one set of rules, read from the
/// episode monitor's config file, for neuroservo-episode-monitor (which ends a launch) and for
/// run_episode (`neuroservo eval`), so the two score an episode alike.
#include <Eigen/Core>
#include <string>
#include <utility>

#include <neuroservo/io/param.hpp>
#include <neuroservo/task/vectors.hpp>

namespace neuroservo::loop {

struct EpisodeRules {
  int max_steps = 400;               ///< steps before an episode is ended, in [1, 1e8]
  double goal_tolerance_px = 2.0;    ///< every |x_d − x| position entry within [px] > 0
  double goal_tolerance_rad = 0.02;  ///< every angle entry within [rad] > 0
  int settle_steps = 3;              ///< ... for this many steps in a row, in [1, 1e6]
  /// Throws std::invalid_argument (io::ParamError) naming the bad field and its allowed range.
  void validate() const;
  /// Each field's range declared once (validate and the episode monitor's file use it).
  static const io::Table<EpisodeRules>& table();
  bool within_tolerance(double error_px, double error_rad) const {
    return error_px <= goal_tolerance_px && error_rad <= goal_tolerance_rad;
  }
};

/// Largest image-position error [px] and largest angle error [rad] (wrapped to (−π, π]) of x
/// against x_d, in SPEC order (8 positions, then 4 angles).
std::pair<double, double> goal_error(const task::StateX& x,
                                     const task::StateX& x_d);

/// neuroservo-episode-monitor's file. Keys (all optional): EpisodeRules::table()'s (max_steps,
/// goal_tolerance_px, goal_tolerance_rad, settle_steps), and
///   summary: FILE        the monitor also writes its summary as JSON there (not used by eval)
struct EpisodeMonitorConfig {
  EpisodeRules rules;
  std::string summary;
};
/// Reads and checks every key (io::ConfigError naming the key).
EpisodeMonitorConfig load_episode_monitor_config(io::ConfigReader& cfg);

}  // namespace neuroservo::loop
