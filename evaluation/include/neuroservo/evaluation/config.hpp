#pragma once
/// @file config.hpp
/// The LoopConfig of a deployment, read from the same files its services read, so the in-process
/// loop and `neuroservo launch deploy/local.yaml` (or deploy/teacher.yaml) run the same
/// configuration.
#include <cstdint>
#include <string>
#include <vector>

#include <neuroservo/evaluation/closed_loop.hpp>
#include <neuroservo/sim/scenario.hpp>

namespace neuroservo::evaluation {

/// The backends every region can run on, each a folder of deploy/config/ with a config for each of
/// the six regions (v1, vh, pfc_predict, pfc_summary, pfc_plan, cerebellum): "teacher", the
/// classical teachers (deploy/teacher.yaml), and "snn", every region on its spiking network with
/// the shipped models (deploy/local.yaml, the demo). `eval avoidance --backends`, `bench loop
/// --backends`.
inline const std::vector<std::string> kBackends{"teacher", "snn"};

/// A deployment's config files. Default-constructed: the neuroservo home's (io::home(): the source
/// tree for an executable of a build tree, share/neuroservo for an installed one), which
/// `neuroservo eval` reads unless told otherwise. A path the user gives replaces one as given (a
/// relative one is taken from the working directory).
struct LoopFiles {
  std::string rig;              ///< rig service config (deploy/config/teacher/rig.yaml)
  std::string calibration;      ///< deploy/config/calibration.yaml
  std::string gains;            ///< config/control/gains.yaml
  std::string gateway;          ///< for axis_max (deploy/config/teacher/gateway.yaml)
  std::string v1;               ///< V1's parameters (deploy/config/<backends>/v1.yaml)
  std::string vh;               ///< VH's parameters (.../vh.yaml)
  std::string pfc_plan;         ///< the planner's parameters (.../pfc_plan.yaml)
  std::string pfc_predict;      ///< each member's (.../pfc_predict.yaml)
  std::string pfc_summary;      ///< ensemble size, q (.../pfc_summary.yaml)
  std::string cerebellum;       ///< its backend (.../cerebellum.yaml)
  std::string episode_monitor;  ///< EpisodeRules (deploy/config/teacher/episode_monitor.yaml)

  /// The home's files, the six region files from deploy/config/<backends>/ (one of kBackends;
  /// std::invalid_argument otherwise, naming them).
  explicit LoopFiles(const std::string& backends = "teacher");
  /// The same files in the tree at `dir` (a source tree, or a folder laid out like
  /// share/neuroservo), whatever the home: the tests take the source tree's.
  static LoopFiles under(const std::string& dir, const std::string& backends = "teacher");
};

struct DeploymentConfig {
  LoopConfig loop;
  sim::SamplerConfig scenario;  ///< the rig config's `scenario` section (s_T from its task)
  std::uint64_t episode = 0;    ///< its scenario.episode
};

/// Reads the rig service's config with neuroservo-rig's own reader (sim::load_rig_service_config;
/// rig, scenario, task, period_s and seed are used, the service's mode, steps, frames,
/// command_timeout_s and max_command_age are checked but not used), the calibration, the gains,
/// the gateway's axis_max, and the region parameters of the v1, vh, pfc_predict, pfc_summary and
/// pfc_plan files with those services' own readers (regions/service_config.hpp; every key is
/// checked).
/// Every region of the loop uses `calibration`, and the planner and the cerebellum `gains`: the
/// calibration and gains keys of the region files are checked but not used; pfc_predict's member
/// index is replaced by each member's own; the deadlines have no meaning in lockstep. The
/// episode rules come from the episode monitor's file (its `summary` key is not used). Throws
/// io::ConfigError naming the file and key, or std::runtime_error for an unreadable file.
DeploymentConfig load_deployment(const LoopFiles& files);

}  // namespace neuroservo::evaluation
