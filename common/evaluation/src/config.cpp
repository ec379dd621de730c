#include "neuroservo/evaluation/config.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <neuroservo/gateway/config.hpp>
#include <neuroservo/io/config.hpp>
#include <neuroservo/regions/service_config.hpp>
#include <neuroservo/rig/config.hpp>

namespace neuroservo::evaluation {

namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// A config file's reader, from one read of the file (std::runtime_error when it cannot be read).
io::ConfigReader reader_of(const std::string& path) {
  return io::ConfigReader::from_string(read_text(path), path);
}

}  // namespace

LoopFiles LoopFiles::relative_to(const std::string& dir) const {
  LoopFiles out = *this;
  for (std::string* p : {&out.rig, &out.calibration, &out.gains, &out.gateway, &out.v1, &out.vh,
                         &out.pfc_plan, &out.pfc_predict, &out.pfc_summary, &out.episode_monitor}) {
    if (!std::filesystem::path(*p).is_absolute()) *p = (std::filesystem::path(dir) / *p).string();
  }
  return out;
}

DeploymentConfig load_deployment(const LoopFiles& files) {
  DeploymentConfig out;
  LoopConfig& lc = out.loop;
  io::ConfigReader reader = reader_of(files.rig);
  const rig::RigServiceConfig rc = rig::load_rig_service_config(reader);
  lc.period_s = rc.period_s;
  lc.render_seed = rc.seed;
  lc.rig = rc.rig;
  lc.s_T = rc.s_T;
  lc.tau_max = rc.tau_max;
  out.scenario = rc.scenario.value_or(sim::SamplerConfig{});
  out.scenario.s_T_um = lc.s_T;
  out.episode = rc.episode;

  io::ConfigReader gateway_reader = reader_of(files.gateway);
  lc.axis_max = gateway::load_params(gateway_reader).axis_max;  // τ_max comes from the task
  read_text(files.calibration);
  lc.calibration = regions::load_calibration(files.calibration);
  lc.gains = control::parse_gains(read_text(files.gains), files.gains);

  io::ConfigReader v1_reader = reader_of(files.v1);
  lc.v1 = regions::load_visual_cortex_config(v1_reader).params;
  io::ConfigReader vh_reader = reader_of(files.vh);
  lc.vh = regions::load_high_visual_cortex_config(vh_reader).params;
  io::ConfigReader plan_reader = reader_of(files.pfc_plan);
  lc.planner = regions::load_planning_config(plan_reader).params;
  io::ConfigReader predict_reader = reader_of(files.pfc_predict);
  lc.predictor = regions::load_prediction_member_config(predict_reader);
  io::ConfigReader summary_reader = reader_of(files.pfc_summary);
  lc.summary = regions::load_prediction_summary_config(summary_reader);
  io::ConfigReader monitor_reader = reader_of(files.episode_monitor);
  lc.episode = load_episode_monitor_config(monitor_reader).rules;
  return out;
}

}  // namespace neuroservo::evaluation
