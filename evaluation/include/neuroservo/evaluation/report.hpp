#pragma once
/// @file report.hpp
/// Scores of the avoidance evaluation: per-controller aggregates over episodes, the paired
/// predictive-vs-baseline comparison the issue asks for, and the file formats (JSON summary, one
/// CSV trace per episode and controller; layout in docs/evaluation.md).
#include <iosfwd>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <neuroservo/evaluation/closed_loop.hpp>

namespace neuroservo::evaluation {

/// Aggregates of one controller over its episodes.
struct ControllerSummary {
  int episodes = 0;
  int episodes_with_collision = 0;
  int collision_steps = 0;
  int episodes_intruding = 0;        ///< r_min ≤ s_T
  double mean_deepest_intrusion_um = 0.0;  ///< over all episodes (0 where none)
  double max_deepest_intrusion_um = 0.0;
  double mean_r_min_um = 0.0, min_r_min_um = 0.0;
  double mean_steps_inside = 0.0;
  int goals_reached = 0;
  double goal_reach_rate = 0.0;
  double mean_steps_to_goal = 0.0;   ///< over reached episodes (NaN when none)
  double median_steps_to_goal = 0.0;
  double mean_final_goal_error_px = 0.0;
  double mean_blind_steps = 0.0;
  int safe_stops = 0;
};

ControllerSummary summarise(const std::vector<EpisodeResult>& results);

/// Paired comparison over the episodes both controllers ran (matched by episode index).
struct Comparison {
  int paired_episodes = 0;
  /// Episodes where either controller came inside s_T, and the mean deepest intrusion of each
  /// over them (the measure); ratio = predictive / baseline (NaN when the baseline's is 0).
  int episodes_either_intrudes = 0;
  double predictive_mean_intrusion_um = 0.0, baseline_mean_intrusion_um = 0.0;
  double ratio = NAN;
  int predictive_shallower = 0;  ///< paired episodes where predictive's intrusion < baseline's
  int predictive_deeper = 0;
};

Comparison compare(const std::vector<EpisodeResult>& predictive,
                   const std::vector<EpisodeResult>& baseline);

/// Fig. 13's episode (the one rule; summary.json's `fig13_episode`, which fig13.py and `eval
/// report` read): of the runs that came inside s_T, the one with the median deepest intrusion
/// (the upper median, ties in run order); with none inside, the first run; -1 for no runs.
int fig13_episode(const std::vector<EpisodeResult>& predictive);

nlohmann::json to_json(const ControllerSummary& s);
nlohmann::json to_json(const Comparison& c);
/// One episode's scores (no trace).
nlohmann::json to_json(const EpisodeResult& r);

/// Shadow mode: each shadowed region's statistics summed over the episodes (members as one),
/// in declaration order; empty when no region was shadowed.
regions::ShadowByRegion summarise_shadow(const std::vector<EpisodeResult>& results);
/// {region: {steps, features: [{name, n, missing, mean, mean_abs, rms, max_abs}]}}: mean is
/// the bias snn − teacher, in each feature's unit (µm, px, rad, µm/s; 0/1 for flags).
nlohmann::json to_json(const regions::ShadowByRegion& shadow);

/// Header and rows of a trace CSV (one row per step; columns documented in docs/evaluation.md).
void write_trace_csv(std::ostream& out, const EpisodeResult& r);
/// Writes the trace to `path` through `path.part`, renamed when complete. Throws
/// std::runtime_error naming the path when it cannot be written.
void save_trace_csv(const std::string& path, const EpisodeResult& r);
/// A trace CSV read back (what write_trace_csv wrote: an empty field is NaN, x_est/x_true
/// unknown where empty), e.g. to test a region on the states a loop visited. Throws
/// std::runtime_error naming `where` and the line for a missing column or a malformed field.
std::vector<StepRecord> read_trace_csv(std::istream& in, const std::string& where);
std::vector<StepRecord> load_trace_csv(const std::string& path);
/// One trace file of an eval run: DIR/traces/episode_<NNNN>_<controller>.csv.
struct TraceFile {
  std::string path;
  int episode = 0;
  std::string controller;
};
/// The trace files of an eval avoidance run (`dir` its --out, or its traces/ folder),
/// by episode then controller; `controller` non-empty keeps only its traces. Throws
/// std::runtime_error naming `dir` when it holds none.
std::vector<TraceFile> find_traces(const std::string& dir, const std::string& controller = "");
/// The states a run visited: the steps of its traces (find_traces(dir)) with true r <= max_r_um
/// whose truth (r, s) and features x are known, x being V1's published ones (v1_x) or the truth's.
struct TraceStates {
  struct State {
    int episode = 0;
    StepRecord step;
  };
  std::vector<State> states;
  std::size_t files = 0;
  long unknown = 0;  ///< steps skipped: no truth or unknown features
  long beyond = 0;   ///< steps skipped: true r > max_r_um
};
TraceStates load_trace_states(const std::string& dir, double max_r_um, bool v1_x);
/// The trace's spikes (LoopConfig::record_spikes), one row per spike: k, network, layer,
/// neurons, T, t (step within the window), neuron; written as save_trace_csv writes.
void write_spikes_csv(std::ostream& out, const EpisodeResult& r);
void save_spikes_csv(const std::string& path, const EpisodeResult& r);

}  // namespace neuroservo::evaluation
