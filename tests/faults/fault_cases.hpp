#pragma once
// Runs `neuroservo eval faults` on this test case's own DDS domain and checks each row of its
// faults.json: the fault must be survived (goal reached, no collision, driving again), nothing may
// move while an input the step needs is missing, and a safe stop must have been commanded where a
// needed input went missing. Timings are reported (RecordProperty), never asserted here.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>

#include "../support/cli.hpp"
#include "../support/process.hpp"

namespace neuroservo::testing {

/// Whether the loop must safe-stop for this service's fault: every input of a step but the
/// ensemble's (a member, or the summary: pfc_plan plans without prediction past its deadline).
inline bool needs_stop(const std::string& service, const std::string& fault) {
  if (service.rfind("pfc_predict", 0) == 0 || service == "pfc_summary") return false;
  if (service == "gateway") return false;  // the rig holds its step: no command, no motion
  // A kill restarts the service within the deadline on an idle host; then the rig just waits.
  return fault != "kill";
}

/// Runs the cases and checks every row; returns the rows.
inline nlohmann::json run_fault_cases(const std::string& args, int domain, const std::string& tag) {
  namespace fs = std::filesystem;
  const fs::path out = fs::temp_directory_path() / ("ns-faults-" + tag + "-" + std::to_string(getpid()));
  fs::remove_all(out);
  const auto r = run_neuroservo("eval faults --out " + out.string() + " --domain " +
                                std::to_string(domain) + " " + args);
  clean_dds_shm(domain);  // in case the harness died before its own cleanup
  std::ifstream in(out / "faults.json");
  EXPECT_TRUE(in) << r.output;
  if (!in) return {};
  const auto j = nlohmann::json::parse(in);
  for (const auto& c : j["cases"]) {
    const std::string name = c["service"].get<std::string>() + " " + c["fault"].get<std::string>();
    SCOPED_TRACE(name + ": " + c.dump());
    EXPECT_TRUE(c["goal_reached"].get<bool>());
    EXPECT_EQ(c["collisions"].get<int>(), 0);
    EXPECT_TRUE(c["resumed"].get<bool>());
    if (!c["max_motion_missing_um"].is_null()) {
      EXPECT_EQ(c["max_motion_missing_um"].get<double>(), 0.0);
      EXPECT_EQ(c["max_motion_missing_rad"].get<double>(), 0.0);
    }
    if (needs_stop(c["service"], c["fault"])) {
      EXPECT_GE(c["steps_stopped"].get<int>(), 1);
      EXPECT_FALSE(c["time_to_safe_stop_s"].is_null());
    }
    if (!c["time_to_safe_stop_s"].is_null())
      ::testing::Test::RecordProperty(name + " time_to_safe_stop_s",
                                      std::to_string(c["time_to_safe_stop_s"].get<double>()));
  }
  if (::testing::Test::HasFailure()) {
    std::cout << r.output << "\n";
    std::cout << "logs kept in " << out.string() << "\n";
  } else {
    fs::remove_all(out);
  }
  return j["cases"];
}

}  // namespace neuroservo::testing
