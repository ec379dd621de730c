// The prediction summary's snn backend (regions/summary_snn.hpp) and its config: a tiny summary
// trained here on synthetic members (one of three much noisier) beats the plain mean of the
// members, its σ grows when the members disagree, it answers a lost member sensibly (by member
// index, through PredictionSummary's deadline), and model and key errors name the file and key.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <random>

#include <neuroservo/io/config.hpp>
#include <neuroservo/regions/backends.hpp>
#include <neuroservo/regions/prediction.hpp>
#include <neuroservo/regions/service_config.hpp>
#include <neuroservo/regions/summary_snn.hpp>
#include <neuroservo/snn/description.hpp>
#include <neuroservo/snn/fit.hpp>
#include <neuroservo/snn/model_file.hpp>

using namespace neuroservo;
namespace fs = std::filesystem;
using regions::PfcSummaryCoding;
using regions::PredictionSummarySnn;

namespace {

/// A tiny summary: 3 member slots, q = 1, one hidden layer of 64, T = 10.
std::string tiny_yaml() {
  std::string y = R"(
name: pfc_summary_tiny
module: pfc_summary
preset: custom
T: 10
seed: 3
input:
  size: 117
  coding:
)";
  for (int i = 0; i < 3; ++i) {
    y += "    - {name: present_m" + std::to_string(i) + ", lo: 0, hi: 1, neurons: 3}\n";
    for (const char* a : {"x", "y", "z"})
      for (const char* pm : {"plus", "minus"})
        y += "    - {name: m" + std::to_string(i) + "_p1_" + a + "_" + pm +
             ", lo: 0, hi: 30, neurons: 6}\n";
  }
  y += R"(layers:
  - {name: fc1, type: dense, size: 64, from: input}
  - {name: out, type: dense, size: 46, from: fc1}
output:
  layer: out
  coding:
)";
  for (const char* a : {"x", "y", "z"})
    for (const char* pm : {"plus", "minus"})
      y += std::string("    - {name: p1_") + a + "_" + pm + ", lo: 0, hi: 20, neurons: 6}\n";
  y += "    - {name: sigma1, lo: 0, hi: 40, neurons: 10}\n";
  return y;
}

snn::NetworkDesc tiny() { return snn::parse_description(snn::yaml_to_json(tiny_yaml())); }

/// One step of three synthetic members: the truth plus noise of scale λ (1..6 µm a axis, drawn
/// per window) × (1, 1, 3): member 2 is three times as noisy, so the plain mean is not the best
/// combination and the error grows with the members' disagreement.
struct Window {
  std::vector<std::vector<Eigen::Vector3d>> members;  // [slot][j], q = 1
  std::vector<Eigen::Vector3d> truth;
};

std::vector<Window> windows(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> u(-1, 1), lam(1, 6);
  std::vector<Window> out;
  for (int i = 0; i < n; ++i) {
    Window w;
    const Eigen::Vector3d s(900 * u(rng), 900 * u(rng), 900 * u(rng));
    w.truth = {s};
    const double l = lam(rng);
    for (double k : {1.0, 1.0, 3.0})
      w.members.push_back({s + l * k * Eigen::Vector3d(g(rng), g(rng), g(rng))});
    out.push_back(w);
  }
  return out;
}

/// Training windows drop a random proper subset of the members half of the time, as `neuroservo
/// train pfc_summary` does.
snn::Dataset to_dataset(const snn::Network& net, const std::vector<Window>& v, unsigned seed) {
  std::mt19937 rng(seed);
  snn::Dataset d;
  for (const Window& w : v) {
    auto by_slot = w.members;
    if (rng() & 1u) {
      const unsigned mask = 1u + unsigned(rng() % 6u);
      for (int i = 0; i < 3; ++i)
        if (!(mask & (1u << i))) by_slot[std::size_t(i)].clear();
    }
    const auto c = PfcSummaryCoding::reference(by_slot, 1);
    d.inputs.push_back(net.encode_input(PfcSummaryCoding::inputs(net.description(), by_slot)));
    const auto t = PfcSummaryCoding::targets(net.description(), c, w.truth);
    snn::Vector tv(long(t.size()));
    for (size_t j = 0; j < t.size(); ++j) tv[long(j)] = snn::Scalar(t[j]);
    d.targets.push_back(tv);
  }
  return d;
}

