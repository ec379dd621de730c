// The teacher services' files: each key read with its region Params' own declaration, so a bad
// value names the file, the key and the same range the class's set_params enforces.
#include <neuroservo/regions/service_config.hpp>

#include <gtest/gtest.h>

#include "../support/config_error.hpp"

#include <functional>
#include <string>

using namespace neuroservo;

namespace {

const std::string kCalibration =
    std::string(NEUROSERVO_SOURCE_DIR) + "/deploy/config/calibration.yaml";
const std::string kGains = std::string(NEUROSERVO_SOURCE_DIR) + "/config/control/gains.yaml";

const auto error_of = test::config_error;

using test::load;

std::string set_params_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const io::ParamError& e) {
    return e.problem();
  }
  return "";
}

}  // namespace

TEST(ServiceConfig, V1BadValueAndUnknownKey) {
  const std::string cal = "calibration: " + kCalibration + "\n";
  const auto ok = load(regions::load_visual_cortex_config, cal + "gate_px: 8\n", "v1.yaml");
  EXPECT_EQ(ok.params.gate_px, 8.0);
  EXPECT_EQ(error_of([&] { load(regions::load_visual_cortex_config, cal + "gate_px: 2000\n", "v1.yaml"); }),
            "v1.yaml: key 'gate_px' must be in [0, 1000], got 2000");
  EXPECT_EQ(error_of([&] { load(regions::load_visual_cortex_config, cal + "hidden_motion: frozen\n", "v1.yaml"); }),
            "v1.yaml: key 'hidden_motion' must be one of [other_view, velocity], got 'frozen'");
  EXPECT_NE(error_of([&] { load(regions::load_visual_cortex_config, cal + "gate: 3\n", "v1.yaml"); })
                .find("v1.yaml: unknown key(s) 'gate'; allowed keys: backend, shadow, calibration, "
                      "identity_max_mismatch_um"),
            std::string::npos);
  // min_line_sin is checked by the class but is no key of the file.
  EXPECT_NE(error_of([&] { load(regions::load_visual_cortex_config, cal + "min_line_sin: 0.5\n", "v1.yaml"); })
                .find("unknown key(s) 'min_line_sin'"),
            std::string::npos);
  // The class refuses what the file refuses, with the same range.
  regions::VisualCortexTeacher::Params p;
  p.gate_px = 2000;
  EXPECT_EQ(set_params_error([&] { regions::VisualCortexTeacher::Params::table().check(p); }),
            "must be in [0, 1000], got 2000");
  const auto cal_obj = regions::load_calibration(kCalibration);
  EXPECT_THROW(regions::VisualCortexTeacher(cal_obj, p), io::ParamError);
}

