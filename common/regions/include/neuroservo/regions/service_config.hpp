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
#include <neuroservo/io/config.hpp>
#include <neuroservo/regions/calibration.hpp>
#include <neuroservo/regions/high_visual_cortex.hpp>
#include <neuroservo/regions/planning.hpp>
#include <neuroservo/regions/prediction.hpp>
#include <neuroservo/regions/visual_cortex.hpp>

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
};

/// `backend: teacher | snn` (default teacher); another value fails naming the key and the
/// allowed values. Whether the chosen backend exists is backends.hpp's to say.
BackendChoice read_backend(io::ConfigReader& cfg);

/// A path key: absolute as given, relative to the config file's folder otherwise (so a deploy
/// folder can be moved as a whole). `fallback`, used when the key is absent, is a path of the
/// neuroservo home's layout (io::resolve_data: the source tree of a build, share/neuroservo of an
/// install, or $NEUROSERVO_HOME).
std::string read_path(io::ConfigReader& cfg, const std::string& key, const std::string& fallback);

/// `calibration: FILE` (default: deploy/config/calibration.yaml of the neuroservo home); errors of
/// the file become io::ConfigError naming the key (and, for the default, the home).
Calibration read_calibration(io::ConfigReader& cfg);
/// `gains: FILE` (default: config/control/gains.yaml of the neuroservo home).
control::ControlGains read_gains(io::ConfigReader& cfg);

/// neuroservo-v1's file. Keys (all optional):
///   backend: teacher
///   calibration: FILE            relative to the file (default deploy/config/calibration.yaml)
///   identity_max_mismatch_um: 50 cross-view identity tolerance [µm] > 0
///   smooth_sigma_px: 1.0         FeatureExtractor pre-smoothing, in [0, 10]
///   hidden_motion: other_view    how a view it cannot see moves: other_view | velocity
///   gate_px: 15                  innovation gate (0: off), in [0, 1000] binned px
///   gate_growth_px: 3            its growth per unseen step, in [0, 1000]
/// (VisualCortexTeacher::Params says what each does.)
struct VisualCortexServiceConfig {
  BackendChoice backend;
  Calibration calibration;
  VisualCortexTeacher::Params params;
};
VisualCortexServiceConfig load_visual_cortex_config(io::ConfigReader& cfg);

/// neuroservo-vh's file. Keys (all optional):
///   backend: teacher
///   calibration: FILE    relative to the file (default deploy/config/calibration.yaml)
///   direction: exact     axis from the image angles: exact | eq10 (high_visual_cortex.hpp)
struct HighVisualCortexServiceConfig {
  BackendChoice backend;
  Calibration calibration;
  HighVisualCortexTeacher::Params params;
};
HighVisualCortexServiceConfig load_high_visual_cortex_config(io::ConfigReader& cfg);

/// A region's `model: FILE` (relative to the config file): required with `backend: snn`, refused
/// with `backend: teacher` (it would be silently unused). `where` names the file and key, for
/// errors of the model file itself.
struct ModelChoice {
  std::string path;  ///< empty with backend: teacher
  std::string where;
};
ModelChoice read_model(io::ConfigReader& cfg, const BackendChoice& backend,
                       const std::string& train_command);

/// neuroservo-pfc_predict's file (one process per member). Keys (all optional):
///   backend: teacher   teacher | snn
///   member: 0        member index (the service's --member option overrides it)
///   horizon: 3       q, in [1, 100]
///   order: -1        teacher: 0 constant, 1 constant velocity, 2 constant acceleration; -1 from member
///   history: 0       teacher: steps used, 1..5; 0 from member
///   model: FILE      snn only: the member's network (neuroservo train pfc_predict --member i);
///                    "{member}" in it is replaced by the member index, so one file serves the
///                    whole ensemble (e.g. models/pfc_predict_compact_m{member}.nsm)
struct PredictionMemberConfig {
  BackendChoice backend;
  PredictionMemberTeacher::Params params;
  ModelChoice model;
};
PredictionMemberConfig load_prediction_member_config(io::ConfigReader& cfg);

/// neuroservo-pfc_summary's file. Keys (all optional):
///   backend: teacher
///   members: 3        expected ensemble size, in [1, 1000]
///   horizon: 3        q, in [1, 100]
///   deadline_s: 0.1   from the first member of a step; keep it below pfc_plan's deadline
struct PredictionSummaryConfig {
  BackendChoice backend;
  PredictionSummary::Params params;
};
PredictionSummaryConfig load_prediction_summary_config(io::ConfigReader& cfg);

/// neuroservo-pfc_plan's file. Keys (all optional):
///   backend: teacher
///   calibration: FILE      relative to the file (default deploy/config/calibration.yaml)
///   gains: FILE            relative to the file (default config/control/gains.yaml); its s_T and
///                          tau_max hold until task/goal replaces them
///   deadline_s: 0.2        wait for pfc/prediction of the same step at most this long (service)
///   saturation: priority   eq. 19 bound: priority | attraction_first | joint
///   blind_policy: observed attraction of an object a camera does not see: observed | suspend
///   max_blind_steps: 10    no attraction for an object whose views stay unreliable longer
///   stall_steps: 10        retreat when an object is seen by no camera longer (0: never)
///   retreat_steps: 10      steps a retreat lasts, >= 1
///   retreat_drive: 500     drive of each object while retreating, in [0, 1e6]
///   max_retreats: 6        retreats in a row before both objects are seen again
///   retreat_along: s       retreat direction: s | both_views
///   boundary_attraction: tangential  attraction near the other object: tangential | full
///   boundary_band_um: 100  ... within s_T + this of a predicted distance, in [0, 1e6]
/// (PlanningTeacher::Params says what each does.)
struct PlanningServiceConfig {
  BackendChoice backend;
  Calibration calibration;
  PlanningTeacher::Params params;
  double deadline_s = 0.2;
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
