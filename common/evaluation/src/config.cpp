#include "neuroservo/evaluation/config.hpp"

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

#include <neuroservo/io/config.hpp>

namespace neuroservo::evaluation {

namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

DeploymentConfig load_deployment(const LoopFiles& files) {
  DeploymentConfig out;
  LoopConfig& lc = out.loop;
  read_text(files.rig);
  io::ConfigReader cfg = io::ConfigReader::from_file(files.rig);
  cfg.get<std::string>("mode", "lockstep");
  cfg.get<long long>("steps", 0);
  cfg.get<bool>("frames", true);
  cfg.get<double>("command_timeout_s", 1.0);
  lc.period_s = cfg.get_positive("period_s", lc.period_s);
  lc.render_seed = cfg.get<std::uint64_t>("seed", lc.render_seed);
  if (auto node = cfg.raw("rig")) {
    try {
      lc.rig = sim::from_yaml(*node);
    } catch (const std::invalid_argument& e) {
      throw io::ConfigError(cfg.origin() + ": key 'rig': " + e.what());
    }
  }
  if (auto node = cfg.raw("scenario")) {
    YAML::Node copy = YAML::Clone(*node);
    if (copy.IsMap() && copy["episode"]) {
      const long long e = copy["episode"].as<long long>();
      if (e < 0) cfg.fail("scenario.episode", "must be >= 0, got " + std::to_string(e));
      out.episode = static_cast<std::uint64_t>(e);
      copy.remove("episode");
    }
    try {
      out.scenario = sim::sampler_from_yaml(copy);
    } catch (const std::invalid_argument& e) {
      throw io::ConfigError(cfg.origin() + ": key 'scenario': " + e.what());
    }
  }
  auto task = cfg.section("task");
  lc.s_T = task.get_positive("s_T", lc.s_T);
  lc.tau_max = task.get_positive("tau_max", lc.tau_max);
  task.finish();
  cfg.finish();
  out.scenario.s_T_um = lc.s_T;

  read_text(files.gateway);
  const YAML::Node gw = YAML::LoadFile(files.gateway);
  if (const YAML::Node a = gw["axis_max"]) {
    if (!a.IsSequence() || a.size() != 10)
      throw io::ConfigError(files.gateway + ": key 'axis_max': must be a list of 10 numbers > 0");
    for (int i = 0; i < 10; ++i) lc.axis_max[i] = a[i].as<double>();
  }
  read_text(files.calibration);
  lc.calibration = regions::load_calibration(files.calibration);
  lc.gains = control::parse_gains(read_text(files.gains), files.gains);
  return out;
}

}  // namespace neuroservo::evaluation