struct Dir {
  fs::path p = fs::temp_directory_path() /
               ("ns_sumsnn_" + std::to_string(::getpid()) + "_" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name());
  Dir() { fs::create_directories(p); }
  ~Dir() { fs::remove_all(p); }
};

/// The tiny summary, trained for `epochs` (0: initial weights), as a model file.
std::string save_tiny(const fs::path& dir, int epochs, const std::string& name = "summary.nsm") {
  snn::Network net(tiny());
  if (epochs > 0) {
    const auto train = to_dataset(net, windows(1500, 1), 11);
    const auto val = to_dataset(net, windows(150, 2), 12);
    snn::TrainOptions o;
    o.epochs = epochs;
    o.batch_size = 16;
    o.learning_rate = 3e-3;
    snn::FitOptions f;
    f.patience = 0;
    snn::fit(net, train, val, o, f);
  }
  const std::string path = (dir / name).string();
  snn::save_model(path, net, {});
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

/// One trained tiny summary for the tests that need it (training takes a few seconds).
const std::string& trained() {
  static const fs::path dir = fs::temp_directory_path() /
                              ("ns_sumsnn_trained_" + std::to_string(::getpid()));
  static const std::string path = [] {
    fs::create_directories(dir);
    return save_tiny(dir, 15);
  }();
  return path;
}

struct Cleanup {
  ~Cleanup() {
    fs::remove_all(fs::temp_directory_path() / ("ns_sumsnn_trained_" + std::to_string(::getpid())));
  }
} cleanup;

}  // namespace

TEST(PredictionSummarySnn, ATinySummaryTrainedHereBeatsThePlainMean) {
  PredictionSummarySnn s(trained(), 1, 3);
  double se = 0, se_mean = 0;
  const auto test = windows(300, 3);
  for (const Window& w : test) {
    const regions::SummaryOut out = s.summarise(7, w.members);
    ASSERT_EQ(out.members, 3);
    ASSERT_EQ(out.mean.size(), 1u);
    const regions::SummaryOut plain = regions::PredictionSummary::summarise(7, w.members, 1);
    se += (out.mean[0] - w.truth[0]).squaredNorm();
    se_mean += (plain.mean[0] - w.truth[0]).squaredNorm();
  }
  const double rms = std::sqrt(se / double(test.size()));
  const double rms_mean = std::sqrt(se_mean / double(test.size()));
  // The plain mean carries a third of the noisy member's error (rms ≈ 1.1 λ√3 ≈ 7 µm); the
  // best weighting about 0.69 λ√3. The network has to learn to trust member 2 less.
  EXPECT_LT(rms, 0.9 * rms_mean) << "rms " << rms << " um, plain mean " << rms_mean << " um";
}

TEST(PredictionSummarySnn, SigmaGrowsWhenTheMembersDisagree) {
  PredictionSummarySnn s(trained(), 1, 3);
  const Eigen::Vector3d t(100, -200, 300);
  const std::vector<std::vector<Eigen::Vector3d>> agree = {
      {t + Eigen::Vector3d(0.5, 0, 0)}, {t - Eigen::Vector3d(0.5, 0, 0)}, {t}};
  const std::vector<std::vector<Eigen::Vector3d>> disagree = {
      {t + Eigen::Vector3d(6, -4, 3)}, {t - Eigen::Vector3d(5, -3, 4)}, {t + Eigen::Vector3d(-12, 15, 10)}};
  const double s_agree = s.summarise(1, agree).sigma[0];
  const double s_disagree = s.summarise(1, disagree).sigma[0];
  EXPECT_GT(s_disagree, 2.0 * s_agree) << "agree " << s_agree << ", disagree " << s_disagree;
  EXPECT_GT(s_agree, 0.0);  // even agreeing members are not exact: λ ≥ 1 in training
}

