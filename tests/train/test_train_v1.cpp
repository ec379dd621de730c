// `neuroservo train v1` as a user runs it, on a tiny set of small frames (downscale 16) and a tiny
// CNN; the model then runs as V1's snn backend (regions/visual_cortex_snn.hpp) on frames it never
// saw. Wrong data (module, frame size) and wrong models (module, scale, frame size) give errors
// that name what is wrong.
#include <gtest/gtest.h>

#include <H5Cpp.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <unistd.h>
#include <vector>

#include <neuroservo/io/config.hpp>
#include <neuroservo/regions/backends.hpp>
#include <neuroservo/regions/visual_cortex_fovea.hpp>
#include <neuroservo/regions/visual_cortex_snn.hpp>
#include <neuroservo/snn/description.hpp>
#include <neuroservo/snn/model_file.hpp>

#include "../support/cli.hpp"

namespace fs = std::filesystem;
using namespace neuroservo;

namespace {

using Result = neuroservo::testing::CliResult;
Result run(const std::string& args) { return neuroservo::testing::run_neuroservo(args); }

// Frames of downscale 16 are 153 x 128 px: input [8, 32, 38] bins them 2 x 2 into 76 x 64 per
// camera. Ranges in px of those frames (a quarter of the compact preset's at downscale 4).
const char* kTinyV1 = R"(
name: v1_cli_tiny
module: v1
preset: custom
T: 6
seed: 3
input:
  shape: [8, 32, 38]
layers:
  - {name: conv1, type: conv2d, from: input, channels: 8, kernel: 3, stride: 2, padding: 1}
  - {name: pool1, type: avgpool2d, from: conv1, kernel: 2}
  - {name: fc1, type: dense, size: 64, from: pool1, init_gain: 3.0, bias_init: 0.2}
  - {name: out, type: dense, size: 120, from: fc1, init_gain: 2.0, bias_init: 0.2}
output:
  layer: out
  coding:
    - {name: u_a1, lo: 50, hi: 135, neurons: 10}
    - {name: v_a1, lo: 15, hi: 113, neurons: 10}
    - {name: u_a2, lo: 50, hi: 135, neurons: 10}
    - {name: v_a2, lo: 15, hi: 113, neurons: 10}
    - {name: u_b1, lo: 22, hi: 108, neurons: 10}
    - {name: v_b1, lo: 15, hi: 113, neurons: 10}
    - {name: u_b2, lo: 22, hi: 108, neurons: 10}
    - {name: v_b2, lo: 15, hi: 113, neurons: 10}
    - {name: alpha_a1, lo: 2.541592653589793, hi: 3.741592653589793, neurons: 6}
    - {name: alpha_a2, lo: 2.541592653589793, hi: 3.741592653589793, neurons: 6}
    - {name: alpha_b1, lo: -0.6, hi: 0.6, neurons: 6}
    - {name: alpha_b2, lo: -0.6, hi: 0.6, neurons: 6}
    - {name: radius_a1, lo: 3, hi: 10, neurons: 2}
    - {name: radius_a2, lo: 3, hi: 10, neurons: 2}
    - {name: radius_b1, lo: 3, hi: 10, neurons: 2}
    - {name: radius_b2, lo: 3, hi: 10, neurons: 2}
    - {name: valid_a1, lo: 0, hi: 1, neurons: 2}
    - {name: valid_a2, lo: 0, hi: 1, neurons: 2}
    - {name: valid_b1, lo: 0, hi: 1, neurons: 2}
    - {name: valid_b2, lo: 0, hi: 1, neurons: 2}
)";

// V1's foveal stage on the same frames: a 24 x 24 px crop (twice an object's diameter at
// downscale 16), du/dv on ±8 px (offsets of N(0, 2.5) px clipped to ±7.5: S/9.6 and S/3.2).
const char* kTinyFovea = R"(
name: v1_fovea_cli_tiny
module: v1_fovea
preset: custom
T: 4
seed: 3
input:
  shape: [1, 24, 24]
