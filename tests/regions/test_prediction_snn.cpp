// A prediction member's snn backend (regions/prediction_snn.hpp) and its config: a tiny member
// trained here on smooth trajectories beats holding the last value; a re-published step answers
// the same; members differ in their LSM; model and key errors name the file and key.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <random>

#include <neuroservo/io/config.hpp>
#include <neuroservo/regions/backends.hpp>
#include <neuroservo/regions/prediction_snn.hpp>
#include <neuroservo/regions/service_config.hpp>
#include <neuroservo/snn/fit.hpp>
#include <neuroservo/snn/model_file.hpp>

using namespace neuroservo;
namespace fs = std::filesystem;
using regions::PfcPredictCoding;
using regions::PredictionMemberSnn;

namespace {

/// A tiny member: the changes over 1 and 2 steps in (push-pull pairs), LSM 3×3×3, one FC layer, q = 2 out (T = 10).
const char* kTiny = R"(
name: pfc_predict_tiny
module: pfc_predict
preset: custom
T: 10
seed: 2
input:
  size: 60
  coding:
    - {name: d1_x_plus, lo: 0, hi: 60, neurons: 5}
    - {name: d1_x_minus, lo: 0, hi: 60, neurons: 5}
    - {name: d1_y_plus, lo: 0, hi: 60, neurons: 5}
    - {name: d1_y_minus, lo: 0, hi: 60, neurons: 5}
    - {name: d1_z_plus, lo: 0, hi: 60, neurons: 5}
    - {name: d1_z_minus, lo: 0, hi: 60, neurons: 5}
    - {name: d2_x_plus, lo: 0, hi: 120, neurons: 5}
    - {name: d2_x_minus, lo: 0, hi: 120, neurons: 5}
    - {name: d2_y_plus, lo: 0, hi: 120, neurons: 5}
    - {name: d2_y_minus, lo: 0, hi: 120, neurons: 5}
    - {name: d2_z_plus, lo: 0, hi: 120, neurons: 5}
    - {name: d2_z_minus, lo: 0, hi: 120, neurons: 5}
layers:
  - {name: lsm, type: lsm, grid: [3, 3, 3], from: input, input_gain: 3.0, seed: 5}
  - {name: fc1, type: dense, size: 64, from: lsm}
  - {name: out, type: dense, size: 48, from: fc1}
output:
  layer: out
  coding:
    - {name: p1_x, lo: -60, hi: 60, neurons: 8}
    - {name: p1_y, lo: -60, hi: 60, neurons: 8}
    - {name: p1_z, lo: -60, hi: 60, neurons: 8}
    - {name: p2_x, lo: -120, hi: 120, neurons: 8}
    - {name: p2_y, lo: -120, hi: 120, neurons: 8}
    - {name: p2_z, lo: -120, hi: 120, neurons: 8}
)";

snn::NetworkDesc tiny() { return snn::parse_description(snn::yaml_to_json(kTiny)); }

/// A window of a constant-velocity trajectory (|v| up to ~40 µm a step per axis): s_{t−4..t}
/// and s_{t+1}, s_{t+2}.
struct Window {
  std::array<Eigen::Vector3d, 5> history;
  std::vector<Eigen::Vector3d> next;
};

std::vector<Window> windows(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Window> out;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d s0(800 * u(rng), 800 * u(rng), 800 * u(rng));
    const Eigen::Vector3d v(15 * g(rng), 15 * g(rng), 15 * g(rng));
    Window w;
    for (int k = 0; k < 5; ++k) w.history[k] = s0 + double(k - 4) * v;
    for (int j = 1; j <= 2; ++j) w.next.push_back(s0 + double(j) * v);
    out.push_back(w);
  }
  return out;
}

snn::Dataset to_dataset(const snn::Network& net, const std::vector<Window>& v) {
  snn::Dataset d;
  for (const Window& w : v) {
    d.inputs.push_back(net.encode_input(PfcPredictCoding::inputs(net.description(), w.history)));
    const auto t = PfcPredictCoding::targets(net.description(), w.history[4], w.next);
    snn::Vector tv(long(t.size()));
    for (size_t j = 0; j < t.size(); ++j) tv[long(j)] = snn::Scalar(t[j]);
    d.targets.push_back(tv);
  }
  return d;
}

