#include "neuroservo/sim/realtime_commands.hpp"

#include <algorithm>

namespace neuroservo::sim {

RealtimeCommands::RealtimeCommands(std::uint64_t max_age) : max_age_(max_age) {}

RealtimeCommands::Taken RealtimeCommands::take(std::uint64_t k, const TimedCommand& c) {
  if (c.safe_stop) {
    ++safe_stops_;
    drive_.setZero();
    halt_ = true;
    return Taken::SafeStop;
  }
  // A command for a step the rig has not reached yet cannot be stale (age 0).
  const std::uint64_t age = k > c.step ? k - c.step : 0;
  ++ages_[std::min<std::uint64_t>(age, kAges - 1)];
  if (age > max_age_) {
    ++refused_;
    drive_.setZero();
    halt_ = true;
    return Taken::Refused;
  }
  drive_ = c.tau.allFinite() ? c.tau : Drive::Zero();
  drive_step_ = c.step;
  halt_ = false;
  return Taken::Drive;
}

RealtimeCommands::Apply RealtimeCommands::apply(std::uint64_t k) {
  if (!drive_.isZero() && k > drive_step_ && k - drive_step_ > max_age_) {
    ++aged_out_;
    drive_.setZero();
    halt_ = true;
  }
  Apply a{drive_, halt_};
  halt_ = false;
  return a;
}

bool RealtimeCommands::stop() {
  const bool moving = !drive_.isZero();
  drive_.setZero();
  halt_ = true;
  return moving;
}

void RealtimeCommands::restart(std::uint64_t k) {
  drive_.setZero();
  drive_step_ = k;
  halt_ = false;
}

}  // namespace neuroservo::sim
