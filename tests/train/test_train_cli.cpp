// `neuroservo train cerebellum | pfc_predict | pfc_summary` and `neuroservo eval control`, run as a user
// runs them: on a tiny generated set and a tiny network. The model loads as the snn backend and
// carries its provenance; wrong data and wrong presets give errors naming what is wrong.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include <neuroservo/regions/cerebellum_snn.hpp>
#include <neuroservo/snn/model_file.hpp>

#include "../support/cli.hpp"
#include "../support/tiny_nets.hpp"

namespace fs = std::filesystem;
using namespace neuroservo;

namespace {

using Result = neuroservo::testing::CliResult;
Result run(const std::string& args) { return neuroservo::testing::run_neuroservo(args); }

const char* const kTiny = neuroservo::testing::kTinyCerebellum.c_str();

/// A tiny prediction member: the one-step change as a push-pull pair, LSM 2x2x2, q = 3 (T = 8).
const char* kTinyPredict = R"(
name: pfc_predict_cli_tiny
module: pfc_predict
preset: custom
T: 8
seed: 5
input:
  size: 24
  coding:
    - {name: d1_x_plus, lo: 0, hi: 100, neurons: 4}
    - {name: d1_x_minus, lo: 0, hi: 100, neurons: 4}
    - {name: d1_y_plus, lo: 0, hi: 100, neurons: 4}
    - {name: d1_y_minus, lo: 0, hi: 100, neurons: 4}
    - {name: d1_z_plus, lo: 0, hi: 100, neurons: 4}
    - {name: d1_z_minus, lo: 0, hi: 100, neurons: 4}
layers:
  - {name: lsm, type: lsm, grid: [2, 2, 2], from: input, input_gain: 1.5, seed: 2}
  - {name: out, type: dense, size: 18, from: lsm}
output:
  layer: out
  coding:
    - {name: p1_x, lo: -100, hi: 100, neurons: 2}
    - {name: p1_y, lo: -100, hi: 100, neurons: 2}
    - {name: p1_z, lo: -100, hi: 100, neurons: 2}
    - {name: p2_x, lo: -200, hi: 200, neurons: 2}
    - {name: p2_y, lo: -200, hi: 200, neurons: 2}
    - {name: p2_z, lo: -200, hi: 200, neurons: 2}
    - {name: p3_x, lo: -300, hi: 300, neurons: 2}
    - {name: p3_y, lo: -300, hi: 300, neurons: 2}
    - {name: p3_z, lo: -300, hi: 300, neurons: 2}
)";

/// A tiny prediction summary: 2 member slots, their predictions as signed values, q = 3 (T = 8).
const char* kTinySummary = R"(
name: pfc_summary_cli_tiny
module: pfc_summary
preset: custom
T: 8
seed: 5
input:
  size: 40
  coding:
    - {name: present_m0, lo: 0, hi: 1, neurons: 2}
    - {name: m0_p1_x, lo: -30, hi: 30, neurons: 2}
    - {name: m0_p1_y, lo: -30, hi: 30, neurons: 2}
    - {name: m0_p1_z, lo: -30, hi: 30, neurons: 2}
    - {name: m0_p2_x, lo: -60, hi: 60, neurons: 2}
    - {name: m0_p2_y, lo: -60, hi: 60, neurons: 2}
    - {name: m0_p2_z, lo: -60, hi: 60, neurons: 2}
    - {name: m0_p3_x, lo: -90, hi: 90, neurons: 2}
    - {name: m0_p3_y, lo: -90, hi: 90, neurons: 2}
    - {name: m0_p3_z, lo: -90, hi: 90, neurons: 2}
    - {name: present_m1, lo: 0, hi: 1, neurons: 2}
    - {name: m1_p1_x, lo: -30, hi: 30, neurons: 2}
    - {name: m1_p1_y, lo: -30, hi: 30, neurons: 2}
    - {name: m1_p1_z, lo: -30, hi: 30, neurons: 2}
    - {name: m1_p2_x, lo: -60, hi: 60, neurons: 2}
    - {name: m1_p2_y, lo: -60, hi: 60, neurons: 2}
    - {name: m1_p2_z, lo: -60, hi: 60, neurons: 2}
    - {name: m1_p3_x, lo: -90, hi: 90, neurons: 2}
    - {name: m1_p3_y, lo: -90, hi: 90, neurons: 2}
    - {name: m1_p3_z, lo: -90, hi: 90, neurons: 2}
