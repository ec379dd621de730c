#include "neuroservo/evaluation/config.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <neuroservo/gateway/config.hpp>
#include <neuroservo/io/config.hpp>
#include <neuroservo/io/home.hpp>
#include <neuroservo/regions/service_config.hpp>
#include <neuroservo/sim/rig_service.hpp>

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

namespace {
/// Calls fn(member, path in the home's layout) for every file of `f`, the region files from
/// deploy/config/<backends>/ (checked against kBackends).
template <class Fn>
void for_each_file(LoopFiles& f, const std::string& backends, Fn&& fn) {
  bool known = false;
  std::string names;
  for (const std::string& s : kBackends) {
    known = known || backends == s;
    names += (names.empty() ? "" : ", ") + s;
  }
  if (!known)
    throw std::invalid_argument("backends '" + backends + "': expected one of " + names);
  const std::string r = "deploy/config/" + backends + "/";
  fn(f.rig, "deploy/config/teacher/rig.yaml");
  fn(f.calibration, "deploy/config/calibration.yaml");
  fn(f.gains, "config/control/gains.yaml");
  fn(f.gateway, "deploy/config/teacher/gateway.yaml");
  fn(f.v1, r + "v1.yaml");
  fn(f.vh, r + "vh.yaml");
  fn(f.pfc_plan, r + "pfc_plan.yaml");
  fn(f.pfc_predict, r + "pfc_predict.yaml");
  fn(f.pfc_summary, r + "pfc_summary.yaml");
  fn(f.cerebellum, r + "cerebellum.yaml");
  fn(f.episode_monitor, "deploy/config/teacher/episode_monitor.yaml");
}
}  // namespace

LoopFiles::LoopFiles(const std::string& backends) {
  const io::Home home = io::home();
  for_each_file(*this, backends,
                [&](std::string& p, const std::string& rel) { p = io::resolve_data(rel, home); });
}

LoopFiles LoopFiles::under(const std::string& dir, const std::string& backends) {
  LoopFiles out(backends);
  for_each_file(out, backends, [&](std::string& p, const std::string& rel) {
    p = (std::filesystem::path(dir) / rel).string();
  });
  return out;
}

DeploymentConfig load_deployment(const LoopFiles& files) {
  DeploymentConfig out;
  LoopConfig& lc = out.loop;
  io::ConfigReader reader = reader_of(files.rig);
  const sim::RigServiceConfig rc = sim::load_rig_service_config(reader);
  lc.period_s = rc.period_s;
  lc.render_seed = rc.seed;
  lc.rig = rc.rig;
  lc.task = rc.task;
  out.scenario = rc.scenario.value_or(sim::SamplerConfig{});
  out.scenario.s_T_um = lc.task.s_T;
  out.episode = rc.episode;

  io::ConfigReader gateway_reader = reader_of(files.gateway);
  lc.axis_max = gateway::load_params(gateway_reader).axis_max;  // τ_max comes from the task
  read_text(files.calibration);
  lc.calibration = regions::load_calibration(files.calibration);
  lc.gains = control::parse_gains(read_text(files.gains), files.gains);

  // Each region file with its service's reader: the parameters, and the backend it chose.
  auto region = [](const std::string& file, auto load, auto& params, regions::BackendChoice& b) {
    io::ConfigReader r = reader_of(file);
    const auto c = load(r);
    params = c.params;
    b = c.backend;
  };
  io::ConfigReader v1_reader = reader_of(files.v1);
  const regions::VisualCortexServiceConfig v1c = regions::load_visual_cortex_config(v1_reader);
  lc.v1 = v1c.params;
  lc.backends.v1 = v1c.backend;
  lc.backends.v1_model = v1c.model;
  lc.backends.v1_stages = v1c.stages;
  lc.backends.v1_snn = v1c.snn_params;
  io::ConfigReader vh_reader = reader_of(files.vh);
  const regions::HighVisualCortexServiceConfig vc =
      regions::load_high_visual_cortex_config(vh_reader);
  lc.vh = vc.params;
  lc.backends.vh = vc.backend;
  lc.backends.vh_model = vc.model;
  region(files.pfc_plan, regions::load_planning_config, lc.planner, lc.backends.planner);
  {
    io::ConfigReader plan_reader = reader_of(files.pfc_plan);
    lc.backends.planner_model = regions::load_planning_config(plan_reader).model;
  }
  io::ConfigReader predict_reader = reader_of(files.pfc_predict);
  const regions::PredictionMemberConfig pmc = regions::load_prediction_member_config(predict_reader);
  lc.predictor = pmc.params;
  lc.backends.predictor = pmc.backend;
  lc.backends.predictor_model = pmc.model;
  io::ConfigReader summary_reader = reader_of(files.pfc_summary);
  const regions::PredictionSummaryConfig psc =
      regions::load_prediction_summary_config(summary_reader);
  lc.summary = psc.params;
  lc.backends.summary = psc.backend;
  lc.backends.summary_model = psc.model;
  io::ConfigReader cerebellum_reader = reader_of(files.cerebellum);
  const regions::CerebellumConfig cc = regions::load_cerebellum_config(cerebellum_reader);
  lc.backends.cerebellum = cc.backend;
  lc.backends.cerebellum_model = cc.model;
  io::ConfigReader monitor_reader = reader_of(files.episode_monitor);
  lc.episode = loop::load_episode_monitor_config(monitor_reader).rules;
  return out;
}

}  // namespace neuroservo::evaluation