struct Dir {
  fs::path p = fs::temp_directory_path() /
               ("ns_pfcsnn_" + std::to_string(::getpid()) + "_" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name());
  Dir() { fs::create_directories(p); }
  ~Dir() { fs::remove_all(p); }
};

/// A model file of member `member` of the tiny preset, trained for `epochs`.
std::string save_tiny(const fs::path& dir, int epochs, int member = 0,
                      const std::string& name = "member.nsm") {
  snn::Network net(PfcPredictCoding::member_description(tiny(), member));
  if (epochs > 0) {
    const auto train = to_dataset(net, windows(1000, 1));
    const auto val = to_dataset(net, windows(100, 2));
    snn::TrainOptions o;
    o.epochs = epochs;
    o.batch_size = 16;
    o.learning_rate = 3e-3;
    snn::FitOptions f;
    f.patience = 0;
    snn::fit(net, train, val, o, f);
  }
  snn::Provenance p;
  p.metrics["member"] = member;
  const std::string path = (dir / name).string();
  snn::save_model(path, net, p);
  return path;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST(PredictionMemberSnn, ATinyMemberTrainedHereBeatsHoldingTheLastValue) {
  Dir dir;
  PredictionMemberSnn m(save_tiny(dir.p, 30), 0, 2);
  double se = 0, se_hold = 0;
  const auto test = windows(200, 3);
  for (const Window& w : test) {
    m.reset();
    std::vector<Eigen::Vector3d> p;
    for (int k = 0; k < 5; ++k) p = m.step(std::uint64_t(100 + k), w.history[k]);
    ASSERT_EQ(p.size(), 2u);
    se += (p[0] - w.next[0]).squaredNorm();
    se_hold += (w.history[4] - w.next[0]).squaredNorm();
  }
  const double rms = std::sqrt(se / double(test.size()));
  const double rms_hold = std::sqrt(se_hold / double(test.size()));
  // Holding the last value misses by |v| ≈ 26 µm; the member has to learn the motion.
  EXPECT_LT(rms, rms_hold / 3.0) << "rms " << rms << " um, hold-last " << rms_hold << " um";
}

TEST(PredictionMemberSnn, ARepublishedStepAnswersTheSame) {
  Dir dir;
  PredictionMemberSnn m(save_tiny(dir.p, 0), 0, 2);
  const auto w = windows(1, 4)[0];
  EXPECT_TRUE(m.step(0, w.history[0], false).empty());  // nothing known yet
  std::vector<Eigen::Vector3d> first;
  for (int k = 0; k < 5; ++k) first = m.step(std::uint64_t(k), w.history[k]);
  const auto again = m.step(4, w.history[4]);
  ASSERT_EQ(again.size(), first.size());
  for (size_t j = 0; j < first.size(); ++j) EXPECT_EQ(again[j], first[j]);
  // A new episode from step 0 forgets the old one, as a fresh member does.
  PredictionMemberSnn fresh(save_tiny(dir.p, 0, 0, "b.nsm"), 0, 2);
  const auto a = m.step(0, w.history[2]), b = fresh.step(0, w.history[2]);
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a[0], b[0]);
}

TEST(PredictionMemberSnn, MissingStepsAreFilledFromALineThroughTheKnownOnes) {
  const Eigen::Vector3d v(3, -2, 1), s0(100, 200, 300);
  std::map<std::uint64_t, Eigen::Vector3d> known{{8, s0 + 8 * v}, {10, s0 + 10 * v}};
  const auto h = PredictionMemberSnn::fill_history(known, 10);  // steps 6..10
  for (int i = 0; i < 5; ++i) EXPECT_LT((h[i] - (s0 + double(6 + i) * v)).norm(), 1e-9) << i;
  const auto one = PredictionMemberSnn::fill_history({{10, s0}}, 10);  // no motion known yet
  for (const auto& s : one) EXPECT_EQ(s, s0);
}