layers:
  - {name: fc1, type: dense, size: 16, from: input}
  - {name: out, type: dense, size: 24, from: fc1}
output:
  layer: out
  coding:
    - {name: p1_x, lo: -40, hi: 40, neurons: 2}
    - {name: p1_y, lo: -40, hi: 40, neurons: 2}
    - {name: p1_z, lo: -40, hi: 40, neurons: 2}
    - {name: p2_x, lo: -80, hi: 80, neurons: 2}
    - {name: p2_y, lo: -80, hi: 80, neurons: 2}
    - {name: p2_z, lo: -80, hi: 80, neurons: 2}
    - {name: p3_x, lo: -120, hi: 120, neurons: 2}
    - {name: p3_y, lo: -120, hi: 120, neurons: 2}
    - {name: p3_z, lo: -120, hi: 120, neurons: 2}
    - {name: sigma1, lo: 0, hi: 60, neurons: 2}
    - {name: sigma2, lo: 0, hi: 120, neurons: 2}
    - {name: sigma3, lo: 0, hi: 180, neurons: 2}
)";

class TrainCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("neuroservo_test_train_" + std::to_string(::getpid())));
    fs::create_directories(*dir_);
    std::ofstream(*dir_ / "tiny.yaml") << kTiny;
    std::ofstream(*dir_ / "tiny_predict.yaml") << kTinyPredict;
    std::ofstream(*dir_ / "tiny_summary.yaml") << kTinySummary;
    const Result a = run("dataset --module cerebellum --count 120 --seed 3 --out " + dir_->string());
    ASSERT_EQ(a.rc, 0) << a.output;
    const Result b = run("dataset --module vh --count 8 --seed 3 --out " + dir_->string());
    ASSERT_EQ(b.rc, 0) << b.output;
    const Result c = run("dataset --module pfc_predict --count 200 --seed 3 --out " + dir_->string());
    ASSERT_EQ(c.rc, 0) << c.output;
    const Result d = run("dataset --module plan --count 300 --seed 3 --out " + dir_->string());
    ASSERT_EQ(d.rc, 0) << d.output;
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }
  static std::string p(const std::string& name) { return (*dir_ / name).string(); }
  static fs::path* dir_;
};
fs::path* TrainCli::dir_ = nullptr;

}  // namespace

