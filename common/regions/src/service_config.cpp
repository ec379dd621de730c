#include "neuroservo/regions/service_config.hpp"
#include "neuroservo/regions/shadow.hpp"

#include <filesystem>

#include <neuroservo/io/home.hpp>

namespace neuroservo::regions {

namespace fs = std::filesystem;

BackendChoice read_backend(io::ConfigReader& cfg) {
  static const io::Spec<Backend> kBackend{"backend", kBackendValues,
                                          "which implementation runs the region (backends.hpp)"};
  static const io::Spec<std::string> kShadow{
      "shadow", kShadowValues,
      "teacher: run the teacher beside the network and publish their disagreement on "
      "<region>/shadow (shadow.hpp); backend: snn only"};
  BackendChoice out;
  out.backend = io::read(cfg, kBackend, out.backend);
  out.where = cfg.origin() + ": key '" + cfg.full_key("backend") + "'";
  out.shadow_teacher = io::read(cfg, kShadow, std::string("none")) == "teacher";
  if (out.shadow_teacher && out.backend != Backend::snn)
    cfg.fail("shadow", "teacher needs backend: snn (the teacher cannot shadow itself)");
  return out;
}

std::string read_path(io::ConfigReader& cfg, const io::Spec<std::string>& spec,
                      const std::string& fallback) {
  const std::string given = io::read(cfg, spec, std::string());
  if (!cfg.has(spec.key)) return io::resolve_data(fallback);
  const fs::path p(given);
  if (p.empty()) cfg.fail(spec.key, "must be a file path, got an empty string");
  if (p.is_absolute()) return p.string();
  const fs::path base = fs::path(cfg.origin()).parent_path();
  return (base / p).lexically_normal().string();
}

ModelChoice read_model(io::ConfigReader& cfg, const BackendChoice& backend,
                       const std::string& train_command) {
  static const io::Spec<std::string> kModel{
      "model", "the snn backend's model file (neuroservo train), relative to this file; snn only"};
  ModelChoice out;
  out.where = cfg.origin() + ": key '" + cfg.full_key("model") + "'";
  if (backend.backend == Backend::teacher) {
    if (cfg.has("model")) cfg.fail("model", "is used only with backend: snn (backend is teacher)");
    return out;
  }
  if (!cfg.has("model"))
    cfg.fail("model", "is required with backend: snn (a model file made by `" + train_command + "`)");
  out.path = read_path(cfg, kModel, "");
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
  static const io::Spec<std::string> kCalibration{
      "calibration", "calibration file, relative to this file (default deploy/config/calibration.yaml)"};
  const std::string path = read_path(cfg, kCalibration, "deploy/config/calibration.yaml");
  try {
    return load_calibration(path);
  } catch (const std::exception& e) {
    fail_path(cfg, "calibration", given, e.what());
  }
}

control::ControlGains read_gains(io::ConfigReader& cfg) {
  const bool given = cfg.has("gains");
  static const io::Spec<std::string> kGains{
      "gains", "controller gains file, relative to this file (default config/control/gains.yaml)"};
  const std::string path = read_path(cfg, kGains, "config/control/gains.yaml");
  try {
    return control::load_gains(path);
  } catch (const std::exception& e) {
    fail_path(cfg, "gains", given, e.what());
  }
}

}  // namespace neuroservo::regions

