#pragma once
/// @file gains.hpp
/// The tuned gains of every teacher controller in one record, as stored in
/// config/control/gains.yaml, and its YAML reader/writer (yaml-cpp). Geometry that belongs to the
/// rig (R_m, the image Jacobians) and the task (s_T, τ_max: task::TaskParams, the rig config's
/// `task:` published on task/goal) are not stored here; they are passed in when building Params.
#include <Eigen/Core>
#include <array>
#include <iosfwd>
#include <string>

#include "neuroservo/control/attraction.hpp"
#include "neuroservo/control/baseline.hpp"
#include "neuroservo/control/predictive.hpp"
#include "neuroservo/control/repulsion.hpp"
#include "neuroservo/task/task.hpp"

namespace neuroservo::control {

struct ControlGains {
  double dt = 0.05;  ///< control period [s]
  // Repulsion (eqs. 13–15)
  Eigen::Matrix3d K_rs = Eigen::Matrix3d::Identity() * 4.0;
  Eigen::Matrix3d K_rd = Eigen::Matrix3d::Identity() * 0.2;
  double epsilon = 800.0;
  // Attraction (eq. 16): one scalar per block [u_a, u_b, α_a, α_b] [1/s]
  std::array<double, 4> K_ap{4.0, 4.0, 4.0, 4.0};
  std::array<double, 4> K_ai{2.0, 2.0, 2.0, 2.0};
  // Predictive repulsion (eqs. 17–18)
  Eigen::Matrix3d K_ar = Eigen::Matrix3d::Identity();
  double sigma0 = 13.6;
  // Baseline (ref. [6])
  double baseline_k_s = 4.0;
  double baseline_k_d = 0.2;

  /// The controllers' Params: these gains with the task's s_T (which no gains file carries).
  RepulsionParams repulsion_params(const task::TaskParams& task,
                                   const Eigen::Matrix3d& R_m = Eigen::Matrix3d::Identity()) const;
  AttractionParams attraction_params(const ImageJacobians& J) const;
  PredictiveParams predictive_params(const task::TaskParams& task,
                                     const Eigen::Matrix3d& R_m = Eigen::Matrix3d::Identity()) const;
  BaselineParams baseline_params(const task::TaskParams& task,
                                 const Eigen::Matrix3d& R_m = Eigen::Matrix3d::Identity()) const;

  /// The file's keys (dt, repulsion.*, attraction.*, predictive.*, baseline.*), each
  /// bound to the declaration of the controller parameter it becomes (RepulsionParams::table()
  /// etc.): one range per parameter, for the controllers' checks and for this file.
  static const io::Table<ControlGains>& table();
};

/// Reads a gains file through io::ConfigReader: every key is required, unknown keys are
/// rejected, and each value is checked against the controllers' own declarations (table()), so an
/// error names the file, the full key and the allowed range, e.g. "gains.yaml: key
/// 'predictive.sigma0' must be > 0 and finite, got -1" (io::ConfigError). A file that still sets
/// s_T or tau_max is refused naming the key: they are the task's (rig.yaml `task:`).
ControlGains parse_gains(io::ConfigReader& cfg);
/// The same from YAML text; `source` names the file in error messages.
ControlGains parse_gains(const std::string& yaml_text, const std::string& source = "<string>");
/// Reads a gains file (throws std::runtime_error if it cannot be read, else as parse_gains).
ControlGains load_gains(const std::string& path);

/// Writes the gains as YAML; `header` is written first as '#' comment lines (seed, command, loss).
void write_gains_yaml(std::ostream& out, const ControlGains& gains, const std::string& header);
void save_gains(const std::string& path, const ControlGains& gains, const std::string& header);

}  // namespace neuroservo::control