layers:
  - {name: conv1, type: conv2d, from: input, channels: 4, kernel: 3, stride: 1, padding: 1}
  - {name: pool1, type: avgpool2d, from: conv1, kernel: 2}
  - {name: fc1, type: dense, size: 48, from: pool1, init_gain: 3.0, bias_init: 0.2}
  - {name: out, type: dense, size: 40, from: fc1, init_gain: 2.0, bias_init: 0.2}
output:
  layer: out
  coding:
    - {name: du, lo: -8, hi: 8, neurons: 16}
    - {name: dv, lo: -8, hi: 8, neurons: 16}
    - {name: alpha, lo: -0.7, hi: 0.7, neurons: 8}
)";

// V1's axis stage on the same frames: a 16 x 16 px crop (about 5 radii at downscale 16), dv on
// ±4 px (offsets of N(0, 0.2 R) clipped to ±0.6 R, R ≈ 3.1 px).
const char* kTinyAxis = R"(
name: v1_axis_cli_tiny
module: v1_axis
preset: custom
T: 4
seed: 3
input:
  shape: [1, 16, 16]
layers:
  - {name: conv1, type: conv2d, from: input, channels: 4, kernel: 3, stride: 1, padding: 1}
  - {name: pool1, type: avgpool2d, from: conv1, kernel: 2}
  - {name: fc1, type: dense, size: 48, from: pool1, init_gain: 3.0, bias_init: 0.2}
  - {name: out, type: dense, size: 16, from: fc1, init_gain: 2.0, bias_init: 0.2}
output:
  layer: out
  coding:
    - {name: dv, lo: -4, hi: 4, neurons: 16}
)";

/// A v1 set read back: frames (N, 2, H, W), x (N, 12), the calibration's J_u.
struct V1Set {
  int n = 0, rows = 0, cols = 0;
  std::vector<std::uint8_t> frames;
  std::vector<double> x, radius;
  regions::Calibration cal;
  cv::Mat frame(int i, int cam) const {
    return cv::Mat(rows, cols, CV_8UC1,
                   const_cast<std::uint8_t*>(&frames[(size_t(i) * 2 + size_t(cam)) * rows * cols]))
        .clone();
  }
};

V1Set read_set(const std::string& path) {
  V1Set s;
  H5::H5File f(path, H5F_ACC_RDONLY);
  H5::DataSet fr = f.openDataSet("frames");
  hsize_t d[4];
  fr.getSpace().getSimpleExtentDims(d);
  s.n = int(d[0]);
  s.rows = int(d[2]);
  s.cols = int(d[3]);
  s.frames.resize(d[0] * d[1] * d[2] * d[3]);
  fr.read(s.frames.data(), H5::PredType::NATIVE_UINT8);
  s.x.resize(size_t(s.n) * 12);
  f.openDataSet("x").read(s.x.data(), H5::PredType::NATIVE_DOUBLE);
  s.radius.resize(size_t(s.n) * 4);
  f.openDataSet("radius_px").read(s.radius.data(), H5::PredType::NATIVE_DOUBLE);
  std::vector<double> J(12);
  f.openAttribute("J_u").read(H5::PredType::NATIVE_DOUBLE, J.data());
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 3; ++c) s.cal.J_u(r, c) = J[size_t(3 * r + c)];
  return s;
}

class TrainV1 : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("neuroservo_test_train_v1_" + std::to_string(::getpid())));
    fs::create_directories(*dir_ / "ds64");
    std::ofstream(*dir_ / "tiny_v1.yaml") << kTinyV1;
    std::ofstream(*dir_ / "tiny_fovea.yaml") << kTinyFovea;
    std::ofstream(*dir_ / "tiny_axis.yaml") << kTinyAxis;
    const Result a = run("dataset --module v1 --count 160 --seed 7 --downscale 16 --out " +
                         dir_->string());
    ASSERT_EQ(a.rc, 0) << a.output;
    const Result b = run("dataset --module v1 --count 4 --seed 7 --downscale 64 --out " +
                         (*dir_ / "ds64").string());
    ASSERT_EQ(b.rc, 0) << b.output;
    const Result c = run("dataset --module vh --count 4 --seed 7 --out " + dir_->string());
    ASSERT_EQ(c.rc, 0) << c.output;
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }
  static std::string p(const std::string& name) { return (*dir_ / name).string(); }
  static fs::path* dir_;
};
fs::path* TrainV1::dir_ = nullptr;

}  // namespace

