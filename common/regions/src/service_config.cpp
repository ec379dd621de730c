#include "neuroservo/regions/service_config.hpp"

#include <filesystem>

#ifndef NEUROSERVO_REGIONS_SOURCE_DIR
#define NEUROSERVO_REGIONS_SOURCE_DIR "."
#endif

namespace neuroservo::regions {

namespace fs = std::filesystem;

std::string read_backend(io::ConfigReader& cfg) {
  static const io::Spec<std::string> kBackend{"backend", {"teacher"},
                                              "which implementation runs the region"};
  return io::read(cfg, kBackend, std::string("teacher"));
}

std::string read_path(io::ConfigReader& cfg, const io::Spec<std::string>& spec,
                      const std::string& fallback) {
  const std::string given = io::read(cfg, spec, std::string());
  if (!cfg.has(spec.key)) {
    const fs::path f(fallback);
    return f.is_absolute() ? f.string() : (fs::path(NEUROSERVO_REGIONS_SOURCE_DIR) / f).string();
  }
  const fs::path p(given);
  if (p.empty()) cfg.fail(spec.key, "must be a file path, got an empty string");
  if (p.is_absolute()) return p.string();
  const fs::path base = fs::path(cfg.origin()).parent_path();
  return (base / p).lexically_normal().string();
}

Calibration read_calibration(io::ConfigReader& cfg) {
  static const io::Spec<std::string> kCalibration{
      "calibration", "calibration file, relative to this file (default deploy/config/calibration.yaml)"};
  const std::string path = read_path(cfg, kCalibration, "deploy/config/calibration.yaml");
  try {
    return load_calibration(path);
  } catch (const std::exception& e) {
    cfg.fail("calibration", e.what());
  }
}

control::ControlGains read_gains(io::ConfigReader& cfg) {
  static const io::Spec<std::string> kGains{
      "gains", "controller gains file, relative to this file (default config/control/gains.yaml)"};
  const std::string path = read_path(cfg, kGains, "config/control/gains.yaml");
  try {
    return control::load_gains(path);
  } catch (const std::exception& e) {
    cfg.fail("gains", e.what());
  }
}

}  // namespace neuroservo::regions

namespace neuroservo::regions {

// Each reader reads its region's Params with the class's own declarations (Params::table()), so
// the file and set_params accept the same values and the error names the file's key.

VisualCortexServiceConfig load_visual_cortex_config(io::ConfigReader& cfg) {
  VisualCortexServiceConfig out;
  read_backend(cfg);
  out.calibration = read_calibration(cfg);
  VisualCortexTeacher::Params::table().read(cfg, out.params);
  cfg.finish();
  return out;
}

HighVisualCortexServiceConfig load_high_visual_cortex_config(io::ConfigReader& cfg) {
  HighVisualCortexServiceConfig out;
  read_backend(cfg);
  out.calibration = read_calibration(cfg);
  HighVisualCortexTeacher::Params::table().read(cfg, out.params);
  cfg.finish();
  return out;
}

PredictionMember::Params load_prediction_member_config(io::ConfigReader& cfg) {
  read_backend(cfg);
  PredictionMember::Params p;
  PredictionMember::Params::table().read(cfg, p);
  cfg.finish();
  return p;
}

PredictionSummary::Params load_prediction_summary_config(io::ConfigReader& cfg) {
  read_backend(cfg);
  PredictionSummary::Params p;
  PredictionSummary::Params::table().read(cfg, p);
  cfg.finish();
  return p;
}

PlanningServiceConfig load_planning_config(io::ConfigReader& cfg) {
  PlanningServiceConfig out;
  read_backend(cfg);
  out.calibration = read_calibration(cfg);
  auto& p = out.params;
  p.gains = read_gains(cfg);
  p.s_T = p.gains.s_T;
  p.tau_max = p.gains.tau_max;
  static const io::Spec<double> kDeadline{"deadline_s", io::positive(), "s",
                                          "wait for pfc/prediction of the same step at most this long"};
  out.deadline_s = io::read(cfg, kDeadline, out.deadline_s);
  PlanningTeacher::Params::table().read(cfg, p);
  cfg.finish();
  return out;
}

}  // namespace neuroservo::regions
