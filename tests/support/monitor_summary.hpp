#pragma once
/// @file monitor_summary.hpp
/// The episode monitor's summary of a launch, read back from what it printed (the line
/// "episode summary: {...}" of services/episode_monitor): the multi-process loop tests check the
/// goal and the collisions from it.
#include <gtest/gtest.h>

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

/// Success when the summary `s` (monitor_summary's) says the goal was reached without collision;
/// a failure says which is not so and shows the summary.
inline ::testing::AssertionResult reached_goal_without_collision(const nlohmann::json& s) {
  if (s.is_null()) return ::testing::AssertionFailure() << "the episode monitor printed no summary";
  if (!s.value("goal_reached", false))
    return ::testing::AssertionFailure() << "goal not reached: " << s.dump();
  if (s.value("collisions", -1) != 0)
    return ::testing::AssertionFailure() << "collisions: " << s.dump();
  return ::testing::AssertionSuccess();
}

}  // namespace neuroservo::testing