// The positions (u, v) of the four views decoded by the backend on the held-out quarter (every
// 4th sample, as train's --val-split 0.25 --val-pick stride holds it out) against the truth, beside the trivial
// predictor (the training samples' mean). The tiny network on 120 training frames of 153 x 128 px
// reaches about 0.75 of the trivial rms after 16 epochs (11.0-11.7 px against 14.9 px, measured
// while writing this test); it must stay below 0.85 of it.
TEST_F(TrainV1, ATinyV1TrainedHereBeatsTheTrainingMeanAndRunsAsTheBackend) {
  const Result r = run("train v1 --preset " + p("tiny_v1.yaml") + " --data " + p("v1.h5") +
                       " --out " + p("v1.nsm") + " --epochs 16 --patience 0 --val-split 0.25" +
                       " --val-pick stride" +
                       " --batch 16 --lr 3e-3 --seed 2");
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_NE(r.output.find("epoch   1/16"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("position_rms rms"), std::string::npos) << r.output;  // px

  const snn::Model m = snn::load_model(p("v1.nsm"), "v1");
  EXPECT_EQ(m.provenance.metrics.at("frame_rows").get<int>(), 128);
  EXPECT_EQ(m.provenance.metrics.at("frame_cols").get<int>(), 153);
  EXPECT_EQ(m.provenance.metrics.at("bin").get<int>(), 2);
  EXPECT_TRUE(m.provenance.metrics.at("validation_errors").contains("alpha_a1"));

  const V1Set s = read_set(p("v1.h5"));
  // The set's frames are independent states: the networks alone, without the tracking rule.
  regions::VisualCortexSnn::Params untracked;
  untracked.track = false;
  regions::VisualCortexSnn v1(p("v1.nsm"), s.cal, {}, untracked);
  std::vector<double> mean(8, 0.0);
  int n_train = 0;
  for (int i = 0; i < s.n; ++i)
    if (i % 4 != 3) {
      for (int j = 0; j < 8; ++j) mean[size_t(j)] += s.x[size_t(12 * i + j)];
      ++n_train;
    }
  for (double& v : mean) v /= n_train;
  double se_net = 0, se_mean = 0;
  int n = 0;
  for (int i = 3; i < s.n; i += 4) {
    const regions::VisualState st = v1.step(std::uint64_t(i), s.frame(i, 0), s.frame(i, 1));
    for (int j = 0; j < 8; ++j) {
      const double t = s.x[size_t(12 * i + j)];
      ASSERT_TRUE(std::isfinite(st.x[j]));
      se_net += (st.x[j] - t) * (st.x[j] - t);
      se_mean += (mean[size_t(j)] - t) * (mean[size_t(j)] - t);
      ++n;
    }
    // A re-published step answers the same.
    const regions::VisualState again = v1.step(std::uint64_t(i), s.frame(i, 0), s.frame(i, 1));
    EXPECT_EQ(again.x, st.x);
  }
  const double rms_net = std::sqrt(se_net / n), rms_mean = std::sqrt(se_mean / n);
  EXPECT_LT(rms_net, 0.85 * rms_mean) << "snn " << rms_net << " px, training mean " << rms_mean;

  // eval perception runs it beside the teacher on the same frames and writes its JSON.
  const Result e = run("eval perception --module v1 --model " + p("v1.nsm") + " --data " +
                       p("v1.h5") + " --count 6 --out " + p("evp") + " --no-plot");
  ASSERT_EQ(e.rc, 0) << e.output;
  std::ifstream jf(p("evp/perception_v1.json"));
  const nlohmann::json j = nlohmann::json::parse(jf);
  EXPECT_EQ(j.at("snn").at("position_px").at("n").get<int>(), 6 * 8);
  // On these exact-calibration frames the teacher is far better than the tiny network.
  EXPECT_LT(j.at("teacher").at("position_px").at("rms").get<double>(),
            j.at("snn").at("position_px").at("rms").get<double>());
  ASSERT_TRUE(j.at("layers").is_array());
  EXPECT_EQ(j.at("layers").back().at("name").get<std::string>(), "out");
  EXPECT_GT(j.at("layers").back().at("firing_rate").get<double>(), 0.0);
  const Result wrong = run("eval perception --module v1 --model " + p("v1.nsm") + " --data " +
                           p("vh.h5") + " --out " + p("evx"));
  EXPECT_EQ(wrong.rc, 2) << wrong.output;
  EXPECT_NE(wrong.output.find("is a 'vh' dataset"), std::string::npos) << wrong.output;
  // A stage option outside the range its config key has is refused with that range.
  for (const auto& [arg, message] : std::vector<std::pair<std::string, std::string>>{
           {"--axis-gate 4", "--axis-gate: must be in [0, 3.2], got 4"},
           {"--fovea-passes 0", "--fovea-passes: must be in [1, 8], got 0"}}) {
    const Result r = run("eval perception --module v1 --model " + p("v1.nsm") + " --data " +
                         p("v1.h5") + " --out " + p("evy") + " " + arg);
    EXPECT_NE(r.rc, 0) << arg;
    EXPECT_NE(r.output.find(message), std::string::npos) << r.output;
  }

  // Frames of another size than the model's are refused.
  EXPECT_THROW(v1.step(1000, cv::Mat(64, 76, CV_8UC1, cv::Scalar(0)),
                       cv::Mat(64, 76, CV_8UC1, cv::Scalar(0))),
               std::invalid_argument);
  // So is a calibration of another scale (another downscale): at start, naming both.
  regions::Calibration other = s.cal;
  other.J_u *= 2.0;
  try {
    regions::VisualCortexSnn bad(p("v1.nsm"), other);
    ADD_FAILURE() << "a model of another scale was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("was trained on camera 1 frames of"), std::string::npos)
        << e.what();
  }
  // The config path: backend snn with model: builds it; the error of a bad model names the key.
  regions::VisualCortexServiceConfig c;
  c.backend.backend = regions::Backend::snn;
  c.calibration = s.cal;
  c.model.path = p("v1.nsm");
  c.model.where = "v1.yaml: key 'model'";
  EXPECT_NE(regions::make_primary_visual_cortex(c), nullptr);
  c.model.path = p("vh.h5");
  try {
    regions::make_primary_visual_cortex(c);
    ADD_FAILURE() << "a data file was accepted as a model";
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("v1.yaml: key 'model'"), std::string::npos) << e.what();
  }
}

