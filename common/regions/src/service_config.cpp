#include "neuroservo/regions/service_config.hpp"

#include <filesystem>

#include <neuroservo/io/home.hpp>

namespace neuroservo::regions {

namespace fs = std::filesystem;

BackendChoice read_backend(io::ConfigReader& cfg) {
  BackendChoice out;
  const std::string b = cfg.get_choice("backend", to_string(out.backend), kBackendValues);
  out.backend = b == "snn" ? Backend::snn : Backend::teacher;
  out.where = cfg.origin() + ": key '" + cfg.full_key("backend") + "'";
  return out;
}

std::string read_path(io::ConfigReader& cfg, const std::string& key, const std::string& fallback) {
  if (!cfg.has(key)) return io::resolve_data(fallback);
  const fs::path p(cfg.get<std::string>(key, ""));
  if (p.empty()) cfg.fail(key, "must be a file path, got an empty string");
  if (p.is_absolute()) return p.string();
  const fs::path base = fs::path(cfg.origin()).parent_path();
  return (base / p).lexically_normal().string();
}

ModelChoice read_model(io::ConfigReader& cfg, const BackendChoice& backend,
                       const std::string& train_command) {
  ModelChoice out;
  out.where = cfg.origin() + ": key '" + cfg.full_key("model") + "'";
  if (backend.backend == Backend::teacher) {
    if (cfg.has("model")) cfg.fail("model", "is used only with backend: snn (backend is teacher)");
    return out;
  }
  if (!cfg.has("model"))
    cfg.fail("model", "is required with backend: snn (a model file made by `" + train_command + "`)");
  out.path = read_path(cfg, "model", "");
  return out;
}

namespace {
/// The error of a path key's file, saying where a default came from and how to choose another.
[[noreturn]] void fail_path(io::ConfigReader& cfg, const std::string& key, bool given,
                            const std::string& what) {
  if (given) cfg.fail(key, what);
  cfg.fail(key, what + " (" + io::default_hint("set the key '" + key + "'") + ")");
}
}  // namespace

Calibration read_calibration(io::ConfigReader& cfg) {
  const bool given = cfg.has("calibration");
  const std::string path = read_path(cfg, "calibration", "deploy/config/calibration.yaml");
  try {
    return load_calibration(path);
  } catch (const std::exception& e) {
    fail_path(cfg, "calibration", given, e.what());
  }
}

control::ControlGains read_gains(io::ConfigReader& cfg) {
  const bool given = cfg.has("gains");
  const std::string path = read_path(cfg, "gains", "config/control/gains.yaml");
  try {
    return control::load_gains(path);
  } catch (const std::exception& e) {
    fail_path(cfg, "gains", given, e.what());
  }
}

}  // namespace neuroservo::regions

namespace neuroservo::regions {

VisualCortexServiceConfig load_visual_cortex_config(io::ConfigReader& cfg) {
  VisualCortexServiceConfig out;
  out.backend = read_backend(cfg);
  out.calibration = read_calibration(cfg);
  auto& p = out.params;
  p.identity_max_mismatch_um =
      cfg.get_positive("identity_max_mismatch_um", p.identity_max_mismatch_um);
  p.extractor.smooth_sigma_px =
      cfg.get_in("smooth_sigma_px", p.extractor.smooth_sigma_px, 0.0, 10.0);
  p.hidden_motion = cfg.get_choice("hidden_motion", p.hidden_motion, p.kHiddenMotionValues);
  p.gate_px = cfg.get_in("gate_px", p.gate_px, 0.0, 1000.0);
  p.gate_growth_px = cfg.get_in("gate_growth_px", p.gate_growth_px, 0.0, 1000.0);
  cfg.finish();
  return out;
}

HighVisualCortexServiceConfig load_high_visual_cortex_config(io::ConfigReader& cfg) {
  HighVisualCortexServiceConfig out;
  out.backend = read_backend(cfg);
  out.calibration = read_calibration(cfg);
  out.params.direction =
      cfg.get_choice("direction", out.params.direction, out.params.kDirectionValues);
  cfg.finish();
  return out;
}

PredictionMemberConfig load_prediction_member_config(io::ConfigReader& cfg) {
  PredictionMemberConfig out;
  out.backend = read_backend(cfg);
  PredictionMemberTeacher::Params& p = out.params;
  p.member = static_cast<int>(cfg.get_in("member", p.member, 0, 1000));
  p.horizon = static_cast<int>(cfg.get_in("horizon", p.horizon, 1, 100));
  p.order = static_cast<int>(cfg.get_in("order", p.order, -1, 2));
  p.history = static_cast<int>(cfg.get_in("history", p.history, 0, 5));
  if (out.backend.backend == Backend::snn)
    for (const char* k : {"order", "history"})  // the teacher's fit; a network has none
      if (cfg.has(k)) cfg.fail(k, "is used only with backend: teacher (backend is snn)");
  out.model = read_model(cfg, out.backend, "neuroservo train pfc_predict --member i");
  cfg.finish();
  return out;
}

PredictionSummaryConfig load_prediction_summary_config(io::ConfigReader& cfg) {
  PredictionSummaryConfig out;
  out.backend = read_backend(cfg);
  PredictionSummary::Params& p = out.params;
  p.expected_members = static_cast<int>(cfg.get_in("members", p.expected_members, 1, 1000));
  p.horizon = static_cast<int>(cfg.get_in("horizon", p.horizon, 1, 100));
  p.deadline_s = cfg.get_positive("deadline_s", p.deadline_s);
  cfg.finish();
  return out;
}

PlanningServiceConfig load_planning_config(io::ConfigReader& cfg) {
  PlanningServiceConfig out;
  out.backend = read_backend(cfg);
  out.calibration = read_calibration(cfg);
  auto& p = out.params;
  p.gains = read_gains(cfg);
  p.s_T = p.gains.s_T;
  p.tau_max = p.gains.tau_max;
  out.deadline_s = cfg.get_positive("deadline_s", out.deadline_s);
  p.saturation = cfg.get_choice("saturation", p.saturation, p.kSaturationValues);
  p.blind_policy = cfg.get_choice("blind_policy", p.blind_policy, p.kBlindPolicyValues);
  p.max_blind_steps = static_cast<int>(cfg.get_in("max_blind_steps", p.max_blind_steps, 0, 10000));
  p.stall_steps = static_cast<int>(cfg.get_in("stall_steps", p.stall_steps, 0, 10000));
  p.retreat_steps = static_cast<int>(cfg.get_in("retreat_steps", p.retreat_steps, 1, 10000));
  p.retreat_drive = cfg.get_in("retreat_drive", p.retreat_drive, 0, 1e6);
  p.max_retreats = static_cast<int>(cfg.get_in("max_retreats", p.max_retreats, 0, 10000));
  p.retreat_along = cfg.get_choice("retreat_along", p.retreat_along, p.kRetreatAlongValues);
  p.boundary_attraction =
      cfg.get_choice("boundary_attraction", p.boundary_attraction, p.kBoundaryAttractionValues);
  p.boundary_band_um = cfg.get_in("boundary_band_um", p.boundary_band_um, 0, 1e6);
  cfg.finish();
  return out;
}

CerebellumConfig load_cerebellum_config(io::ConfigReader& cfg) {
  CerebellumConfig out;
  out.backend = read_backend(cfg);
  out.gains = read_gains(cfg);
  out.model = read_model(cfg, out.backend, "neuroservo train cerebellum");
  cfg.finish();
  return out;
}

}  // namespace neuroservo::regions