TEST(PredictionSummarySnn, ALostMemberStillGivesASensibleSummaryByMemberIndex) {
  PredictionSummarySnn s(trained(), 1, 3);
  const auto test = windows(300, 4);
  double se2 = 0, se2_mean = 0, se1 = 0, se1_member = 0;
  for (const Window& w : test) {
    // Member 2 lost: members 0 and 1 by index.
    const regions::SummaryOut two = s.summarise_members(3, {0, 1}, {w.members[0], w.members[1]});
    EXPECT_EQ(two.members, 2);
    const auto plain = regions::PredictionSummary::summarise(3, {w.members[0], w.members[1]}, 1);
    se2 += (two.mean[0] - w.truth[0]).squaredNorm();
    se2_mean += (plain.mean[0] - w.truth[0]).squaredNorm();
    // Only member 2 (the noisy one) heard.
    const regions::SummaryOut one = s.summarise_members(3, {2}, {w.members[2]});
    EXPECT_EQ(one.members, 1);
    ASSERT_EQ(one.sigma.size(), 1u);
    EXPECT_GT(one.sigma[0], 0.0);  // one member is not certainty (the teacher says σ = 0)
    se1 += (one.mean[0] - w.truth[0]).squaredNorm();
    se1_member += (w.members[2][0] - w.truth[0]).squaredNorm();
  }
  const double n = double(test.size());
  EXPECT_LT(std::sqrt(se2 / n), 1.15 * std::sqrt(se2_mean / n));
  EXPECT_LT(std::sqrt(se1 / n), 1.15 * std::sqrt(se1_member / n));
  // A member index without a slot is not used, nor is a prediction of another horizon.
  const auto w = test[0];
  EXPECT_EQ(s.summarise_members(3, {0, 5}, {w.members[0], w.members[1]}).members, 1);
  EXPECT_EQ(s.summarise_members(3, {0, 1}, {w.members[0], {}}).members, 1);
  EXPECT_EQ(s.summarise_members(3, {}, {}).members, 0);
  EXPECT_TRUE(s.summarise_members(3, {}, {}).mean.empty());

  // Through the service's collector: member 1 never arrives; after the deadline the summary of
  // members 0 and 2 is the network's on slots 0 and 2 (not slots 0 and 1).
  regions::PredictionSummary::Params p;
  p.expected_members = 3;
  p.horizon = 1;
  p.deadline_s = 0.05;
  auto net = std::make_shared<PredictionSummarySnn>(trained(), 1, 3);
  regions::PredictionSummary collect(p, net);
  const auto t0 = regions::PredictionSummary::Clock::now();
  EXPECT_FALSE(collect.add(9, 0, w.members[0], t0));
  EXPECT_FALSE(collect.add(9, 2, w.members[2], t0));
  const auto out = collect.poll(t0 + std::chrono::milliseconds(60));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].members, 2);
  EXPECT_FALSE(out[0].complete);
  PredictionSummarySnn direct(trained(), 1, 3);
  const auto expect = direct.summarise_slots(9, {w.members[0], {}, w.members[2]});
  EXPECT_EQ(out[0].mean[0], expect.mean[0]);
  EXPECT_EQ(out[0].sigma[0], expect.sigma[0]);
}

