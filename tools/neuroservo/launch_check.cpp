#include "launch_check.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>

#include <neuroservo/gateway/config.hpp>
#include <neuroservo/io/config.hpp>
#include <neuroservo/loop/declaration.hpp>
#include <neuroservo/regions/service_config.hpp>

namespace neuroservo::launch {

namespace fs = std::filesystem;

namespace {

std::string resolve(const std::string& exec, const std::string& self_dir) {
  if (exec.find('/') != std::string::npos) return exec;
  const fs::path beside = fs::path(self_dir) / exec;
  if (fs::exists(beside)) return beside.string();
  return exec;  // execvp searches $PATH
}

/// The value after `--config` in a service's arguments, empty when none.
std::string config_arg(const ServiceSpec& s) {
  for (std::size_t i = 0; i + 1 < s.args.size(); ++i)
    if (s.args[i] == "--config") return s.args[i + 1];
  return {};
}

/// Runs `exec args... --check-config` with the launch's environment; returns its exit status
/// and its output (stdout and stderr).
std::pair<int, std::string> run_check(const std::string& exec, const std::vector<std::string>& args,
                                      const std::map<std::string, std::string>& env) {
  int fd[2];
  if (pipe(fd) != 0) throw std::runtime_error("pipe failed");
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    dup2(fd[1], 1);
    dup2(fd[1], 2);
    close(fd[0]);
    close(fd[1]);
    for (const auto& [k, v] : env) setenv(k.c_str(), v.c_str(), 1);
    std::vector<std::string> all{exec};
    all.insert(all.end(), args.begin(), args.end());
    all.push_back("--check-config");
    all.push_back("--log-level");
    all.push_back("warn");
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    execvp(argv[0], argv.data());
    std::fprintf(stderr, "cannot run '%s'\n", exec.c_str());
    _exit(127);
  }
  close(fd[1]);
  std::string out;
  std::array<char, 4096> buf{};
  for (ssize_t n; (n = read(fd[0], buf.data(), buf.size())) > 0;) out.append(buf.data(), n);
  close(fd[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : 128, out};
}

/// A Fast DDS discovery server run as a service (deploy/hosts/discovery.yaml): `fastdds discovery`
/// or the binary it runs, fast-discovery-server. It has no loop ports to check.
bool is_discovery_server(const ServiceSpec& svc) {
  const std::string exe = fs::path(svc.exec).filename().string();
  return exe == "fast-discovery-server" ||
         (exe == "fastdds" && !svc.args.empty() && svc.args.front() == "discovery");
}

}  // namespace

CheckReport check_launch(const LaunchSpec& spec, const std::string& self_dir) {
  CheckReport rep;
  const loop::Declaration& decl = loop::Declaration::get();
  std::map<std::string, std::vector<std::string>> writers, readers;  // topic -> services
  struct Launched {
    const ServiceSpec* svc;
    const loop::Node* node;
    std::vector<std::string> inputs;  // topics
    std::set<std::string> optional;   // inputs it does without (the gateway's optional ones)
  };
  std::vector<Launched> launched;
  std::vector<const ServiceSpec*> members;
  const ServiceSpec* summary = nullptr;

  for (const auto& svc : spec.services) {
    const loop::Node* node =
        decl.node_of_executable(svc.exec, svc.args.empty() ? "" : svc.args.front());
    if (!node && is_discovery_server(svc)) {  // DDS infrastructure, no loop ports
      rep.notes.push_back("service '" + svc.name + "': a Fast DDS discovery server (no loop ports)");
      continue;
    }
    if (!node) {
      rep.errors.push_back("service '" + svc.name + "' (" + svc.exec +
                           "): not a node of the loop declaration (common/loop)");
      continue;
    }
    Launched l{&svc, node, {}, {}};
    for (const auto& b : node->inputs) l.inputs.push_back(b.topic);
    // The gateway reads the topics its config lists (its `goal` port stays the declared one).
    if (node->name == "gateway") {
      const std::string cfg = config_arg(svc);
      if (!cfg.empty()) {
        try {
          io::ConfigReader r = io::ConfigReader::from_file(cfg);
          const gateway::GatewayParams gp = gateway::load_params(r);
          l.inputs = {decl.input("gateway", "goal").topic};
          for (const auto& in : gp.inputs) {
            l.inputs.push_back(in.topic);
            if (!in.required) l.optional.insert(in.topic);
          }
        } catch (const std::exception&) {
          // reported by its --check-config run below
        }
      }
    }
    // A recorder records what runs: none of its inputs needs a writer.
    if (node->name == "record") l.optional.insert(l.inputs.begin(), l.inputs.end());
    for (const auto& t : l.inputs) readers[t].push_back(svc.name);
    for (const auto& b : node->outputs) writers[b.topic].push_back(svc.name);
    if (node->member) members.push_back(&svc);
    if (node->name == "pfc_summary") summary = &svc;
    launched.push_back(l);

    // The service's own reader on its config.
    if (node->executable.rfind("neuroservo ", 0) == 0) {
      rep.notes.push_back("service '" + svc.name + "' (" + node->executable +
                          "): a CLI sub-command; its options are checked when it runs");
      continue;
    }
    const auto [rc, out] = run_check(resolve(svc.exec, self_dir), svc.args, spec.env);
    if (rc != 0) rep.errors.push_back("service '" + svc.name + "': " + out);
  }

  // Ports.
  for (const auto& l : launched) {
    for (const auto& t : l.inputs) {
      if (writers.count(t)) continue;
      if (l.optional.count(t))
        rep.notes.push_back("service '" + l.svc->name + "' reads " + t +
                            " (optional), which no service of this launch writes");
      else
        rep.errors.push_back("service '" + l.svc->name + "' reads " + t +
                             ", which no service of this launch writes");
    }
    for (const auto& b : l.node->outputs)
      if (b.needs_reader && !readers.count(b.topic))
        rep.errors.push_back("service '" + l.svc->name + "' writes " + b.topic +
                             ", which no service of this launch reads");
  }

  // The ensemble: as many members as the summary expects, each with its own index.
  if (summary) {
    const std::string cfg = config_arg(*summary);
    try {
      io::ConfigReader r = cfg.empty() ? io::ConfigReader(YAML::Node(YAML::NodeType::Map), "<defaults>")
                                       : io::ConfigReader::from_file(cfg);
      const int expected = regions::load_prediction_summary_config(r).params.expected_members;
      if (static_cast<int>(members.size()) != expected)
        rep.errors.push_back("pfc_summary '" + summary->name + "' expects " +
                             std::to_string(expected) + " members (" + (cfg.empty() ? "default" : cfg) +
                             ": members), the launch runs " + std::to_string(members.size()) +
                             " pfc_predict services");
    } catch (const std::exception&) {
      // its config error is reported by its --check-config run
    }
  } else if (!members.empty()) {
    rep.errors.push_back("the launch runs " + std::to_string(members.size()) +
                         " pfc_predict services but no pfc_summary");
  }
  std::map<std::string, std::string> index_of;  // --member value -> service
  for (const auto* m : members) {
    std::string index = "config";
    for (std::size_t i = 0; i + 1 < m->args.size(); ++i)
      if (m->args[i] == "--member") index = m->args[i + 1];
    if (index == "config") continue;
    if (!index_of.emplace(index, m->name).second)
      rep.errors.push_back("pfc_predict services '" + index_of[index] + "' and '" + m->name +
                           "' both run --member " + index);
  }
  return rep;
}

}  // namespace neuroservo::launch