TEST_F(TrainCli, TrainsAModelTheSnnBackendLoadsWithItsProvenance) {
  const Result r = run("train cerebellum --preset " + p("tiny.yaml") + " --data " +
                       p("cerebellum.h5") + " --out " + p("cb.nsm") +
                       " --epochs 2 --patience 0 --val-split 0.2 --recipe 'test recipe'");
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_NE(r.output.find("epoch   1/2"), std::string::npos) << r.output;  // progress per epoch
  EXPECT_NE(r.output.find("tau_tilde_norm rms"), std::string::npos) << r.output;  // in µm/s
  EXPECT_TRUE(fs::exists(p("cb.nsm.ckpt")));
  const snn::Model m = snn::load_model(p("cb.nsm"), "cerebellum");
  EXPECT_EQ(m.provenance.preset, "custom");
  EXPECT_EQ(m.provenance.seed, 1u);
  EXPECT_FALSE(m.provenance.dataset_hash.empty());
  EXPECT_EQ(m.provenance.metrics.at("s_T_um").get<double>(), 400.0);
  EXPECT_EQ(m.provenance.metrics.at("rebuild").get<std::string>(), "test recipe");
  EXPECT_EQ(m.provenance.metrics.at("epochs_run").get<long>(), 2);
  EXPECT_TRUE(m.provenance.metrics.at("validation_errors").contains("tau_tilde_x"));
  EXPECT_NE(m.provenance.notes.find("neuroservo train"), std::string::npos);
  regions::CerebellumSnn backend(p("cb.nsm"));  // the snn backend takes it
  EXPECT_EQ(backend.s_T(), 400.0);

  // --resume with more epochs continues the checkpoint (its first two epochs replayed).
  const Result more = run("train cerebellum --preset " + p("tiny.yaml") + " --data " +
                          p("cerebellum.h5") + " --out " + p("cb.nsm") +
                          " --epochs 3 --patience 0 --val-split 0.2 --resume");
  ASSERT_EQ(more.rc, 0) << more.output;
  EXPECT_NE(more.output.find("epoch   3/3"), std::string::npos) << more.output;
  EXPECT_EQ(snn::load_model(p("cb.nsm")).provenance.metrics.at("epochs_run").get<long>(), 3);

  // eval control runs it against the teacher and writes its JSON.
  const Result e = run("eval control --module cerebellum --model " + p("cb.nsm") + " --out " +
                       p("evc") + " --episodes 5 --no-plot");
  ASSERT_EQ(e.rc, 0) << e.output;
  std::ifstream f(p("evc/control_cerebellum.json"));
  const nlohmann::json j = nlohmann::json::parse(f);
  EXPECT_EQ(j.at("snn").at("episodes").get<int>(), 5);
  EXPECT_EQ(j.at("teacher").at("exited").get<int>(), 5);  // the teacher always leaves s_T
  EXPECT_GT(j.at("snn").at("compared_steps").get<long>(), 0);
  EXPECT_TRUE(fs::exists(p("evc/cerebellum_paths.csv")));
}

