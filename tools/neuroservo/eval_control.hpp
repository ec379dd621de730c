#pragma once
/// @file eval_control.hpp
/// `neuroservo eval control` (cmd_eval_control.cpp), added to `eval` by cmd_eval.cpp.
#include <CLI/CLI.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <neuroservo/io/home.hpp>
#include <neuroservo/task/task.hpp>

namespace neuroservo::cli {

struct EvalControlOptions {
  std::string module, model, out;
  std::vector<std::string> models;  ///< every --model given (pfc_predict: one a member)
  std::string data;                 ///< pfc_predict: the test set (neuroservo dataset)
  std::string summary;              ///< pfc_predict: a pfc_summary model on the members given
  int count = 0;                    ///< pfc_predict: sequences used (0: all)
  int episodes = 1000;
  int steps = 20;
  std::uint64_t seed = 2;  ///< not the tuning's seed 1
  std::string gains = io::resolve_data("config/control/gains.yaml");
  double tau_max = task::TaskParams{}.tau_max;
  bool plot = true;
};

void add_eval_control(CLI::App& eval, std::shared_ptr<EvalControlOptions> o, CLI::App** sub);
int run_eval_control(const EvalControlOptions& o);

}  // namespace neuroservo::cli