TEST(PredictionSummarySnn, ConfigKeysAndModelErrorsNameTheFileAndKey) {
  Dir dir;
  save_tiny(dir.p, 0, "s.nsm");
  const std::string cfg = (dir.p / "pfc_summary.yaml").string();
  auto load = [&](const std::string& text) {
    auto r = io::ConfigReader::from_string(text, cfg);
    return regions::load_prediction_summary_config(r);
  };
  EXPECT_NE(error_of([&] { load("backend: snn\n"); })
                .find(cfg + ": key 'model' is required with backend: snn"),
            std::string::npos);
  EXPECT_NE(error_of([&] { load("model: s.nsm\n"); })
                .find("key 'model' is used only with backend: snn"),
            std::string::npos);
  const auto c = load("backend: snn\nhorizon: 1\nmembers: 3\nmodel: s.nsm\n");
  const auto ok = regions::make_prediction_summariser(c);
  ASSERT_NE(dynamic_cast<const PredictionSummarySnn*>(ok.get()), nullptr);
  EXPECT_EQ(ok->horizon(), 1);
  // More members than slots, another horizon, a model of another module: named with the key.
  const std::string many =
      error_of([&] { regions::make_prediction_summariser(load("backend: snn\nhorizon: 1\nmembers: 4\nmodel: s.nsm\n")); });
  EXPECT_NE(many.find(cfg + ": key 'model': model file"), std::string::npos) << many;
  EXPECT_NE(many.find("has 3 member slots, the config expects 4 members"), std::string::npos) << many;
  const std::string q =
      error_of([&] { regions::make_prediction_summariser(load("backend: snn\nmodel: s.nsm\n")); });
  EXPECT_NE(q.find("summarises q = 1 steps, the config's horizon is 3"), std::string::npos) << q;
  std::string other_yaml = tiny_yaml();
  other_yaml.replace(other_yaml.find("module: pfc_summary"), 19, "module: pfc_predict");
  snn::Network other(snn::parse_description(snn::yaml_to_json(other_yaml)));
  snn::save_model((dir.p / "other.nsm").string(), other, {});
  const std::string mod = error_of(
      [&] { regions::make_prediction_summariser(load("backend: snn\nhorizon: 1\nmodel: other.nsm\n")); });
  EXPECT_NE(mod.find(cfg + ": key 'model'"), std::string::npos) << mod;
  EXPECT_NE(mod.find("pfc_predict"), std::string::npos) << mod;
}

TEST(PredictionSummarySnn, TheCodingChecksNamesAndSlots) {
  EXPECT_EQ(PfcSummaryCoding::slots(tiny()), 3);
  EXPECT_EQ(PfcSummaryCoding::horizon(tiny()), 1);
  EXPECT_NO_THROW(PfcSummaryCoding::check(tiny(), "tiny"));
  std::string y = tiny_yaml();
  y.replace(y.find("m2_p1_x_plus"), 12, "m7_p1_x_plus");
  const std::string e = error_of(
      [&] { PfcSummaryCoding::check(snn::parse_description(snn::yaml_to_json(y)), "bad.yaml"); });
  EXPECT_NE(e.find("bad.yaml: input 'm7_p1_x_plus' names member 7"), std::string::npos) << e;
  // Inputs are relative to the plain mean of the members present; absent members are silent.
  const Eigen::Vector3d a(10, 0, 0), b(20, 0, 0);
  const auto v = PfcSummaryCoding::inputs(tiny(), {{a}, {}, {b}});
  const auto& in = tiny().input_coding;
  for (std::size_t i = 0; i < in.size(); ++i) {
    if (in[i].name == "present_m1") EXPECT_EQ(v[i], 0.0);
    if (in[i].name == "present_m2") EXPECT_EQ(v[i], 1.0);
    if (in[i].name == "m0_p1_x_minus") EXPECT_DOUBLE_EQ(v[i], 5.0);
    if (in[i].name == "m2_p1_x_plus") EXPECT_DOUBLE_EQ(v[i], 5.0);
    if (in[i].name == "m1_p1_x_minus") EXPECT_EQ(v[i], 0.0);
  }
}

TEST(PredictionSummarySnn, TheShippedPresetsAreSummaryNetworksOfThisBuild) {
  for (const auto& [name, slots] : {std::pair<std::string, int>{"compact", 3}, {"paper", 5}}) {
    const auto d = snn::load_description(snn::presets_dir() + "/pfc_summary_" + name + ".yaml");
    EXPECT_NO_THROW(PfcSummaryCoding::check(d, name));
    EXPECT_EQ(PfcSummaryCoding::slots(d), slots) << name;
    EXPECT_EQ(PfcSummaryCoding::horizon(d), 3) << name;
    EXPECT_EQ(d.preset, name);
  }
}