TEST_F(TrainV1, DataOfAnotherModuleOrFrameSizeIsRefusedNamingWhatIsWrong) {
  Result r = run("train v1 --preset " + p("tiny_v1.yaml") + " --data " + p("vh.h5") + " --out " +
                 p("x.nsm"));
  EXPECT_EQ(r.rc, 2) << r.output;
  EXPECT_NE(r.output.find("is a 'vh' dataset; train v1 needs a 'v1' one"), std::string::npos)
      << r.output;
  // Downscale 64: 38 x 32 px frames, smaller than the 76 x 64 px per camera the tiny net needs.
  r = run("train v1 --preset " + p("tiny_v1.yaml") + " --data " + p("ds64/v1.h5") + " --out " +
          p("x.nsm"));
  EXPECT_EQ(r.rc, 2) << r.output;
  EXPECT_NE(r.output.find("(frames 38 x 32 px)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("smaller than the network's 76 x 64 px input per camera"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(p("x.nsm")));
}

TEST_F(TrainV1, AModelOfAnotherModuleIsRefused) {
  // A cerebellum preset's network saved as a model: V1's backend refuses it naming the module.
  snn::Network net(snn::load_description(snn::presets_dir() + "/cerebellum_compact.yaml"));
  snn::save_model(p("cb.nsm"), net, {});
  regions::Calibration cal;
  try {
    regions::VisualCortexSnn v1(p("cb.nsm"), cal);
    ADD_FAILURE() << "a cerebellum model was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cerebellum"), std::string::npos) << e.what();
  }
  // And a v1 description whose outputs are not V1's is refused by the coding check.
  std::string text = kTinyV1;
  text.replace(text.find("valid_b2"), 8, "valid_c2");
  std::ofstream(p("bad.yaml")) << text;
  const Result r = run("train v1 --preset " + p("bad.yaml") + " --data " + p("v1.h5") +
                       " --out " + p("x.nsm"));
  EXPECT_EQ(r.rc, 2) << r.output;
  EXPECT_NE(r.output.find("unknown V1 output 'valid_c2'"), std::string::npos) << r.output;
}