TEST(PredictionMemberSnn, MembersDifferInTheirLsmAndMemberZeroIsThePreset) {
  const auto d0 = PfcPredictCoding::member_description(tiny(), 0);
  const auto d1 = PfcPredictCoding::member_description(tiny(), 1);
  const int l = d0.index_of("lsm");
  EXPECT_EQ(d0.layers[l].seed, tiny().layers[l].seed);
  EXPECT_EQ(d0.layers[l].lambda, tiny().layers[l].lambda);
  EXPECT_NE(d1.layers[l].seed, d0.layers[l].seed);
  EXPECT_NE(d1.layers[l].lambda, d0.layers[l].lambda);
  EXPECT_NE(d1.seed, d0.seed);
}

TEST(PredictionMemberSnn, ConfigKeysAndModelErrorsNameTheFileAndKey) {
  Dir dir;
  save_tiny(dir.p, 0, 0, "m0.nsm");
  save_tiny(dir.p, 0, 1, "m1.nsm");
  const std::string cfg = (dir.p / "pfc_predict.yaml").string();
  auto load = [&](const std::string& text) {
    auto r = io::ConfigReader::from_string(text, cfg);
    return regions::load_prediction_member_config(r);
  };
  EXPECT_NE(error_of([&] { load("backend: snn\n"); })
                .find(cfg + ": key 'model' is required with backend: snn"),
            std::string::npos);
  EXPECT_NE(error_of([&] { load("model: m0.nsm\n"); })
                .find("key 'model' is used only with backend: snn"),
            std::string::npos);
  EXPECT_NE(error_of([&] { load("backend: snn\norder: 1\nmodel: m0.nsm\n"); })
                .find(cfg + ": key 'order' is used only with backend: teacher"),
            std::string::npos);
  // "{member}" picks each member's file; a relative path is taken from the config's folder.
  auto c = load("backend: snn\nhorizon: 2\nmodel: m{member}.nsm\n");
  for (int i : {0, 1}) {
    c.params.member = i;
    const auto p = regions::make_predictor(c);
    ASSERT_NE(dynamic_cast<const PredictionMemberSnn*>(p.get()), nullptr);
    EXPECT_EQ(p->member(), i);
  }
  // Another member's model, another horizon, not a model file: named with the file and key.
  c = load("backend: snn\nhorizon: 2\nmodel: m1.nsm\n");
  const std::string other = error_of([&] { regions::make_predictor(c); });
  EXPECT_NE(other.find(cfg + ": key 'model': model file"), std::string::npos) << other;
  EXPECT_NE(other.find("trained as member 1, this is member 0"), std::string::npos) << other;
  const std::string q = error_of([&] { regions::make_predictor(load("backend: snn\nmodel: m0.nsm\n")); });
  EXPECT_NE(q.find("predicts q = 2 steps, the config's horizon is 3"), std::string::npos) << q;
  std::ofstream(dir.p / "bad.nsm") << "not a model";
  const std::string bad =
      error_of([&] { regions::make_predictor(load("backend: snn\nhorizon: 2\nmodel: bad.nsm\n")); });
  EXPECT_NE(bad.find(cfg + ": key 'model'"), std::string::npos) << bad;
  EXPECT_NE(bad.find("bad.nsm"), std::string::npos) << bad;
}

TEST(PredictionMemberSnn, AModelOfAnotherLayoutIsRefused) {
  Dir dir;
  std::string y = kTiny;
  const std::string from = "name: p1_x", to = "name: p1_r";  // absolute coding: not this build's
  y.replace(y.find(from), from.size(), to);
  snn::Network net(snn::parse_description(snn::yaml_to_json(y)));
  const std::string path = (dir.p / "other.nsm").string();
  snn::save_model(path, net, {});
  const std::string e = error_of([&] { PredictionMemberSnn m(path, 0, 2); });
  EXPECT_NE(e.find("output coding"), std::string::npos) << e;
  EXPECT_NE(e.find("other.nsm"), std::string::npos) << e;
}
