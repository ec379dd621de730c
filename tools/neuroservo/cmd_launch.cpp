/// `neuroservo launch FILE`: see launcher.hpp for the launch-file format.
#include <unistd.h>

#include <filesystem>
#include <iostream>

#include "command.hpp"
#include "launch_check.hpp"
#include "launch_hosts.hpp"
#include "launch_secure.hpp"
#include "launcher.hpp"
#include "neuroservo/io/home.hpp"

namespace {

/// Where bare service names are looked for first: the folder of this neuroservo binary.
std::string self_dir() {
  const auto exe = neuroservo::io::executable_path();
  return exe.empty() ? std::string(".") : exe.parent_path().string();
}

struct LaunchArgs {
  std::string file;
  int domain = -1;
  bool quiet = false;
  bool check = false;
  std::string log_dir;
  neuroservo::launch::Placement placement;
  std::string hosts_mode;
  bool secure = false;
  std::string secure_dir;
};

/// --host / --hosts / --netns-prefix (launch_hosts.hpp).
void add_placement_options(CLI::App& app, LaunchArgs& args) {
  app.add_option("--host", args.placement.host,
                 "start only this host's services (the file's 'host:' keys); run the same file "
                 "on every machine with its own --host");
  app.add_option("--hosts", args.hosts_mode,
                 "netns: start every host's services on this machine, each in the network "
                 "namespace <netns-prefix><host> (scripts/hosts up N; needs root)")
      ->check(CLI::IsMember({"netns"}));
  app.add_option("--netns-prefix", args.placement.netns_prefix,
                 "namespace name prefix for --hosts netns (scripts/hosts --prefix)")
      ->capture_default_str();
}

neuroservo::cli::Registration reg{
    "launch",
    "Start every service of a launch file as its own process (see deploy/local.yaml, the demo; "
    "deploy/teacher.yaml, the same loop on the teachers); Ctrl-C stops them all",
    [](CLI::App& app) {
      auto args = std::make_shared<LaunchArgs>();
      app.add_option("file", args->file,
                     "launch file (YAML), e.g. " + neuroservo::io::resolve_data("deploy/local.yaml"))
          ->required()
          ->check(CLI::ExistingFile);
      app.add_option("--domain", args->domain, "DDS domain id for all services (overrides the file)")
          ->check(CLI::Range(0, 232));
      app.add_option("--log-dir", args->log_dir, "where each service's log goes (overrides the file)");
      add_placement_options(app, *args);
      app.add_flag("--quiet", args->quiet, "do not echo service output (logs are still kept)");
      app.add_flag("--check", args->check,
                   "only check the launch file against the loop declaration: every port has a "
                   "writer and a reader, the ensemble size matches pfc_summary's members, and "
                   "every service's config parses (each service runs with --check-config)");
      CLI::Option* secure = app.add_option("--secure", args->secure_dir,
                     "run every service as a DDS Security participant (PKI-DH, "
                     "Access-Permissions, AES-GCM-GMAC) with its credentials DIR/<service> "
                     "(deploy/security/make-credentials makes them; default DIR: build/security "
                     "of the source tree). Fast DDS 2.9.1 cannot secure a discovery server: "
                     "refused")
          ->expected(0, 1);
      return [args, secure]() -> int {
        args->secure = secure->count() > 0;
        auto spec = neuroservo::launch::load_launch_file(args->file, args->domain);
        if (!args->log_dir.empty()) spec.log_dir = args->log_dir;
        if (args->secure) {
          try {
            neuroservo::launch::make_secure(
                spec, neuroservo::launch::default_security_dir(args->secure_dir));
          } catch (const std::exception& e) {
            std::cerr << "neuroservo launch: " << e.what() << "\n";
            return 2;
          }
        }
        if (args->check) {
          try {  // the placement's own rule: every service a host, or none
            neuroservo::launch::apply_placement(spec, {}, self_dir());
          } catch (const std::invalid_argument& e) {
            std::cerr << "neuroservo launch: " << e.what() << "\n";
            return 2;
          }
          const auto rep = neuroservo::launch::check_launch(spec, self_dir());
          for (const auto& n : rep.notes) std::cout << args->file << ": note: " << n << "\n";
          for (const auto& e : rep.errors) std::cerr << args->file << ": " << e << "\n";
          if (!rep.ok()) return 2;
          std::cout << args->file << ": ok, " << spec.services.size()
                    << " services match the loop declaration\n";
          return 0;
        }
        args->placement.netns = args->hosts_mode == "netns";
        try {
          for (const auto& n : neuroservo::launch::apply_placement(spec, args->placement, self_dir()))
            std::cout << args->file << ": note: " << n << "\n";
        } catch (const std::invalid_argument& e) {
          std::cerr << "neuroservo launch: " << e.what() << "\n";
          return 2;
        }
        return neuroservo::launch::run_launch(spec, self_dir(), args->quiet);
      };
    }};

}  // namespace
