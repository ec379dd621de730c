#pragma once
/// @file eval_perception.hpp
/// `neuroservo eval perception` (cmd_eval_perception.cpp: the sub-command and its dispatcher),
/// added to `eval` by cmd_eval.cpp: a perception region's spiking network against the truth and
/// its classical teacher on a test set (the paper's Fig. 7 and Table II, Fig. 10's layer
/// statistics). One part per module (eval_perception_v1.cpp, eval_perception_vh.cpp).
#include <CLI/CLI.hpp>

#include <memory>
#include <string>

#include <neuroservo/regions/visual_cortex_snn.hpp>
#include <vector>

namespace neuroservo::cli {

struct EvalPerceptionOptions {
  std::string module, model, data, out;
  /// A service config with backend: snn (deploy/config/snn/v1.yaml, vh.yaml): its model files
  /// and stage keys stand for --model, --fovea, --axis and the stages' options.
  std::string config;
  /// vh: instead of --data, the states of eval avoidance's traces (DIR/traces/episode_*.csv)
  /// with true r <= max_r_um, their x the truth's (trace_x "true") or V1's ("v1").
  std::string traces, trace_x = "true";
  double max_r_um = 1500.0;
  int count = 0;      ///< samples of --data (or --traces) used (0: all)
  bool teacher = true;  ///< run the classical teacher on the same samples
  bool plot = true;
  std::vector<std::string> fovea;  ///< v1: the foveal stages' models, coarse to fine (none: global only)
  std::string axis;  ///< v1 with fovea: the axis stage's model (empty: none)
  regions::VisualCortexSnn::Params v1;  ///< v1: the stages' parameters (--fovea-passes, --axis-*)
};

void add_eval_perception(CLI::App& eval, std::shared_ptr<EvalPerceptionOptions> o, CLI::App** sub);
int run_eval_perception(const EvalPerceptionOptions& o);
/// The v1 part (eval_perception_v1.cpp): Fig. 7 / Table II and Fig. 10 for V1.
int run_eval_perception_v1(const EvalPerceptionOptions& o);
/// The vh part: DIR/perception_vh.json, vh_errors.csv, fig7_vh.png, fig10_vh.png.
int run_eval_perception_vh(const EvalPerceptionOptions& o);

}  // namespace neuroservo::cli
