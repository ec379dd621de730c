#pragma once
/// @file launch_check.hpp
/// `neuroservo launch FILE --check`: a launch file against the loop declaration (common/loop).
///  - every service is a node of the declaration (matched by its executable);
///  - every input port of a launched node has a writer among the launched nodes, and every output
///    that needs a reader has one (the gateway's inputs are its config's `inputs`);
///  - the number of pfc_predict services equals pfc_summary's `members`, and their --member
///    indices are distinct;
///  - every service's config parses: each service runs with --check-config (its own reader, the
///    backends it chooses built), before anything joins DDS.
#include <string>
#include <vector>

#include "launcher.hpp"

namespace neuroservo::launch {

struct CheckReport {
  std::vector<std::string> errors;  ///< each one line, naming the service and what is wrong
  std::vector<std::string> notes;   ///< what was not checked, and why
  bool ok() const { return errors.empty(); }
};

/// `self_dir`: where bare executable names are found first (as run_launch does).
CheckReport check_launch(const LaunchSpec& spec, const std::string& self_dir);

}  // namespace neuroservo::launch
