#pragma once
/// @file train_ppo.hpp
/// `neuroservo train cerebellum --ppo --from MODEL --episodes N --out MODEL2`: the second
/// training stage (PPO fine-tuning, evaluation/cerebellum_ppo.hpp) as options of `train`
/// (cmd_train.cpp adds them and hands --ppo runs here; cmd_train_ppo.cpp).
#include <CLI/CLI.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include <neuroservo/evaluation/cerebellum_ppo.hpp>

namespace neuroservo::cli::train_ppo {

struct Options {
  std::string from;    ///< the STBP-trained model to fine-tune
  std::string rig;     ///< rig config (task, the loop's rig); empty: the home's
  std::string gains;   ///< gains file (the teacher, dt); empty: the home's
  std::string env = "loop";
  bool gamma_c_given = false;
  evaluation::CerebellumPpoOptions ppo;
  /// The options added (to tell, without --ppo, that one of them was given).
  std::vector<CLI::Option*> added;
};

/// Adds the PPO options to `train` (--seed, --resume, --out and -j are train's own).
void add_options(CLI::App& app, Options& o);
/// The footer text: what PPO does, its episodes and the exact rewards.
std::string help();
/// Runs the fine-tuning; `module` must be cerebellum. Returns the exit code (errors throw).
int run(Options o, const std::string& module, const std::string& out, bool resume,
        std::uint64_t seed, int jobs, const std::string& command_line);

}  // namespace neuroservo::cli::train_ppo