TEST_F(TrainCli, DataOfAnotherModuleIsRefusedNamingBoth) {
  const Result r = run("train cerebellum --preset " + p("tiny.yaml") + " --data " + p("vh.h5") +
                       " --out " + p("x.nsm"));
  EXPECT_EQ(r.rc, 2) << r.output;
  EXPECT_NE(r.output.find("is a 'vh' dataset; train cerebellum needs a 'cerebellum' one"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(p("x.nsm")));
}

TEST_F(TrainCli, APresetOfAnotherModuleIsRefused) {
  const Result r = run("train cerebellum --preset " +
                       std::string(NEUROSERVO_SOURCE_DIR "/common/snn/presets/pfc_predict_compact.yaml") +
                       " --data " + p("cerebellum.h5") + " --out " + p("y.nsm"));
  EXPECT_EQ(r.rc, 2) << r.output;
  EXPECT_NE(r.output.find("describes module 'pfc_predict', not 'cerebellum'"), std::string::npos)
      << r.output;
}

TEST_F(TrainCli, ResumeWithoutACheckpointSaysSo) {
  const Result r = run("train cerebellum --preset " + p("tiny.yaml") + " --data " +
                       p("cerebellum.h5") + " --out " + p("none.nsm") + " --resume");
  EXPECT_EQ(r.rc, 2) << r.output;
  EXPECT_NE(r.output.find("cannot open (nothing to resume)"), std::string::npos) << r.output;
}

TEST_F(TrainCli, TrainsPredictionMembersThatDifferAndEvaluatesThemAgainstTheTeachers) {
  for (int m : {0, 1}) {
    const std::string out = p("m" + std::to_string(m) + ".nsm");
    const Result r = run("train pfc_predict --preset " + p("tiny_predict.yaml") + " --member " +
                         std::to_string(m) + " --data " + p("pfc_predict.h5") + " --out " + out +
                         " --epochs 1 --patience 0 --val-split 0.2");
    ASSERT_EQ(r.rc, 0) << r.output;
    EXPECT_NE(r.output.find("p1_norm rms"), std::string::npos) << r.output;  // in µm
    const snn::Model model = snn::load_model(out, "pfc_predict");
    EXPECT_EQ(model.provenance.metrics["member"].get<int>(), m);
    EXPECT_EQ(model.provenance.metrics["horizon"].get<int>(), 3);
  }
  const auto a = snn::load_model(p("m0.nsm"), "pfc_predict").provenance.metrics;
  const auto b = snn::load_model(p("m1.nsm"), "pfc_predict").provenance.metrics;
  EXPECT_NE(a["lsm_seed"], b["lsm_seed"]);  // members differ in LSM seed and structure
  EXPECT_NE(a["lsm_lambda"], b["lsm_lambda"]);
  const Result e = run("eval control --module pfc_predict --model " + p("m0.nsm") + " --model " +
                       p("m1.nsm") + " --data " + p("pfc_predict.h5") + " --out " + p("evp") +
                       " --no-plot");
  ASSERT_EQ(e.rc, 0) << e.output;
  std::ifstream f(p("evp/control_pfc_predict.json"));
  const nlohmann::json j = nlohmann::json::parse(f);
  for (const char* k : {"snn_member_0", "snn_member_1", "snn_mean", "teacher_member_0",
                        "teacher_mean", "hold_last"}) {
    ASSERT_TRUE(j["predictors"].contains(k)) << k;
    EXPECT_EQ(j["predictors"][k].size(), 3u) << k;  // one entry a horizon step
    EXPECT_TRUE(j["predictors"][k][0]["r_error_std_um"].is_number()) << k;
  }
  // σ calibration of the ensemble (two snn members) and of the teacher members, per step.
  EXPECT_EQ(j["sigma_calibration"]["snn_members"].size(), 3u);
  EXPECT_TRUE(j["sigma_calibration"]["teacher_members"][0]["within_1_sigma"].is_number());
  // --member is an ensemble's: another module refuses it.
  const Result bad = run("train cerebellum --preset " + p("tiny.yaml") + " --member 1 --data " +
                         p("cerebellum.h5") + " --out " + p("z.nsm"));
  EXPECT_EQ(bad.rc, 2) << bad.output;
  EXPECT_NE(bad.output.find("--member is for pfc_predict"), std::string::npos) << bad.output;
}

TEST_F(TrainCli, TrainsASummaryOnTrainedMembersAndEvaluatesItBesideThem) {
  for (int m : {0, 1}) {
    const Result r = run("train pfc_predict --preset " + p("tiny_predict.yaml") + " --member " +
                         std::to_string(m) + " --data " + p("pfc_predict.h5") + " --out " +
                         p("sm" + std::to_string(m) + ".nsm") + " --epochs 1 --patience 0 --val-split 0.2");
    ASSERT_EQ(r.rc, 0) << r.output;
  }
  const std::string members = " --members " + p("sm0.nsm") + " " + p("sm1.nsm");
  const Result r = run("train pfc_summary --preset " + p("tiny_summary.yaml") + " --data " +
                       p("pfc_predict.h5") + members + " --out " + p("sum.nsm") +
                       " --epochs 2 --patience 0 --val-split 0.2");
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_NE(r.output.find("plain_mean_p1_norm rms"), std::string::npos) << r.output;  // in µm
  const snn::Model model = snn::load_model(p("sum.nsm"), "pfc_summary");
  const auto& mt = model.provenance.metrics;
  ASSERT_EQ(mt.at("members").size(), 2u);  // which members' outputs it was trained on
  EXPECT_EQ(mt["members"][1]["member"].get<int>(), 1);
  EXPECT_EQ(mt["members"][0]["file"].get<std::string>(), "sm0.nsm");
  EXPECT_EQ(mt.at("sigma_scale").size(), 3u);  // σ's held-out calibration, a step
  EXPECT_GT(mt["sigma_scale"][0].get<double>(), 0.0);
  EXPECT_EQ(mt.at("member_spread_calibration").size(), 3u);
  EXPECT_TRUE(mt.at("validation_errors").contains("sigma1"));
  // --resume after one epoch gives the two-epoch model bit for bit (the subsets are a fixed draw).
  const std::string once = "train pfc_summary --preset " + p("tiny_summary.yaml") + " --data " +
                           p("pfc_predict.h5") + members + " --out " + p("sum_r.nsm") +
                           " --patience 0 --val-split 0.2 --epochs ";
  ASSERT_EQ(run(once + "1").rc, 0);
  const Result resumed = run(once + "2 --resume");
  ASSERT_EQ(resumed.rc, 0) << resumed.output;
  EXPECT_EQ(snn::load_model(p("sum_r.nsm")).network.parameters(), model.network.parameters());

  const Result e = run("eval control --module pfc_predict --model " + p("sm0.nsm") + " --model " +
                       p("sm1.nsm") + " --summary " + p("sum.nsm") + " --data " +
                       p("pfc_predict.h5") + " --out " + p("evs") + " --no-plot");
  ASSERT_EQ(e.rc, 0) << e.output;
  std::ifstream f(p("evs/control_pfc_predict.json"));
  const nlohmann::json j = nlohmann::json::parse(f);
  EXPECT_EQ(j["predictors"]["snn_summary"].size(), 3u);
  for (const char* k : {"snn_summary", "snn_summary_raw", "snn_members_scaled",
                        "snn_summary_without_one", "snn_summary_one_member"})
    EXPECT_EQ(j["sigma_calibration"][k].size(), 3u) << k;
  EXPECT_EQ(j["lost_member"]["snn_summary_one_member"].size(), 3u);
  EXPECT_EQ(j["snn_layers_summary"].size(), 3u);  // input, fc1, out: Fig. 10's firing rates
  EXPECT_TRUE(j["snn_layers_summary"][1]["firing_rate"].is_number());

  // Without --members, members in the wrong order or the wrong number, data of another module.
  const std::string base = "train pfc_summary --preset " + p("tiny_summary.yaml") + " --out " + p("no.nsm");
  Result bad = run(base + " --data " + p("pfc_predict.h5"));
  EXPECT_EQ(bad.rc, 2) << bad.output;
  EXPECT_NE(bad.output.find("train pfc_summary needs --members"), std::string::npos) << bad.output;
  bad = run(base + " --data " + p("pfc_predict.h5") + " --members " + p("sm1.nsm") + " " + p("sm0.nsm"));
  EXPECT_EQ(bad.rc, 2) << bad.output;
  EXPECT_NE(bad.output.find("is member 1, slot 0 takes member 0"), std::string::npos) << bad.output;
  bad = run(base + " --data " + p("pfc_predict.h5") + " --members " + p("sm0.nsm"));
  EXPECT_EQ(bad.rc, 2) << bad.output;
  EXPECT_NE(bad.output.find("1 model files given, the summary network has 2 member slots"),
            std::string::npos) << bad.output;
  bad = run(base + " --data " + p("cerebellum.h5") + members);
  EXPECT_EQ(bad.rc, 2) << bad.output;
  EXPECT_NE(bad.output.find("is a 'cerebellum' dataset; train pfc_summary needs a 'pfc_predict' one"),
            std::string::npos) << bad.output;
  bad = run("train cerebellum --preset " + p("tiny.yaml") + " --data " + p("cerebellum.h5") +
            " --out " + p("z.nsm") + members);
  EXPECT_EQ(bad.rc, 2) << bad.output;
  EXPECT_NE(bad.output.find("--members is for pfc_summary"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(p("no.nsm")));
}

TEST_F(TrainCli, TrainsThePlannersSubnetworksAndEvaluatesThemAgainstTheTeacher) {
  // The compact presets, one epoch on 300 states: the interface, not the accuracy.
  for (const char* sub : {"attraction", "intrusion", "saturation"}) {
    const std::string out = p(std::string("plan_") + sub + ".nsm");
    const Result r = run(std::string("train pfc_plan --subnet ") + sub + " --data " + p("plan.h5") +
                         " --out " + out + " --epochs 1 --patience 0 --val-split 0.2");
    ASSERT_EQ(r.rc, 0) << r.output;
    const snn::Model m = snn::load_model(out, "pfc_plan");
    EXPECT_EQ(m.provenance.metrics["subnet"].get<std::string>(), sub);
    EXPECT_EQ(m.provenance.metrics["s_T_um"].get<double>(), 400.0);
    EXPECT_EQ(m.provenance.metrics["tau_max"].get<double>(), 2000.0);
  }
  const Result e = run("eval control --module pfc_plan --model " + p("plan_saturation.nsm") +
                       " --model " + p("plan_attraction.nsm") + " --model " +
                       p("plan_intrusion.nsm") + " --data " + p("plan.h5") + " --out " + p("evplan"));
  ASSERT_EQ(e.rc, 0) << e.output;
  std::ifstream f(p("evplan/control_pfc_plan.json"));
  const nlohmann::json j = nlohmann::json::parse(f);
  for (const char* k : {"attraction", "intrusion", "intrusion_intruding", "saturation", "planner"}) {
    ASSERT_TRUE(j["table"].contains(k)) << k;
    EXPECT_TRUE(j["table"][k]["error_rms"].is_number()) << k;
  }
  for (const char* k : {"attraction", "intrusion", "saturation"})
    EXPECT_GE(j["layers"][k].size(), 3u) << k;  // input, hidden, output at least
  // --subnet is required, belongs to pfc_plan, and must match a given preset; plan data only.
  const Result no_sub = run("train pfc_plan --data " + p("plan.h5") + " --out " + p("a.nsm"));
  EXPECT_EQ(no_sub.rc, 2) << no_sub.output;
  EXPECT_NE(no_sub.output.find("needs --subnet attraction|intrusion|saturation"), std::string::npos)
      << no_sub.output;
  const Result other = run("train cerebellum --preset " + p("tiny.yaml") + " --subnet intrusion --data " +
                           p("cerebellum.h5") + " --out " + p("b.nsm"));
  EXPECT_NE(other.output.find("--subnet is for pfc_plan"), std::string::npos) << other.output;
  const Result mism = run("train pfc_plan --subnet intrusion --preset " +
                          std::string(NEUROSERVO_SOURCE_DIR "/common/snn/presets/pfc_plan_saturation_compact.yaml") +
                          " --data " + p("plan.h5") + " --out " + p("c.nsm"));
  EXPECT_NE(mism.output.find("is the saturation subnetwork, not --subnet intrusion"), std::string::npos)
      << mism.output;
  const Result data = run("train pfc_plan --subnet attraction --data " + p("cerebellum.h5") +
                          " --out " + p("d.nsm"));
  EXPECT_NE(data.output.find("is a 'cerebellum' dataset; train pfc_plan needs a 'plan' one"),
            std::string::npos)
      << data.output;
  // eval control wants the three subnetworks.
  const Result two = run("eval control --module pfc_plan --model " + p("plan_attraction.nsm") +
                         " --model " + p("plan_attraction.nsm") + " --model " +
                         p("plan_intrusion.nsm") + " --data " + p("plan.h5") + " --out " + p("ev2"));
  EXPECT_NE(two.output.find("are both the attraction subnetwork"), std::string::npos) << two.output;
}

// ---- vh -----------------------------------------------------------------------------------------

/// A tiny VH on the calibrated inputs (T = 8).
const char* kTinyVh = R"(
name: vh_cli_tiny
module: vh
preset: custom
T: 8
seed: 5
input:
  size: 44
  coding:
    - {name: p_x, lo: -6500, hi: 6500, neurons: 8}
    - {name: p_y, lo: -6500, hi: 6500, neurons: 8}
    - {name: p_z, lo: -6500, hi: 6500, neurons: 8}
    - {name: p_r, lo: 0, hi: 8500, neurons: 8}
    - {name: da_x, lo: -1, hi: 1, neurons: 2}
    - {name: da_y, lo: -1, hi: 1, neurons: 2}
    - {name: da_z, lo: -1, hi: 1, neurons: 2}
    - {name: db_x, lo: -1, hi: 1, neurons: 2}
    - {name: db_y, lo: -1, hi: 1, neurons: 2}
    - {name: db_z, lo: -1, hi: 1, neurons: 2}
layers:
  - {name: h, type: dense, size: 24, from: input}
  - {name: out, type: dense, size: 20, from: h}
output:
  layer: out
  coding:
    - {name: r, lo: 0, hi: 5500, neurons: 12}
    - {name: theta, lo: -3.141592653589793, hi: 3.141592653589793, neurons: 4}
    - {name: phi, lo: 0, hi: 3.141592653589793, neurons: 4}
)";

TEST_F(TrainCli, TrainsVhResumesBitForBitAndEvaluatesItBesideTheTeacher) {
  std::ofstream(p("tiny_vh.yaml")) << kTinyVh;
  const Result d = run("dataset --module vh --count 60 --seed 4 --out " + p("vh60"));
  ASSERT_EQ(d.rc, 0) << d.output;
  const std::string common = "train vh --preset " + p("tiny_vh.yaml") + " --data " +
                             p("vh60/vh.h5") + " --patience 0 --val-split 0.2 --batch 8";
  const Result a = run(common + " --out " + p("vh_a.nsm") + " --epochs 2");
  ASSERT_EQ(a.rc, 0) << a.output;
  EXPECT_NE(a.output.find("epoch   2/2"), std::string::npos) << a.output;
  EXPECT_NE(a.output.find("val r rms"), std::string::npos) << a.output;  // in µm per epoch
  // Interrupted after one epoch, then resumed: the same model as the uninterrupted run.
  ASSERT_EQ(run(common + " --out " + p("vh_b.nsm") + " --epochs 1").rc, 0);
  const Result b = run(common + " --out " + p("vh_b.nsm") + " --epochs 2 --resume");
  ASSERT_EQ(b.rc, 0) << b.output;
  const snn::Model ma = snn::load_model(p("vh_a.nsm"), "vh"), mb = snn::load_model(p("vh_b.nsm"), "vh");
  ASSERT_EQ(ma.network.parameters().size(), mb.network.parameters().size());
  EXPECT_TRUE(ma.network.parameters() == mb.network.parameters());
  EXPECT_EQ(ma.provenance.dataset_hash, mb.provenance.dataset_hash);
  // Provenance: the calibration the coding applied, the final validation errors.
  EXPECT_EQ(ma.provenance.metrics.at("calibration").at("radius_um")[0].get<double>(), 492.5);
  EXPECT_TRUE(ma.provenance.metrics.at("validation_errors").contains("r"));
  EXPECT_EQ(ma.provenance.metrics.at("epochs_run").get<long>(), 2);

  // Data of another module, for training and for evaluation.
  const Result w = run("train vh --preset " + p("tiny_vh.yaml") + " --data " + p("cerebellum.h5") +
                       " --out " + p("vh_x.nsm"));
  EXPECT_EQ(w.rc, 2) << w.output;
  EXPECT_NE(w.output.find("is a 'cerebellum' dataset; train vh needs a 'vh' one"), std::string::npos)
      << w.output;
  const Result we = run("eval perception --module vh --model " + p("vh_a.nsm") + " --data " +
                        p("cerebellum.h5") + " --out " + p("evp_x") + " --no-plot");
  EXPECT_EQ(we.rc, 2) << we.output;
  EXPECT_NE(we.output.find("is a 'cerebellum' dataset; vh needs a 'vh' one"), std::string::npos)
      << we.output;
  // A model of another module is refused by eval perception (and by the backend it uses).
  const Result wm = run("eval perception --module vh --model " + p("vh_a.nsm") + ".ckpt --data " +
                        p("vh60/vh.h5") + " --out " + p("evp_y") + " --no-plot");
  EXPECT_EQ(wm.rc, 2) << wm.output;

  // eval perception: the network beside the teacher on the same samples, in JSON.
  const Result e = run("eval perception --module vh --model " + p("vh_a.nsm") + " --data " +
                       p("vh.h5") + " --out " + p("evp") + " --no-plot");
  ASSERT_EQ(e.rc, 0) << e.output;
  std::ifstream f(p("evp/perception_vh.json"));
  const nlohmann::json j = nlohmann::json::parse(f);
  EXPECT_EQ(j.at("data").at("samples").get<long>(), 8);
  EXPECT_LT(j.at("teacher").at("r_um").at("rms").get<double>(), 1e-3);  // exact features
  EXPECT_GT(j.at("snn").at("r_um").at("n").get<long>(), 0);
  EXPECT_FALSE(j.at("layers").empty());
  EXPECT_GT(j.at("inference_ms_batch1").at("snn").get<double>(), 0.0);
  EXPECT_TRUE(fs::exists(p("evp/vh_errors.csv")));

  // --traces: the states an eval run visited. Traces carry no calibration; the model's own is
  // the rig's exact one, so the teacher is exact on the true features there too.
  const Result ev = run("eval avoidance --episodes 1 --perception features --max-steps 12 "
                        "--controllers predictive --jobs 1 --out " + p("loop"));
  ASSERT_EQ(ev.rc, 0) << ev.output;
  const Result et = run("eval perception --module vh --model " + p("vh_a.nsm") + " --traces " +
                        p("loop") + " --max-r 100000 --out " + p("evt") + " --no-plot");
  ASSERT_EQ(et.rc, 0) << et.output;
  std::ifstream ft(p("evt/perception_vh.json"));
  const nlohmann::json jt = nlohmann::json::parse(ft);
  EXPECT_EQ(jt.at("data").at("files").get<long>(), 1);
  EXPECT_GT(jt.at("data").at("samples").get<long>(), 5);  // the episode's steps
  EXPECT_LT(jt.at("teacher").at("r_um").at("rms").get<double>(), 1e-3);
  EXPECT_EQ(jt.at("snn").at("r_um_by_truth_r").size(), 6u);
  // --add-data: the loop's states appended to --data's, as episodes of their own; a set of
  // another rig (its calibration) is refused, naming both files.
  ASSERT_EQ(run("dataset --module vh --from-traces " + p("loop") + " --traces-max-r 100000 --out " +
                p("vh_loop")).rc, 0);
  const Result add = run(common + " --out " + p("vh_add.nsm") + " --epochs 1 --add-data " +
                         p("vh_loop/vh.h5"));
  ASSERT_EQ(add.rc, 0) << add.output;
  const snn::Model madd = snn::load_model(p("vh_add.nsm"), "vh");
  const long n_loop = jt.at("data").at("samples").get<long>();
  EXPECT_EQ(madd.provenance.metrics.at("train_samples").get<long>() +
                madd.provenance.metrics.at("val_samples").get<long>(),
            60 + n_loop);
  EXPECT_EQ(madd.provenance.metrics.at("data").at("added").at(0).at("file").get<std::string>(), "vh.h5");
  ASSERT_EQ(run("dataset --module vh --count 4 --seed 4 --downscale 8 --out " + p("vh_ds8")).rc, 0);
  const Result foreign = run(common + " --out " + p("vh_f.nsm") + " --epochs 1 --add-data " +
                             p("vh_ds8/vh.h5"));
  EXPECT_EQ(foreign.rc, 2) << foreign.output;
  EXPECT_NE(foreign.output.find("--add-data '" + p("vh_ds8/vh.h5") + "' does not match --data"),
            std::string::npos)
      << foreign.output;
  // Both sources, or neither, or a directory without traces: refused, naming what to give.
  const Result both = run("eval perception --module vh --model " + p("vh_a.nsm") + " --traces " +
                          p("loop") + " --data " + p("vh.h5") + " --out " + p("evt2"));
  EXPECT_NE(both.rc, 0);
  EXPECT_NE(both.output.find("excludes"), std::string::npos) << both.output;
  const Result none = run("eval perception --module vh --model " + p("vh_a.nsm") + " --out " + p("evt2"));
  EXPECT_EQ(none.rc, 2);
  EXPECT_NE(none.output.find("vh needs --data TEST.h5 or --traces DIR"), std::string::npos)
      << none.output;
  const Result empty = run("eval perception --module vh --model " + p("vh_a.nsm") + " --traces " +
                           p("evp") + " --out " + p("evt2"));
  EXPECT_EQ(empty.rc, 2);
  EXPECT_NE(empty.output.find("has no episode_*_<controller>.csv"), std::string::npos) << empty.output;
}
