#include "launch_hosts.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <stdexcept>

namespace fs = std::filesystem;

namespace neuroservo::launch {

namespace {

std::string join(std::vector<std::string> v) {
  std::sort(v.begin(), v.end());
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

/// `name` on $PATH (plus /usr/sbin and /sbin, where iproute2 puts `ip` but a user's PATH may not).
std::string find_on_path(const std::string& name) {
  std::string path = std::getenv("PATH") ? std::getenv("PATH") : "";
  path += ":/usr/sbin:/sbin";
  std::stringstream ss(path);
  for (std::string dir; std::getline(ss, dir, ':');) {
    if (dir.empty()) continue;
    const fs::path p = fs::path(dir) / name;
    if (access(p.c_str(), X_OK) == 0) return p.string();
  }
  return "";
}

}  // namespace

std::vector<std::string> hosts_of(const LaunchSpec& spec) {
  std::vector<std::string> hosts;
  for (const auto& s : spec.services)
    if (!s.host.empty() && std::find(hosts.begin(), hosts.end(), s.host) == hosts.end())
      hosts.push_back(s.host);
  return hosts;
}

std::vector<std::string> apply_placement(LaunchSpec& spec, const Placement& p,
                                         const std::string& self_dir) {
  std::vector<std::string> notes;
  const auto hosts = hosts_of(spec);
  if (!hosts.empty()) {
    for (const auto& s : spec.services)
      if (s.host.empty())
        throw std::invalid_argument(spec.file + ": service " + s.name +
                                    " has no host, though others do: give every service a host "
                                    "(hosts: " + join(hosts) + ") or none");
  }
  if (p.host.empty() && !p.netns) return notes;
  if (hosts.empty())
    throw std::invalid_argument(spec.file + ": " + (p.netns ? "--hosts netns" : "--host") +
                                " needs services placed with 'host:', and this file places none");
  if (!p.host.empty()) {
    if (std::find(hosts.begin(), hosts.end(), p.host) == hosts.end())
      throw std::invalid_argument(spec.file + ": no service on host '" + p.host +
                                  "' (hosts: " + join(hosts) + ")");
    std::erase_if(spec.services, [&](const ServiceSpec& s) { return s.host != p.host; });
    const bool has_main = std::any_of(spec.services.begin(), spec.services.end(),
                                      [](const ServiceSpec& s) { return s.main; });
    if (!has_main)
      notes.push_back("host " + p.host +
                      " has no main service: its services run until stopped (Ctrl-C) or a "
                      "required one dies");
  }
  if (p.netns) {
    if (geteuid() != 0)
      throw std::invalid_argument("--hosts netns needs root (ip netns exec): run it with sudo");
    const std::string ip = find_on_path("ip");
    if (ip.empty())
      throw std::invalid_argument("--hosts netns needs 'ip' (apt-get install iproute2)");
    for (auto& s : spec.services) {
      const std::string ns = p.netns_prefix + s.host;
      if (!fs::exists("/run/netns/" + ns))
        throw std::invalid_argument("host " + s.host + ": no network namespace '" + ns +
                                    "' (make the hosts with: scripts/hosts up " +
                                    std::to_string(hosts.size()) +
                                    (p.netns_prefix == "neuroservo-" ? ""
                                                                     : " --prefix " + p.netns_prefix) +
                                    ")");
      // The launcher resolves a bare exec beside itself first; do that here, since the command is
      // now `ip`, and `ip netns exec` execs the service itself (its pid is the service's).
      std::string exec = s.exec;
      if (exec.find('/') == std::string::npos && fs::exists(fs::path(self_dir) / exec))
        exec = (fs::path(self_dir) / exec).string();
      std::vector<std::string> args{"netns", "exec", ns, exec};
      args.insert(args.end(), s.args.begin(), s.args.end());
      s.exec = ip;
      s.args = std::move(args);
    }
  }
  return notes;
}

}  // namespace neuroservo::launch