// V1's foveal stages: paths relative to the file, coarse to fine; their keys need the fine stage
// and the snn backend, and fovea_passes has the range VisualCortexSnn::Params declares.
TEST(ServiceConfig, V1FoveaKeys) {
  const std::string snn = "calibration: " + kCalibration + "\nbackend: snn\nmodel: g.nsm\n";
  const auto ok = load(regions::load_visual_cortex_config,
                       snn + "fovea_model: f.nsm\nfovea_wide_model: w.nsm\nfovea_passes: 3\n",
                       "/cfg/v1.yaml");
  ASSERT_EQ(ok.stages.fovea.size(), 2u);
  EXPECT_EQ(ok.stages.fovea[0], "/cfg/w.nsm");  // the wide stage runs first
  EXPECT_EQ(ok.stages.fovea[1], "/cfg/f.nsm");
  EXPECT_EQ(ok.snn_params.fovea_passes, 3);
  EXPECT_TRUE(load(regions::load_visual_cortex_config, snn, "v1.yaml").stages.fovea.empty());
  EXPECT_EQ(error_of([&] { load(regions::load_visual_cortex_config, snn + "fovea_model: f.nsm\nfovea_passes: 9\n", "v1.yaml"); }),
            "v1.yaml: key 'fovea_passes' must be in [1, 8], got 9");
  EXPECT_NE(error_of([&] { load(regions::load_visual_cortex_config, snn + "fovea_wide_model: w.nsm\n", "v1.yaml"); })
                .find("'fovea_wide_model' is used only with fovea_model"),
            std::string::npos);
  EXPECT_NE(error_of([&] { load(regions::load_visual_cortex_config, snn + "fovea_passes: 2\n", "v1.yaml"); })
                .find("'fovea_passes' is used only with fovea_model"),
            std::string::npos);
  EXPECT_NE(error_of([&] { load(regions::load_visual_cortex_config, "calibration: " + kCalibration + "\nfovea_model: f.nsm\n", "v1.yaml"); })
                .find("'fovea_model' is used only with backend: snn"),
            std::string::npos);
  // The axis stage: after the fine one, its keys only with it, far beyond near.
  const auto ax = load(regions::load_visual_cortex_config,
                       snn + "fovea_model: f.nsm\naxis_model: a.nsm\naxis_far_radii: 5\n", "/cfg/v1.yaml");
  EXPECT_EQ(ax.stages.axis, "/cfg/a.nsm");
  EXPECT_EQ(ax.snn_params.axis_far_radii, 5.0);
  EXPECT_TRUE(ok.stages.axis.empty());
  EXPECT_NE(error_of([&] { load(regions::load_visual_cortex_config, snn + "axis_model: a.nsm\n", "v1.yaml"); })
                .find("'axis_model' is used only with fovea_model"),
            std::string::npos);
  EXPECT_NE(error_of([&] { load(regions::load_visual_cortex_config, snn + "fovea_model: f.nsm\naxis_gate_rad: 0.2\n", "v1.yaml"); })
                .find("'axis_gate_rad' is used only with axis_model"),
            std::string::npos);
  EXPECT_NE(error_of([&] { load(regions::load_visual_cortex_config, snn + "fovea_model: f.nsm\naxis_model: a.nsm\naxis_near_radii: 4\naxis_far_radii: 4.5\n", "v1.yaml"); })
                .find("'axis_far_radii' must be at least axis_near_radii + 1"),
            std::string::npos);
}

// The snn backend's tracking rule: its own keys with any stages, the shared ones the teacher's;
// the backend's tracker takes both (make_primary_visual_cortex).
TEST(ServiceConfig, V1SnnTrackingKeys) {
  const std::string snn = "calibration: " + kCalibration + "\nbackend: snn\nmodel: g.nsm\n";
  const auto c = load(regions::load_visual_cortex_config,
                      snn + "track: false\nview_agreement_px: 6\ngate_px: 20\n", "v1.yaml");
  EXPECT_FALSE(c.snn_params.track);
  EXPECT_EQ(c.snn_params.tracking.view_agreement_px, 6.0);
  EXPECT_EQ(c.params.gate_px, 20.0);
  EXPECT_TRUE(load(regions::load_visual_cortex_config, snn, "v1.yaml").snn_params.track);
  EXPECT_EQ(error_of([&] { load(regions::load_visual_cortex_config, snn + "view_agreement_px: -2\n", "v1.yaml"); }),
            "v1.yaml: key 'view_agreement_px' must be in [0, 1000], got -2");
  EXPECT_NE(error_of([&] { load(regions::load_visual_cortex_config, "calibration: " + kCalibration + "\ntrack: true\n", "v1.yaml"); })
                .find("'track' is used only with backend: snn"),
            std::string::npos);
}

TEST(ServiceConfig, VhBadValueAndUnknownKey) {
  const std::string cal = "calibration: " + kCalibration + "\n";
  EXPECT_EQ(error_of([&] { load(regions::load_high_visual_cortex_config, cal + "direction: guess\n", "vh.yaml"); }),
            "vh.yaml: key 'direction' must be one of [eq10, exact], got 'guess'");
  EXPECT_NE(error_of([&] { load(regions::load_high_visual_cortex_config, cal + "directions: exact\n", "vh.yaml"); })
                .find("unknown key(s) 'directions'"),
            std::string::npos);
}

