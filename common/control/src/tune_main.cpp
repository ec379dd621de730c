// neuroservo_control_tune: runs neuroservo::control::tune_gains and writes the gains YAML
// (config/control/gains.yaml). Usage: neuroservo_control_tune [--seed N] [--out PATH]
#include <CLI/CLI.hpp>
#include <iostream>

#include "neuroservo/control/tuning.hpp"

int main(int argc, char** argv) {
  CLI::App app{"Tune the teacher controllers of SPEC section 3 and write their gains as YAML"};
  neuroservo::control::TuningOptions opt;
  std::string out = "config/control/gains.yaml";
  app.add_option("--seed", opt.repulsion.seed, "random intrusion episodes seed");
  app.add_option("--episodes", opt.repulsion.episodes, "episodes per loss evaluation");
  app.add_option("--evaluations", opt.repulsion.max_evaluations, "Nelder-Mead budget");
  app.add_option("--out", out, "output YAML path");
  CLI11_PARSE(app, argc, argv);
  const auto rep = neuroservo::control::tune_gains(opt);
  std::string cmd = "neuroservo_control_tune";
  for (int i = 1; i < argc; ++i) cmd += std::string(" ") + argv[i];
  neuroservo::control::save_gains(out, rep.gains, rep.header(cmd));
  std::cout << rep.header(cmd) << "\nwritten to " << out << "\n";
  return 0;
}
