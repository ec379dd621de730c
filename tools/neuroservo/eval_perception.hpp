#pragma once
/// @file eval_perception.hpp
/// `neuroservo eval perception` (cmd_eval_perception.cpp: the sub-command and its dispatcher),
/// added to `eval` by cmd_eval.cpp. Each module's part lives in its own file (eval_perception_v1.cpp).
#include <CLI/CLI.hpp>

#include <memory>
#include <string>

namespace neuroservo::cli {

struct EvalPerceptionOptions {
  std::string module, model, data, out;
  int count = 0;      ///< samples of --data used (0: all)
  bool teacher = true;  ///< run the classical teacher on the same samples
  bool plot = true;
};

void add_eval_perception(CLI::App& eval, std::shared_ptr<EvalPerceptionOptions> o, CLI::App** sub);
int run_eval_perception(const EvalPerceptionOptions& o);
/// The v1 part (eval_perception_v1.cpp): Fig. 7 / Table II and Fig. 10 for V1.
int run_eval_perception_v1(const EvalPerceptionOptions& o);

}  // namespace neuroservo::cli
