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
#include <neuroservo/io/param.hpp>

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

/// A CLI11 check of an option that sets a declared parameter: the range of its io::Spec (the
/// one the class checks and its config key reads), so the option's range is not written again.
/// "must be in [0, 3.2], got 4" as the config reader says it.
template <class T>
CLI::Validator in_range(const io::Spec<T>& spec) {
  constexpr bool integer = std::is_integral_v<T>;
  const io::Range r = spec.range;
  return CLI::Validator(
      [r](std::string& text) -> std::string {
        double v = 0;
        try {
          std::size_t used = 0;
          v = std::stod(text, &used);
          if (used != text.size()) return "not a number: " + text;
        } catch (const std::exception&) {
          return "not a number: " + text;
        }
        return r.contains(v) ? std::string() : r.violation(v, integer);
      },
      r.text(integer));
}

struct Registration {
  Registration(std::string name, std::string description, Setup setup) {
    registry().push_back({std::move(name), std::move(description), std::move(setup)});
  }
};

}  // namespace neuroservo::cli
