#include "launch_secure.hpp"

#include <neuroservo/dds/security.hpp>
#include <neuroservo/io/home.hpp>

#include <cstdlib>
#include <filesystem>
#include <stdexcept>

namespace fs = std::filesystem;

namespace neuroservo::launch {

std::string default_security_dir(const std::string& given) {
  if (!given.empty()) return given;
  const io::Home h = io::home();
  if (h.kind == io::Home::Kind::source_tree) return (h.dir / "build" / "security").string();
  throw std::runtime_error("--secure needs a credentials directory here (the neuroservo home " +
                           h.describe() +
                           " is no source tree): make one with deploy/security/make-credentials "
                           "OUT and pass --secure OUT");
}

void make_secure(LaunchSpec& spec, const std::string& dir) {
  const char* server = std::getenv("ROS_DISCOVERY_SERVER");
  if ((server && *server) || spec.env.count("ROS_DISCOVERY_SERVER")) {
    throw std::runtime_error(
        "--secure with a discovery server (ROS_DISCOVERY_SERVER) needs Fast DDS >= 2.10; this is "
        "2.9.1: run secure launches with SIMPLE (multicast) discovery");
  }
  if (auto p = spec.env.find("NEUROSERVO_DDS_PARTICIPANT");
      p != spec.env.end() && p->second == "lan_client") {
    throw std::runtime_error(
        "--secure with participant lan_client (a discovery server's client) needs Fast DDS >= "
        "2.10; this is 2.9.1: use a SIMPLE-discovery profile (neuroservo, loopback, lan)");
  }
  for (auto& s : spec.services) {
    const std::string exe = fs::path(s.exec).filename().string();
    if (exe == "fastdds" || exe == "fast-discovery-server") {
      throw std::runtime_error("--secure: service " + s.name +
                               " runs a discovery server (" + exe + "); a secure discovery server "
                               "needs Fast DDS >= 2.10, this is 2.9.1");
    }
    const std::string own = (fs::path(dir) / s.name).string();
    try {
      dds::check_security_dir(own);
    } catch (const std::exception& e) {
      throw std::runtime_error("--secure: service " + s.name + " has no credentials: " + e.what() +
                               " (deploy/security/make-credentials --launch " + spec.file + " " +
                               dir + ")");
    }
    s.env[dds::kSecurityEnv] = fs::absolute(own).string();
  }
}

}  // namespace neuroservo::launch
