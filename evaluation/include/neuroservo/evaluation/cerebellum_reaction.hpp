#pragma once
/// @file cerebellum_reaction.hpp
/// The cerebellum alone (the paper's Fig. 8): from random intrusion states (control::
/// random_intrusions, the kind the repulsion gains were tuned on), a Cerebellum backend drives
/// the pair on the manipulator axis model with exact distances, its drive bounded as the gateway
/// bounds it (norm τ_max). Any backend runs; a reference backend (the teacher) can run in shadow on
/// the same distances, for the decoded torque error along the evaluated backend's own path.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include <neuroservo/control/tuning.hpp>
#include <neuroservo/regions/interfaces.hpp>

namespace neuroservo::evaluation {

struct ReactionOptions {
  int steps = 20;               ///< control steps per episode (the issue's "within 20 steps")
  double exit_tolerance = 0.5;  ///< left the region: r ≥ s_T − this [µm] (the spring settles on s_T)
  double dt = 0.05;             ///< control period [s]
  double tau_max = 2000.0;      ///< drive norm bound (the task's)
  control::AxisParams axis;     ///< translation axis model
};

struct ReactionEpisode {
  double r0 = 0, r_min = 0, r_final = 0;
  int exit_step = -1;          ///< first step with r ≥ s_T − tolerance (−1: never)
  std::vector<Eigen::Vector3d> s;  ///< s_t at every step, s_0 first (steps + 1 entries)
  /// |τ̃ − τ̃_reference| at the steps where either backend was active [µm/s] (empty: no reference).
  std::vector<double> torque_error;
  std::vector<Eigen::Vector3d> torque_error_vec;  ///< τ̃ − τ̃_reference at those steps
};

/// Runs `c` (reset first) on one episode; `reference` (may be null, reset first) sees the same s_t.
ReactionEpisode run_reaction(regions::Cerebellum& c, regions::Cerebellum* reference,
                             const control::IntrusionEpisode& ep, double s_T,
                             const ReactionOptions& o);

struct ReactionSummary {
  int episodes = 0;
  int exited = 0;            ///< left s_T within the steps
  int never_deeper = 0;      ///< r_min ≥ r0 (never deeper than where it started)
  double mean_exit_steps = 0;  ///< over the exited episodes
  int max_exit_steps = 0;
  double final_r_min = 0, final_r_max = 0;
  double torque_error_rms = 0;  ///< over every compared step (0 without a reference)
  Eigen::Vector3d torque_error_mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d torque_error_std = Eigen::Vector3d::Zero();
  long compared_steps = 0;
};
ReactionSummary summarise(const std::vector<ReactionEpisode>& eps);

}  // namespace neuroservo::evaluation