// The foveal stage, trained here: on the held-out quarter's views, each seen through crops
// centred on the truth plus fixed offsets (3 px each way, as a global stage would miss it), its
// decoded end faces beat the trivial answer (the crop's centre: the training offsets' mean is 0)
// by a stated factor. Measured while writing this test: 0.32 of the trivial rms after 12
// epochs (0.98 px against 3.05 px); it must stay below 0.7. Then the backend runs both stages, and a fovea trained on
// frames of another downscale is refused at start, naming the fovea's file.
TEST_F(TrainV1, ATinyFoveaTrainedHereBeatsTheCropsCentreAndRunsBehindTheGlobalStage) {
  const Result r = run("train v1_fovea --preset " + p("tiny_fovea.yaml") + " --data " +
                       p("v1.h5") + " --out " + p("fovea.nsm") +
                       " --epochs 12 --patience 0 --val-split 0.25 --val-pick stride --batch 16" +
                       " --lr 3e-3 --seed 2");
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_NE(r.output.find("position_rms rms"), std::string::npos) << r.output;
  const snn::Model m = snn::load_model(p("fovea.nsm"), "v1_fovea");
  EXPECT_EQ(m.provenance.metrics.at("crops").at("size_px").get<int>(), 24);

  const V1Set s = read_set(p("v1.h5"));
  snn::InferenceSession session(m.network);
  const snn::NetworkDesc& d = m.network.description();
  double se_net = 0, se_centre = 0;
  int n = 0;
  for (int i = 3; i < s.n; i += 4)
    for (int view = 0; view < 4; ++view) {
      const int obj = view / 2, cam = view % 2;
      const cv::Mat f = s.frame(i, cam);
      const snn::BinaryImage b = regions::V1FoveaCoding::binarise(f.ptr<std::uint8_t>(), s.rows, s.cols);
      const double u = s.x[size_t(12 * i + 4 * obj + 2 * cam)],
                   v = s.x[size_t(12 * i + 4 * obj + 2 * cam + 1)];
      for (const auto& [du, dv] : {std::pair{3.0, 3.0}, {-3.0, 3.0}, {3.0, -3.0}, {-3.0, -3.0}}) {
        const auto c = regions::V1FoveaCoding::crop_at(d, view, u + du, v + dv, s.rows, s.cols);
        session.run(regions::V1FoveaCoding::input(b, c));
        const auto w = regions::V1FoveaCoding::decode(d, c, session.decoded());
        se_net += (w.u - u) * (w.u - u) + (w.v - v) * (w.v - v);
        se_centre += (c.mid_u() - u) * (c.mid_u() - u) + (c.mid_v() - v) * (c.mid_v() - v);
        n += 2;
      }
    }
  const double rms_net = std::sqrt(se_net / n), rms_centre = std::sqrt(se_centre / n);
  std::cout << "fovea " << rms_net << " px rms, crop centre " << rms_centre << " px\n";
  EXPECT_LT(rms_net, 0.7 * rms_centre) << "fovea " << rms_net << " px, crop centre " << rms_centre;

  // Behind the global stage (the tiny one of the test above, or one trained here).
  if (!fs::exists(p("v1.nsm"))) {
    const Result g = run("train v1 --preset " + p("tiny_v1.yaml") + " --data " + p("v1.h5") +
                         " --out " + p("v1.nsm") + " --epochs 2 --patience 0 --seed 2");
    ASSERT_EQ(g.rc, 0) << g.output;
  }
  regions::VisualCortexSnn::Params vp;
  vp.track = false;  // the stages' own answer (a first frame's flagged view would be unknown)
  vp.fovea_passes = 2;
  regions::VisualCortexSnn both(p("v1.nsm"), s.cal, {{p("fovea.nsm")}}, vp);
  EXPECT_TRUE(both.has_fovea());
  const regions::VisualState st = both.step(3, s.frame(3, 0), s.frame(3, 1));
  for (int j = 0; j < 12; ++j) EXPECT_TRUE(std::isfinite(st.x[j])) << j;
  bool fovea_layers = false;
  for (const auto& l : both.last_stats()) fovea_layers |= l.name == "fovea0/out";
  EXPECT_TRUE(fovea_layers);

  // A fovea trained on downscale-64 frames (38 x 32 px) behind a global stage of 153 x 128 px:
  // refused at start (by its scale, checked first, or its frame size).
  const Result small = run("train v1_fovea --preset " + p("tiny_fovea.yaml") + " --data " +
                           p("ds64/v1.h5") + " --out " + p("fovea64.nsm") +
                           " --epochs 1 --patience 0 --val-split 0.25 --seed 2");
  ASSERT_EQ(small.rc, 0) << small.output;
  try {
    regions::VisualCortexSnn bad(p("v1.nsm"), s.cal, {{p("fovea64.nsm")}}, vp);
    ADD_FAILURE() << "a fovea of another frame size was accepted";
  } catch (const std::runtime_error& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("fovea model file"), std::string::npos) << w;
    EXPECT_TRUE(w.find("38 x 32") != std::string::npos || w.find("px/um") != std::string::npos)
        << w;
  }
}

