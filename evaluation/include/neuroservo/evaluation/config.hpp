#pragma once
/// @file config.hpp
/// The LoopConfig of a deployment, read from the same files its services read, so the in-process
/// loop and `neuroservo launch deploy/local.yaml` run the same configuration.
#include <cstdint>
#include <string>

#include <neuroservo/evaluation/closed_loop.hpp>
#include <neuroservo/sim/scenario.hpp>

namespace neuroservo::evaluation {

/// Paths (relative ones are taken as given, i.e. from the working directory).
struct LoopFiles {
  std::string rig = "deploy/config/teacher/rig.yaml";  ///< rig service config
  std::string calibration = "deploy/config/calibration.yaml";
  std::string gains = "config/control/gains.yaml";
  std::string gateway = "deploy/config/teacher/gateway.yaml";  ///< for axis_max
  std::string v1 = "deploy/config/teacher/v1.yaml";              ///< V1's parameters
  std::string vh = "deploy/config/teacher/vh.yaml";              ///< VH's parameters
  std::string pfc_plan = "deploy/config/teacher/pfc_plan.yaml";  ///< the planner's parameters
  std::string pfc_predict = "deploy/config/teacher/pfc_predict.yaml";  ///< each member's
  std::string pfc_summary = "deploy/config/teacher/pfc_summary.yaml";  ///< ensemble size, q
  std::string cerebellum = "deploy/config/teacher/cerebellum.yaml";    ///< its backend
  std::string episode_monitor = "deploy/config/teacher/episode_monitor.yaml";  ///< EpisodeRules
  /// The same files with every relative path taken from `dir` (absolute ones kept), e.g. the
  /// defaults of a source tree other than the working directory.
  LoopFiles relative_to(const std::string& dir) const;
};

struct DeploymentConfig {
  LoopConfig loop;
  sim::SamplerConfig scenario;  ///< the rig config's `scenario` section (s_T from its task)
  std::uint64_t episode = 0;    ///< its scenario.episode
};

/// Reads the rig service's config with neuroservo-rig's own reader (sim::load_rig_service_config;
/// rig, scenario, task, period_s and seed are used, the service's mode, steps, frames and
/// command_timeout_s are checked but not used), the calibration, the gains, the gateway's
/// axis_max, and the region parameters of the v1, vh, pfc_predict, pfc_summary and pfc_plan
/// files with those services' own readers (regions/service_config.hpp; every key is checked).
/// Every region of the loop uses `calibration`, and the planner and the cerebellum `gains`: the
/// calibration and gains keys of the region files are checked but not used; pfc_predict's member
/// index is replaced by each member's own; the deadlines have no meaning in lockstep. The
/// episode rules come from the episode monitor's file (its `summary` key is not used). Throws
/// io::ConfigError naming the file and key, or std::runtime_error for an unreadable file.
DeploymentConfig load_deployment(const LoopFiles& files);

}  // namespace neuroservo::evaluation