namespace neuroservo::regions {

// Each reader reads its region's Params with the class's own declarations (Params::table()), so
// the file and set_params accept the same values and the error names the file's key.

VisualCortexServiceConfig load_visual_cortex_config(io::ConfigReader& cfg) {
  VisualCortexServiceConfig out;
  out.backend = read_backend(cfg);
  out.calibration = read_calibration(cfg);
  VisualCortexTeacher::Params::table().read(cfg, out.params);
  out.model = read_model(cfg, out.backend, "neuroservo train v1");
  if (out.backend.backend == Backend::snn) {
    static const io::Spec<std::string> kWide{
        "fovea_wide_model", "V1's wide foveal stage (neuroservo train v1_fovea --fovea-bin 2), "
                            "run before fovea_model; relative to this file; snn only, optional"};
    static const io::Spec<std::string> kFovea{
        "fovea_model", "V1's fine foveal stage (neuroservo train v1_fovea), relative to this "
                       "file; snn only, optional"};
    static const io::Spec<std::string> kAxis{
        "axis_model", "V1's axis stage (neuroservo train v1_axis), run after fovea_model; "
                      "relative to this file; snn only, optional"};
    const bool fine = cfg.has("fovea_model"), axis = cfg.has("axis_model");
    if (cfg.has("fovea_wide_model") && !fine)
      cfg.fail("fovea_wide_model", "is used only with fovea_model (the fine stage it precedes)");
    if (axis && !fine)
      cfg.fail("axis_model", "is used only with fovea_model (it starts from the foveal answer)");
    if (cfg.has("fovea_wide_model")) out.stages.fovea.push_back(read_path(cfg, kWide, ""));
    if (fine) out.stages.fovea.push_back(read_path(cfg, kFovea, ""));
    if (axis) out.stages.axis = read_path(cfg, kAxis, "");
    // A stage's keys (VisualCortexSnn::Params, named by their stage's prefix) need its model.
    for (const auto& p : VisualCortexSnn::Params::table().params) {
      const std::string& k = p.key();
      const bool axis_key = k.rfind("axis_", 0) == 0;
      if (!axis_key && k.rfind("fovea_", 0) != 0) continue;  // the tracking rule's: any stages
      if (cfg.has(k) && !(axis_key ? axis : fine))
        cfg.fail(k, axis_key ? "is used only with axis_model (V1's axis stage)"
                             : "is used only with fovea_model (V1's foveal stage)");
    }
    VisualCortexSnn::Params::table().read(cfg, out.snn_params);
    if (axis && !out.snn_params.axis_points_apart())
      cfg.fail("axis_far_radii", "must be at least axis_near_radii + 1");
  } else {
    std::vector<std::string> snn_only{"fovea_model", "fovea_wide_model", "axis_model"};
    for (const auto& p : VisualCortexSnn::Params::table().params) snn_only.push_back(p.key());
    for (const std::string& k : snn_only)
      if (cfg.has(k)) cfg.fail(k, "is used only with backend: snn (backend is teacher)");
  }
  cfg.finish();
  return out;
}

HighVisualCortexServiceConfig load_high_visual_cortex_config(io::ConfigReader& cfg) {
  HighVisualCortexServiceConfig out;
  out.backend = read_backend(cfg);
  out.calibration = read_calibration(cfg);
  HighVisualCortexTeacher::Params::table().read(cfg, out.params);
  if (out.backend.backend == Backend::snn && !out.backend.shadow_teacher &&
      cfg.has("direction"))  // the teacher's eq. 10 choice
    cfg.fail("direction", "is used only by the teacher (backend is snn, without shadow: teacher)");
  out.model = read_model(cfg, out.backend, "neuroservo train vh");
  cfg.finish();
  return out;
}

PredictionMemberConfig load_prediction_member_config(io::ConfigReader& cfg) {
  PredictionMemberConfig out;
  out.backend = read_backend(cfg);
  PredictionMemberTeacher::Params::table().read(cfg, out.params);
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
  PredictionSummary::Params::table().read(cfg, out.params);
  out.model = read_model(cfg, out.backend, "neuroservo train pfc_summary --members ...");
  cfg.finish();
  return out;
}

PlanningServiceConfig load_planning_config(io::ConfigReader& cfg) {
  PlanningServiceConfig out;
  out.backend = read_backend(cfg);
  out.calibration = read_calibration(cfg);
  auto& p = out.params;
  p.gains = read_gains(cfg);
  static const io::Spec<double> kDeadline{"deadline_s", io::positive(), "s",
                                          "wait for pfc/prediction of the same step at most this long"};
  out.deadline_s = io::read(cfg, kDeadline, out.deadline_s);
  PlanningTeacher::Params::table().read(cfg, p);
  out.model = read_model(cfg, out.backend, "neuroservo train pfc_plan --subnet S");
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
