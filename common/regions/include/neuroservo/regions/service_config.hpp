#pragma once
/// @file service_config.hpp
/// The teacher services' config files, read with the strict io::ConfigReader. Each
/// `load_*_config` reads every key of one service's file (unknown keys and bad values throw
/// io::ConfigError naming the key and the allowed values) and is used both by that service and by
/// the in-process loop of `neuroservo eval` (evaluation::load_deployment), so the two configure a
/// region the same way from the same file. Shared keys: `backend` (teacher | snn), file
/// paths resolved against the config file's folder, the calibration and the gains files. What
/// a config builds is backends.hpp's (the one place regions are constructed).
#include <string>
#include <vector>

#include <neuroservo/control/gains.hpp>
#include <neuroservo/io/param.hpp>
#include <neuroservo/regions/calibration.hpp>
#include <neuroservo/regions/high_visual_cortex.hpp>
#include <neuroservo/regions/planning.hpp>
#include <neuroservo/regions/prediction.hpp>
#include <neuroservo/regions/visual_cortex.hpp>
#include <neuroservo/regions/visual_cortex_snn.hpp>

namespace neuroservo::regions {

/// A region's implementation (interfaces.hpp): the classical `teacher` or its spiking network.
enum class Backend { teacher, snn };
/// The allowed values of `backend`, in Backend's order.
inline const std::vector<std::string> kBackendValues{"teacher", "snn"};
inline std::string to_string(Backend b) { return b == Backend::snn ? "snn" : "teacher"; }

/// A config file's choice of backend, and where it was made (for the error when it cannot be
/// built: "FILE: key 'backend'").
struct BackendChoice {
  Backend backend = Backend::teacher;
  std::string where = "<defaults>: key 'backend'";
  /// `shadow: teacher` (shadow.hpp): the teacher runs beside the network on the same inputs and
  /// is compared with it; the network still answers. Only with backend: snn.
  bool shadow_teacher = false;
};

/// `backend: teacher | snn` (default teacher) and `shadow: none | teacher` (default none); another
/// value fails naming the key and the allowed values, and so does `shadow: teacher` beside
/// `backend: teacher`. Whether the chosen backend exists is backends.hpp's to say.
BackendChoice read_backend(io::ConfigReader& cfg);

/// A path key: absolute as given, relative to the config file's folder otherwise (so a deploy
/// folder can be moved as a whole). `fallback`, used when the key is absent, is a path of the
/// neuroservo home's layout (io::resolve_data: the source tree of a build, share/neuroservo of an
/// install, or $NEUROSERVO_HOME). `spec` documents the key.
std::string read_path(io::ConfigReader& cfg, const io::Spec<std::string>& spec,
                      const std::string& fallback);

/// `calibration: FILE` (default: deploy/config/calibration.yaml of the neuroservo home); errors of
/// the file become io::ConfigError naming the key (and, for the default, the home).
Calibration read_calibration(io::ConfigReader& cfg);
/// `gains: FILE` (default: config/control/gains.yaml of the neuroservo home).
control::ControlGains read_gains(io::ConfigReader& cfg);

/// A region's `model: FILE` (relative to the config file): required with `backend: snn`, refused
/// with `backend: teacher` (it would be silently unused). `where` names the file and key, for
/// errors of the model file itself.
struct ModelChoice {
  std::string path;  ///< empty with backend: teacher
  std::string where;
};
ModelChoice read_model(io::ConfigReader& cfg, const BackendChoice& backend,
                       const std::string& train_command);

// Each file's region keys are its Params' config keys, read with Params::table(): the table gives
// each key's range, unit and doc (io::format_docs(table().docs()) prints them).

/// neuroservo-v1's file. Keys (all optional): backend, calibration (relative to the file, default
/// deploy/config/calibration.yaml), and VisualCortexTeacher::Params::table()'s:
/// identity_max_mismatch_um, smooth_sigma_px, hidden_motion, gate_px, gate_growth_px,
/// line_alpha_gate_rad; and
///   model: FILE        snn only: V1's network (neuroservo train v1), trained on frames of this
///                      calibration's scale
///   fovea_model: FILE  snn only, optional: V1's fine foveal stage (neuroservo train
///                      v1_fovea), relative to the file; with it, VisualCortexSnn::Params::
///                      table()'s fovea_passes and fovea_alpha, and optionally
///   fovea_wide_model: FILE  the wide stage run before it (train v1_fovea --fovea-bin 2)
///   axis_model: FILE  snn only, optional, with fovea_model: V1's axis stage (neuroservo train
///                     v1_axis), with axis_near_radii, axis_far_radii, axis_gate_rad,
///                     axis_passes, axis_check and axis_min_body_radii
struct VisualCortexServiceConfig {
  BackendChoice backend;
  Calibration calibration;
  VisualCortexTeacher::Params params;
  /// snn only: `model: FILE`, V1's network (neuroservo train v1); the teacher's keys are unused.
  ModelChoice model;
  /// snn only: the foveal stages' files, coarse to fine (fovea_wide_model, fovea_model; empty:
  /// the global stage alone), the axis stage's (axis_model), and their keys.
  VisualCortexSnn::Stages stages;
  VisualCortexSnn::Params snn_params;
};
VisualCortexServiceConfig load_visual_cortex_config(io::ConfigReader& cfg);


/// neuroservo-vh's file. Keys (all optional): backend, calibration, and
/// HighVisualCortexTeacher::Params::table()'s: direction (teacher only), and
///   model: FILE      snn only: the network (neuroservo train vh); refused at start when it was
///                    trained for another calibration (regions/high_visual_cortex_snn.hpp)
struct HighVisualCortexServiceConfig {
  BackendChoice backend;
  Calibration calibration;
  HighVisualCortexTeacher::Params params;
  ModelChoice model;
};
HighVisualCortexServiceConfig load_high_visual_cortex_config(io::ConfigReader& cfg);

/// neuroservo-pfc_predict's file (one process per member). Keys (all optional): backend, and
/// PredictionMemberTeacher::Params::table()'s: member (the service's --member option overrides
/// it), horizon, order and history (teacher only), and
///   model: FILE      snn only: the member's network (neuroservo train pfc_predict --member i);
///                    "{member}" in it is replaced by the member index, so one file serves the
///                    whole ensemble (e.g. models/pfc_predict_compact_m{member}.nsm)
struct PredictionMemberConfig {
  BackendChoice backend;
  PredictionMemberTeacher::Params params;
  ModelChoice model;
};
PredictionMemberConfig load_prediction_member_config(io::ConfigReader& cfg);

/// neuroservo-pfc_summary's file. Keys (all optional): backend, and
/// PredictionSummary::Params::table()'s: members, horizon, deadline_s (keep it below pfc_plan's),
/// and
///   model: FILE      snn only: the summary's network (neuroservo train pfc_summary), with a
///                    member slot for each of the `members` members
struct PredictionSummaryConfig {
  BackendChoice backend;
  PredictionSummary::Params params;
  ModelChoice model;
};
PredictionSummaryConfig load_prediction_summary_config(io::ConfigReader& cfg);

/// neuroservo-pfc_plan's file. Keys (all optional): backend, calibration, gains (relative to the
/// file, default config/control/gains.yaml; s_T and tau_max are the task's: make_planning and
/// task/goal set them), deadline_s (wait for pfc/prediction of the same step at most this long, > 0; the
/// service's), and PlanningTeacher::Params::table()'s: saturation, blind_policy,
/// hidden_partner, hidden_partner_band_um, max_blind_steps, stall_steps, retreat_steps, retreat_drive, max_retreats, retreat_along,
/// boundary_attraction, boundary_band_um (PlanningTeacher::Params says what each does), and
///   model: FILE      snn only: the subnetworks' models (neuroservo train pfc_plan --subnet S);
///                    "{subnet}" in it is replaced by attraction, intrusion and saturation
///                    (e.g. models/pfc_plan_compact_{subnet}.nsm); the other keys are the
///                    rules kept around the networks (planning_snn.hpp)
struct PlanningServiceConfig {
  BackendChoice backend;
  Calibration calibration;
  PlanningTeacher::Params params;
  double deadline_s = 0.2;
  ModelChoice model;
};
PlanningServiceConfig load_planning_config(io::ConfigReader& cfg);

/// neuroservo-cerebellum's file. Keys (all optional):
///   backend: teacher   teacher | snn
///   gains: FILE        relative to the file (default config/control/gains.yaml); the teacher's
///   model: FILE        the snn backend's network (neuroservo train cerebellum); snn only
struct CerebellumConfig {
  BackendChoice backend;
  control::ControlGains gains;
  ModelChoice model;
};
CerebellumConfig load_cerebellum_config(io::ConfigReader& cfg);

}  // namespace neuroservo::regions