TEST(ServiceConfig, PfcPredictAndSummaryBadValuesAndUnknownKeys) {
  EXPECT_EQ(error_of([] { load(regions::load_prediction_member_config, "horizon: 101\n", "pfc_predict.yaml"); }),
            "pfc_predict.yaml: key 'horizon' must be in [1, 100], got 101");
  EXPECT_EQ(error_of([] { load(regions::load_prediction_member_config, "order: 1.5\n", "pfc_predict.yaml"); }),
            "pfc_predict.yaml: key 'order' must be an integer, got '1.5'");
  EXPECT_NE(error_of([] { load(regions::load_prediction_member_config, "horizn: 3\n", "pfc_predict.yaml"); })
                .find("unknown key(s) 'horizn'"),
            std::string::npos);
  EXPECT_EQ(error_of([] { load(regions::load_prediction_summary_config, "members: 0\n", "pfc_summary.yaml"); }),
            "pfc_summary.yaml: key 'members' must be in [1, 1000], got 0");
  EXPECT_EQ(error_of([] { load(regions::load_prediction_summary_config, "deadline_s: 0\n", "pfc_summary.yaml"); }),
            "pfc_summary.yaml: key 'deadline_s' must be > 0 and finite, got 0");
  EXPECT_NE(error_of([] { load(regions::load_prediction_summary_config, "member: 3\n", "pfc_summary.yaml"); })
                .find("unknown key(s) 'member'"),
            std::string::npos);
  regions::PredictionSummary::Params s;
  s.expected_members = 0;
  EXPECT_EQ(set_params_error([&] { regions::PredictionSummary{s}; }), "must be in [1, 1000], got 0");
  const auto m = load(regions::load_prediction_member_config, "member: 2\nhistory: 4\n", "pfc_predict.yaml");
  EXPECT_EQ(m.params.member, 2);
  EXPECT_EQ(m.params.history, 4);
}

TEST(ServiceConfig, PfcPlanBadValueAndUnknownKey) {
  const std::string files = "calibration: " + kCalibration + "\ngains: " + kGains + "\n";
  const auto ok = load(regions::load_planning_config, files + "stall_steps: 0\ndeadline_s: 0.3\n", "pfc_plan.yaml");
  EXPECT_EQ(ok.params.stall_steps, 0);
  EXPECT_EQ(ok.deadline_s, 0.3);
  EXPECT_EQ(error_of([&] { load(regions::load_planning_config, files + "retreat_steps: 0\n", "pfc_plan.yaml"); }),
            "pfc_plan.yaml: key 'retreat_steps' must be in [1, 10000], got 0");
  EXPECT_EQ(error_of([&] { load(regions::load_planning_config, files + "saturation: clip\n", "pfc_plan.yaml"); }),
            "pfc_plan.yaml: key 'saturation' must be one of [priority, attraction_first, joint], got 'clip'");
  EXPECT_EQ(error_of([&] { load(regions::load_planning_config, files + "backend: spiking\n", "pfc_plan.yaml"); }),
            "pfc_plan.yaml: key 'backend' must be one of [teacher, snn], got 'spiking'");
  EXPECT_NE(error_of([&] { load(regions::load_planning_config, files + "stall_step: 3\n", "pfc_plan.yaml"); })
                .find("unknown key(s) 'stall_step'"),
            std::string::npos);
  // An error of the gains file names both files and the gains file's key.
  const auto bad_gains = error_of([&] {
    load(regions::load_planning_config, "calibration: " + kCalibration + "\ngains: /nonexistent.yaml\n",
         "pfc_plan.yaml");
  });
  EXPECT_NE(bad_gains.find("pfc_plan.yaml: key 'gains'"), std::string::npos) << bad_gains;
  // One declaration: the file's range is the one PlanningTeacher::set_params enforces.
  const auto& spec = regions::PlanningTeacher::Params::table().spec<int>("retreat_steps");
  regions::PlanningTeacher::Params p = ok.params;
  p.retreat_steps = 0;
  EXPECT_EQ(set_params_error([&] { regions::PlanningTeacher(ok.calibration, p); }),
            spec.range.violation(0, true));
}
