#include "neuroservo/loop/episode_rules.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace neuroservo::loop {

const io::Table<EpisodeRules>& EpisodeRules::table() {
  using R = EpisodeRules;
  static const io::Table<R> t{
      "EpisodeRules",
      {{&R::max_steps, {"max_steps", io::in(1, 1e8), "", "steps before an episode is ended"}},
       {&R::goal_tolerance_px, {"goal_tolerance_px", io::positive(), "px",
                                "goal reached: every image-position entry of x_d - x within this"}},
       {&R::goal_tolerance_rad, {"goal_tolerance_rad", io::positive(), "rad",
                                 "... and every angle entry within this"}},
       {&R::settle_steps, {"settle_steps", io::in(1, 1e6), "",
                           "... for this many steps in a row"}}}};
  return t;
}

void EpisodeRules::validate() const { table().check(*this); }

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
  EpisodeRules::table().read(cfg, out.rules);
  static const io::Spec<std::string> kSummary{
      "summary", "the monitor also writes its summary as JSON there (not used by eval)"};
  out.summary = io::read(cfg, kSummary, out.summary);
  cfg.finish();
  return out;
}

}  // namespace neuroservo::loop