// The axis stage, trained here: on the held-out quarter's views, crops centred 4 radii behind the
// truth's end face along its axis and ±0.5 R off it (as the foveal α's error puts them); the
// network's axis offset beats the trivial answer (0: the crop's centre on the axis) by a stated
// factor. Measured while writing this test: 0.19 of the trivial rms after 12 epochs (0.60 px
// against 3.23 px on 320 crops); it must stay below 0.5. Then the backend
// runs global, foveal and axis stages and counts where the axis α was used; an axis stage
// without a foveal one is refused.
TEST_F(TrainV1, ATinyAxisStageTrainedHereFindsTheAxisAndRunsBehindTheFovea) {
  const Result r = run("train v1_axis --preset " + p("tiny_axis.yaml") + " --data " + p("v1.h5") +
                       " --out " + p("axis.nsm") +
                       " --epochs 12 --patience 0 --val-split 0.25 --val-pick stride --batch 16" +
                       " --lr 3e-3 --seed 2");
  ASSERT_EQ(r.rc, 0) << r.output;
  const snn::Model m = snn::load_model(p("axis.nsm"), "v1_axis");
  EXPECT_EQ(m.provenance.metrics.at("crops").at("size_px").get<int>(), 16);

  const V1Set s = read_set(p("v1.h5"));
  snn::InferenceSession session(m.network);
  const snn::NetworkDesc& d = m.network.description();
  double se_net = 0, se_zero = 0;
  int n = 0;
  for (int i = 3; i < s.n; i += 4)
    for (int view = 0; view < 4; ++view) {
      const int obj = view / 2, cam = view % 2;
      const double u = s.x[size_t(12 * i + 4 * obj + 2 * cam)],
                   v = s.x[size_t(12 * i + 4 * obj + 2 * cam + 1)], a = s.x[size_t(12 * i + 8 + view)],
                   R = s.radius[size_t(4 * i + view)];
      if (!std::isfinite(u) || !std::isfinite(v) || !std::isfinite(a)) continue;
      const cv::Mat f = s.frame(i, cam);
      const snn::BinaryImage b = regions::V1FoveaCoding::binarise(f.ptr<std::uint8_t>(), s.rows, s.cols);
      for (const double e : {0.5 * R, -0.5 * R}) {
        const double qu = u + 4 * R * std::cos(a) - e * std::sin(a),
                     qv = v + 4 * R * std::sin(a) + e * std::cos(a);
        if (qu < 8 || qv < 8 || qu > s.cols - 8 || qv > s.rows - 8) continue;
        const auto c = regions::V1FoveaCoding::crop_at(d, view, qu, qv, s.rows, s.cols);
        const double truth = regions::V1AxisCoding::offset(c, u, v, a);
        if (!std::isfinite(truth)) continue;
        session.run(regions::V1FoveaCoding::input(b, c));
        const auto q = regions::V1AxisCoding::decode(d, c, session.decoded());
        se_net += std::pow(q[1] - c.mid_v() - truth, 2);
        se_zero += truth * truth;
        ++n;
      }
    }
  ASSERT_GT(n, 40);
  const double rms_net = std::sqrt(se_net / n), rms_zero = std::sqrt(se_zero / n);
  std::cout << "axis " << rms_net << " px rms, crop centre " << rms_zero << " px, " << n << " crops\n";
  EXPECT_LT(rms_net, 0.5 * rms_zero) << "axis " << rms_net << " px, crop centre " << rms_zero;

  if (!fs::exists(p("v1.nsm"))) {
    const Result g = run("train v1 --preset " + p("tiny_v1.yaml") + " --data " + p("v1.h5") +
                         " --out " + p("v1.nsm") + " --epochs 2 --patience 0 --seed 2");
    ASSERT_EQ(g.rc, 0) << g.output;
  }
  if (!fs::exists(p("fovea.nsm"))) {
    const Result g = run("train v1_fovea --preset " + p("tiny_fovea.yaml") + " --data " +
                         p("v1.h5") + " --out " + p("fovea.nsm") + " --epochs 2 --patience 0 --seed 2");
    ASSERT_EQ(g.rc, 0) << g.output;
  }
  regions::VisualCortexSnn::Params vp;
  vp.track = false;  // the stages' own answer (a first frame's flagged view would be unknown)
  vp.axis_gate_rad = 3.2;  // every angle the stage finds is taken: the counts are its own
  regions::VisualCortexSnn all(p("v1.nsm"), s.cal, {{p("fovea.nsm")}, p("axis.nsm")}, vp);
  EXPECT_TRUE(all.has_axis());
  for (int i = 0; i < 8; ++i) {
    const regions::VisualState st = all.step(std::uint64_t(i), s.frame(i, 0), s.frame(i, 1));
    for (int j = 0; j < 12; ++j) EXPECT_TRUE(std::isfinite(st.x[j])) << j;
  }
  const auto& k = all.axis_counts();
  EXPECT_EQ(k.two_points + k.one_point + k.gated + k.no_point, 32);
  EXPECT_EQ(k.gated, 0);
  EXPECT_GT(k.two_points + k.one_point, 0);
  bool axis_layers = false;
  for (const auto& l : all.last_stats()) axis_layers |= l.name == "axis/out";
  EXPECT_TRUE(axis_layers || k.two_points + k.one_point == 0);
  // The axis stage without a foveal one, or a foveal model in its slot: refused.
  EXPECT_THROW(regions::VisualCortexSnn(p("v1.nsm"), s.cal, {{}, p("axis.nsm")}, vp),
               std::invalid_argument);
  try {
    regions::VisualCortexSnn bad(p("v1.nsm"), s.cal, {{p("fovea.nsm")}, p("fovea.nsm")}, vp);
    ADD_FAILURE() << "a foveal model was accepted as the axis stage";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("expected 'v1_axis'"), std::string::npos) << e.what();
  }
}
