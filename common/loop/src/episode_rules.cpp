#include "neuroservo/loop/episode_rules.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace neuroservo::loop {

void EpisodeRules::validate() const {
  const auto require = [](bool ok, const std::string& field, const std::string& allowed) {
    if (!ok) throw std::invalid_argument("EpisodeRules." + field + ": must be " + allowed);
  };
  require(max_steps >= 1 && max_steps <= 100000000, "max_steps", "in [1, 1e8]");
  require(std::isfinite(goal_tolerance_px) && goal_tolerance_px > 0, "goal_tolerance_px", "> 0 [px]");
  require(std::isfinite(goal_tolerance_rad) && goal_tolerance_rad > 0, "goal_tolerance_rad",
          "> 0 [rad]");
  require(settle_steps >= 1 && settle_steps <= 1000000, "settle_steps", "in [1, 1e6]");
}

std::pair<double, double> goal_error(const task::StateX& x,
                                     const task::StateX& x_d) {
  double e_px = 0.0, e_rad = 0.0;
  for (int i = 0; i < 8; ++i) e_px = std::max(e_px, std::abs(x_d[i] - x[i]));
  for (int i = 8; i < 12; ++i)
    e_rad = std::max(e_rad, std::abs(std::remainder(x_d[i] - x[i], 2 * std::numbers::pi)));
  return {e_px, e_rad};
}

EpisodeMonitorConfig load_episode_monitor_config(io::ConfigReader& cfg) {
  EpisodeMonitorConfig out;
  EpisodeRules& r = out.rules;
  r.max_steps = static_cast<int>(cfg.get_in("max_steps", r.max_steps, 1, 1e8));
  r.goal_tolerance_px = cfg.get_positive("goal_tolerance_px", r.goal_tolerance_px);
  r.goal_tolerance_rad = cfg.get_positive("goal_tolerance_rad", r.goal_tolerance_rad);
  r.settle_steps = static_cast<int>(cfg.get_in("settle_steps", r.settle_steps, 1, 1e6));
  out.summary = cfg.get<std::string>("summary", "");
  cfg.finish();
  return out;
}

}  // namespace neuroservo::loop
