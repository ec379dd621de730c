/// neuroservo: the one CLI of the project. Sub-commands register themselves (command.hpp).
#include "command.hpp"

#include <neuroservo/io/config.hpp>

#include <algorithm>
#include <iostream>
#include <map>

namespace neuroservo::cli {

std::vector<Command>& registry() {
  static std::vector<Command> commands;
  return commands;
}

int run_command_line(int argc, const char* const* argv) {
  CLI::App app{"neuroservo: brain-inspired collision-free planning of two cylinders under two "
               "microscopes, as DDS services"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "neuroservo 0.1.0");
  auto& commands = registry();
  std::sort(commands.begin(), commands.end(),
            [](const Command& a, const Command& b) { return a.name < b.name; });
  std::map<CLI::App*, Run> runs;
  for (auto& c : commands) {
    CLI::App* sub = app.add_subcommand(c.name, c.description);
    runs[sub] = c.setup(*sub);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  for (auto& [sub, run] : runs) {
    if (sub->parsed()) {
      try {
        return run();
      } catch (const neuroservo::io::ConfigError& e) {
        std::cerr << "neuroservo " << sub->get_name() << ": config error: " << e.what() << "\n";
        return 2;
      } catch (const std::exception& e) {
        std::cerr << "neuroservo " << sub->get_name() << ": error: " << e.what() << "\n";
        return 1;
      }
    }
  }
  return 2;
}

int run_command_line(const std::vector<std::string>& args) {
  std::vector<const char*> argv{"neuroservo"};
  for (const auto& a : args) argv.push_back(a.c_str());
  return run_command_line(static_cast<int>(argv.size()), argv.data());
}

}  // namespace neuroservo::cli

int main(int argc, char** argv) { return neuroservo::cli::run_command_line(argc, argv); }
