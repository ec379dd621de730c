#pragma once
/// @file monitor_summary.hpp
/// The episode monitor's summary of a launch, read back from what it printed (the line
/// "episode summary: {...}" of services/episode_monitor): the multi-process loop tests check the
/// goal and the collisions from it.
#include <nlohmann/json.hpp>
#include <string>

namespace neuroservo::testing {

/// The JSON of the first "episode summary: " line in `text`; null when there is none.
inline nlohmann::json monitor_summary(const std::string& text) {
  const std::string key = "episode summary: ";
  const auto at = text.find(key);
  if (at == std::string::npos) return nullptr;
  const auto from = at + key.size();
  return nlohmann::json::parse(text.substr(from, text.find('\n', from) - from));
}

}  // namespace neuroservo::testing
