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

/// Parses and runs one command line of the CLI (argv[0] the program name), as main does: its exit
/// status. `eval report` runs the other sub-commands through it, in this process.
int run_command_line(int argc, const char* const* argv);
/// The same for the arguments after the program name.
int run_command_line(const std::vector<std::string>& args);

struct Registration {
  Registration(std::string name, std::string description, Setup setup) {
    registry().push_back({std::move(name), std::move(description), std::move(setup)});
  }
};

}  // namespace neuroservo::cli
