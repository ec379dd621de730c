#pragma once
/// @file eval_report.hpp
/// `neuroservo eval report` (cmd_eval_report.cpp), added to `eval` by cmd_eval.cpp: every
/// evaluation of the paper's figures run on the shipped spiking networks, one after the other in
/// this process (cli::run_command_line), and one page, DIR/report.md, with each figure and a table
/// of our numbers beside the paper's (SPEC §6).
#include <CLI/CLI.hpp>

#include <memory>
#include <string>

namespace neuroservo::cli {

struct EvalReportOptions {
  std::string out;
  /// Which networks: "compact" (the shipped models, deploy/config/snn). "paper" is refused until
  /// paper-scale models exist (none is trained here).
  std::string preset = "compact";
  /// The regions' snn configs (v1.yaml, vh.yaml, cerebellum.yaml, pfc_predict.yaml,
  /// pfc_summary.yaml, pfc_plan.yaml); empty: the home's deploy/config/snn.
  std::string snn_dir;
  int episodes = 200;  ///< closed-loop episodes (Fig. 11), each with both controllers
  bool quick = false;  ///< a few samples of everything: checks the pipeline in minutes
  bool resume = false;  ///< skip the steps an earlier run of the same DIR finished
  int jobs = 0;         ///< threads of the datasets and the closed loop (0: one per core)
};

void add_eval_report(CLI::App& eval, std::shared_ptr<EvalReportOptions> o, CLI::App** sub);
int run_eval_report(const EvalReportOptions& o);

}  // namespace neuroservo::cli
