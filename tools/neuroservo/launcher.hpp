#pragma once
/// @file launcher.hpp
/// `neuroservo launch`: starts every service of a launch file as its own process, prefixes and
/// keeps each one's output, applies a restart policy per service, stops all on SIGINT/SIGTERM, and
/// fails when a required service dies. Launch file (YAML):
///
///   domain_id: 0            # optional: exported as NEUROSERVO_DOMAIN_ID to every service
///   participant: loopback   # optional: exported as NEUROSERVO_DDS_PARTICIPANT
///   env: {KEY: value}       # optional: more environment for every service
///   log_dir: DIR            # optional (default runs/<launch name>-<time>/logs)
///   stop_timeout_s: 5       # SIGTERM, then SIGKILL after this long
///   services:
///     - name: rig
///       exec: neuroservo-rig        # bare name: next to the neuroservo binary, then $PATH
///       args: [--config, ${LAUNCH_DIR}/config/rig.yaml]   # ${LAUNCH_DIR}: the file's folder
///       required: true              # its death (restarts used up) fails the launch
///       restart: never              # never | on-failure | always
///       max_restarts: 3
///       restart_delay_s: 0.5
///       main: false                 # the launch ends when a main service exits (with its status)
///       start_delay_s: 0
///       host: h1                    # optional, all or none: where it runs (launch_hosts.hpp)
#include <map>
#include <string>
#include <vector>

namespace neuroservo::launch {

enum class Restart { Never, OnFailure, Always };

struct ServiceSpec {
  std::string name;
  std::string exec;
  std::vector<std::string> args;
  bool required = true;
  Restart restart = Restart::Never;
  int max_restarts = 3;
  double restart_delay_s = 0.5;
  bool main = false;
  double start_delay_s = 0.0;
  std::string host;  ///< empty: the file places no service (launch_hosts.hpp)
  /// Environment of this service alone, over the launch's (e.g. its credentials, launch_secure).
  std::map<std::string, std::string> env;
};

struct LaunchSpec {
  std::string name;
  std::string file;
  std::map<std::string, std::string> env;
  std::string log_dir;
  double stop_timeout_s = 5.0;
  std::vector<ServiceSpec> services;
};

/// Parses and checks a launch file (errors name the key); `override_domain` >= 0 replaces
/// domain_id.
LaunchSpec load_launch_file(const std::string& file, int override_domain = -1);

/// Runs the launch until it ends; returns the exit status of `neuroservo launch`.
int run_launch(const LaunchSpec& spec, const std::string& self_dir, bool quiet);

}  // namespace neuroservo::launch
