#pragma once
/// @file command.hpp
/// Sub-command registry of the `neuroservo` CLI. Each sub-command lives in its own
/// `cmd_<name>.cpp` and registers itself at static-initialisation time:
///
///   static neuroservo::cli::Registration reg{"distance", "Shortest distance of cylinder pairs",
///     [](CLI::App& app) { /* add options */ return [&] { /* run; return exit code */ return 0; }; }};
///
/// The setup function adds options to the sub-command and returns the function that runs it.
#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace neuroservo::cli {

using Run = std::function<int()>;
using Setup = std::function<Run(CLI::App&)>;

struct Command {
  std::string name;
  std::string description;
  Setup setup;
};

std::vector<Command>& registry();

struct Registration {
  Registration(std::string name, std::string description, Setup setup) {
    registry().push_back({std::move(name), std::move(description), std::move(setup)});
  }
};

}  // namespace neuroservo::cli
