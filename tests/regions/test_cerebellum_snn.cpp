// The cerebellum's snn backend (regions/cerebellum_snn.hpp) and its config: a tiny network trained
// here on the teacher beats predicting the mean torque; the comparison neuron silences the block
// above s_T and lets it act below; model, key and task errors name what is wrong.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <fstream>
#include <random>

#include <neuroservo/control/repulsion.hpp>
#include <neuroservo/io/config.hpp>
#include <neuroservo/regions/backends.hpp>
#include <neuroservo/regions/cerebellum_snn.hpp>
#include <neuroservo/snn/fit.hpp>
#include <neuroservo/snn/model_file.hpp>

using namespace neuroservo;
namespace fs = std::filesystem;
using regions::CerebellumCoding;

namespace {

/// A tiny cerebellum: Cartesian s and memory, r for the gate (T = 20, r on [0, 500] with 50
/// neurons: 40 spikes a step at r = 400, so the gate's constant weight is 0.5 / 40).
const char* kTiny = R"(
name: cerebellum_tiny
module: cerebellum
preset: custom
T: 20
seed: 3
input:
  size: 110
  coding:
    - {name: s_r, lo: 0, hi: 500, neurons: 50}
    - {name: s_x, lo: -500, hi: 500, neurons: 10}
    - {name: s_y, lo: -500, hi: 500, neurons: 10}
    - {name: s_z, lo: -500, hi: 500, neurons: 10}
    - {name: s_prev_x, lo: -500, hi: 500, neurons: 10}
    - {name: s_prev_y, lo: -500, hi: 500, neurons: 10}
    - {name: s_prev_z, lo: -500, hi: 500, neurons: 10}
layers:
  - {name: gate, type: gate, size: 1, k_r: 0.0, bias: false, from: [{layer: input, slice: [0, 50], constant: 0.0125, trainable: false}], inhibits: [h, dcn], strength: 10.0}
  - {name: h, type: dense, size: 64, from: input}
  - {name: dcn, type: dense, size: 48, from: h}
output:
  layer: dcn
  coding:
    - {name: tau_x_plus, lo: 0, hi: 1500, neurons: 4}
    - {name: tau_x_minus, lo: 0, hi: 1500, neurons: 4}
    - {name: tau_y_plus, lo: 0, hi: 1500, neurons: 4}
    - {name: tau_y_minus, lo: 0, hi: 1500, neurons: 4}
    - {name: tau_z_plus, lo: 0, hi: 1500, neurons: 4}
    - {name: tau_z_minus, lo: 0, hi: 1500, neurons: 4}
    - {name: s_tilde_x_plus, lo: 0, hi: 500, neurons: 4}
    - {name: s_tilde_x_minus, lo: 0, hi: 500, neurons: 4}
    - {name: s_tilde_y_plus, lo: 0, hi: 500, neurons: 4}
    - {name: s_tilde_y_minus, lo: 0, hi: 500, neurons: 4}
    - {name: s_tilde_z_plus, lo: 0, hi: 500, neurons: 4}
    - {name: s_tilde_z_minus, lo: 0, hi: 500, neurons: 4}
)";

snn::NetworkDesc tiny() { return snn::parse_description(snn::yaml_to_json(kTiny)); }

struct Sample {
  Eigen::Vector3d s, s_prev, tau_tilde;
};

/// Intruding states inside s_T = 400 µm, half of them entering the region (memory s_T d_s, the
/// teacher's entry rule) and half with a memory a little behind, and the teacher's τ̃.
std::vector<Sample> teacher_samples(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Sample> out;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d d = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    const Eigen::Vector3d s = (30.0 + 340.0 * u(rng)) * d;
    const bool entering = i % 2 == 0;
    const Eigen::Vector3d s_prev =
        entering ? Eigen::Vector3d(400.0 * d) : Eigen::Vector3d(s + 20.0 * Eigen::Vector3d(g(rng), g(rng), g(rng)));
    control::RepulsionController c;  // default gains; s_T = 400
    if (!entering) {
      control::RepulsionState st;
      st.s_tilde_prev = s_prev;
      st.d_prev = s_prev.normalized();
      st.has_direction = true;
      st.inside = true;
      c.set_state(st);
    }
    c.step(s);
    out.push_back({s, s_prev, c.last_tau_tilde()});
  }
  return out;
}

snn::Dataset to_dataset(const snn::Network& net, const std::vector<Sample>& v) {
  snn::Dataset d;
  for (const Sample& x : v) {
    d.inputs.push_back(net.encode_input(CerebellumCoding::inputs(net.description(), x.s, 400.0, x.s_prev)));
    const auto t = CerebellumCoding::targets(x.tau_tilde, x.s);
    snn::Vector tv(long(t.size()));
    for (size_t j = 0; j < t.size(); ++j) tv[long(j)] = snn::Scalar(t[j]);
    d.targets.push_back(tv);
  }
  return d;
}

struct Dir {
  fs::path p = fs::temp_directory_path() /
               ("ns_cbsnn_" + std::to_string(::getpid()) + "_" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name());
  Dir() { fs::create_directories(p); }
  ~Dir() { fs::remove_all(p); }
};

/// A model file of the tiny network (trained for `epochs`), gate trained for s_T = 400 µm.
std::string save_tiny(const fs::path& dir, int epochs, snn::Network* trained = nullptr) {
  snn::Network net(tiny());
  if (epochs > 0) {
    const auto train = to_dataset(net, teacher_samples(800, 1));
    const auto val = to_dataset(net, teacher_samples(100, 2));
    snn::TrainOptions o;
    o.epochs = epochs;
    o.batch_size = 16;
    o.learning_rate = 3e-3;
    snn::FitOptions f;
    f.patience = 0;
    snn::fit(net, train, val, o, f);
  }
  snn::Provenance p;
  p.metrics["s_T_um"] = 400.0;
  const std::string path = (dir / "cerebellum.nsm").string();
  snn::save_model(path, net, p);
  if (trained) *trained = net;
  return path;
}

}  // namespace

TEST(CerebellumSnn, ATinyNetworkTrainedOnTheTeacherBeatsPredictingTheMean) {
  Dir dir;
  const std::string path = save_tiny(dir.p, 12);
  regions::CerebellumSnn snn(path);
  const auto test = teacher_samples(200, 3);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& x : teacher_samples(800, 1)) mean += x.tau_tilde / 800.0;
  double se = 0, se_mean = 0;
  for (size_t i = 0; i < test.size(); ++i) {
    // One step from a memory state: the backend enters with s_T d_s, so compare the first
    // step's answer with the teacher entering the same way.
    snn.reset();
    control::RepulsionController teacher;
    teacher.step(test[i].s);
    const Eigen::Vector3d want = teacher.last_tau_tilde();
    const regions::CerebellumOut o = snn.step(0, test[i].s, true);
    ASSERT_TRUE(o.active);
    se += (o.tau_tilde - want).squaredNorm();
    se_mean += (mean - want).squaredNorm();
  }
  const double rms = std::sqrt(se / 200.0), rms_mean = std::sqrt(se_mean / 200.0);
  std::printf("[cerebellum] tiny snn: torque rms error %.1f um/s (predicting the mean: %.1f)\n", rms,
              rms_mean);
  EXPECT_LT(rms, 0.5 * rms_mean);  // stated factor: half the trivial predictor's error (measured 0.28)
}

TEST(CerebellumSnn, TheGateSilencesTheBlockAboveSTAndLetsItActBelow) {
  Dir dir;
  const std::string path = save_tiny(dir.p, 0);
  regions::CerebellumSnn snn(path);
  const Eigen::Vector3d d = Eigen::Vector3d(1, 2, -2).normalized();
  for (double r : {410.0, 600.0, 2000.0}) {
    const regions::CerebellumOut o = snn.step(std::uint64_t(r), r * d, true);
    EXPECT_FALSE(o.active) << r;
    EXPECT_TRUE(o.tau.isZero()) << r;
    EXPECT_TRUE(o.tau_tilde.isZero()) << r;
    for (const auto& l : snn.last_stats())
      if (l.name == "h" || l.name == "dcn") EXPECT_EQ(l.spikes, 0) << l.name << " at r = " << r;
  }
  for (double r : {50.0, 200.0, 390.0}) {
    snn.step(std::uint64_t(r), r * d, true);
    EXPECT_TRUE(snn.step(std::uint64_t(r) + 1000, r * d, true).active) << r;
    long h = 0;
    for (const auto& l : snn.last_stats())
      if (l.name == "gate") EXPECT_EQ(l.spikes, 0) << r;
      else if (l.name == "h") h = l.spikes;
    EXPECT_GT(h, 0) << r;
  }
  // No valid distance: zero and inactive, whatever s says.
  EXPECT_FALSE(snn.step(5000, 100 * d, false).active);
}

TEST(CerebellumSnn, ARepublishedStepIsAnsweredTheSameWay) {
  Dir dir;
  regions::CerebellumSnn snn(save_tiny(dir.p, 0));
  const Eigen::Vector3d d = Eigen::Vector3d(0, 1, 0);
  snn.step(0, 300 * d, true);
  const auto a = snn.step(1, 250 * d, true);
  const auto b = snn.step(1, 250 * d, true);  // step 1 again: same memory, same answer
  EXPECT_TRUE(a.tau_tilde.isApprox(b.tau_tilde)) << a.tau_tilde.transpose() << " vs "
                                                 << b.tau_tilde.transpose();
}

TEST(CerebellumSnn, ConfigKeysAndModelErrorsNameTheFileAndKey) {
  Dir dir;
  const std::string model = save_tiny(dir.p, 0);
  const std::string cfg = (dir.p / "cerebellum.yaml").string();
  auto error_of = [](const std::function<void()>& f) -> std::string {
    try {
      f();
    } catch (const std::exception& e) {
      return e.what();
    }
    return "(no error)";
  };
  auto load = [&](const std::string& text) {
    auto r = io::ConfigReader::from_string(text, cfg);
    return regions::load_cerebellum_config(r);
  };
  EXPECT_NE(error_of([&] { load("backend: snn\n"); })
                .find(cfg + ": key 'model' is required with backend: snn"),
            std::string::npos);
  EXPECT_NE(error_of([&] { load("model: cerebellum.nsm\n"); })
                .find("key 'model' is used only with backend: snn"),
            std::string::npos);
  // A relative model path is taken from the config file's folder.
  const auto c = load("backend: snn\nmodel: cerebellum.nsm\n");
  EXPECT_EQ(fs::path(c.model.path), fs::path(model));
  const auto cb = regions::make_cerebellum(c);
  EXPECT_NE(dynamic_cast<const regions::CerebellumSnn*>(cb.get()), nullptr);
  // Not a model file: the error names the config key and the model file.
  std::ofstream(dir.p / "bad.nsm") << "not a model";
  const std::string bad = error_of([&] { regions::make_cerebellum(load("backend: snn\nmodel: bad.nsm\n")); });
  EXPECT_NE(bad.find(cfg + ": key 'model': model file"), std::string::npos) << bad;
  EXPECT_NE(bad.find("bad.nsm"), std::string::npos) << bad;
  // A task whose s_T the gate was not trained for is refused.
  task::TaskParams t;
  t.s_T = 300.0;
  const std::string st = error_of([&] { regions::make_cerebellum(c, t); });
  EXPECT_NE(st.find("trained for s_T = 400"), std::string::npos) << st;
}

TEST(CerebellumSnn, AModelOfAnotherLayoutIsRefused) {
  Dir dir;
  // A cerebellum description whose outputs are not the push-pull layout.
  std::string y = kTiny;
  const std::string from = "tau_x_plus", to = "tau_x";
  y.replace(y.find(from), from.size(), to);
  snn::Network net(snn::parse_description(snn::yaml_to_json(y)));
  snn::Provenance p;
  p.metrics["s_T_um"] = 400.0;
  const std::string path = (dir.p / "other.nsm").string();
  snn::save_model(path, net, p);
  try {
    regions::CerebellumSnn snn(path);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("output coding"), std::string::npos) << e.what();
  }
}

// An overlap estimate (r = 0: VH's silhouettes gave intersecting cylinders) has no direction.
// The shipped network is given the last known d_s for s's angles (eq. 15's rule for the
// teacher), so it answers as it does to a near contact along d_s. Before, s = 0 read as +z, and
// for a pair along −z that pushed the objects into each other (docs/snn.md, "The overlap rule").
TEST(CerebellumSnn, AnOverlapEstimateIsPushedApartAlongTheLastKnownDirection) {
  const std::string model = std::string(NEUROSERVO_SOURCE_DIR) + "/models/cerebellum_compact.nsm";
  auto cosine = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return a.dot(b) / (a.norm() * b.norm());
  };
  for (const Eigen::Vector3d& d :
       {Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(-1, 1, -1).normalized(),
        Eigen::Vector3d(0, -1, 0.2).normalized()}) {
    regions::CerebellumSnn overlap(model), near(model);
    overlap.step(0, 300 * d, true);  // inside s_T along d
    near.step(0, 300 * d, true);
    const regions::CerebellumOut o = overlap.step(1, Eigen::Vector3d::Zero(), true);
    const regions::CerebellumOut n = near.step(1, 20 * d, true);
    ASSERT_TRUE(o.active) << d.transpose();
    ASSERT_TRUE(n.active) << d.transpose();
    EXPECT_GT(cosine(o.tau_tilde, n.tau_tilde), 0.8)
        << "d = " << d.transpose() << ": overlap tau " << o.tau_tilde.transpose()
        << ", near contact tau " << n.tau_tilde.transpose();
  }
  // Seen outside s_T first (the direction is kept there too), then an overlap at once.
  const Eigen::Vector3d d(0, 0, -1);
  regions::CerebellumSnn overlap(model), near(model);
  overlap.step(0, 900 * d, true);
  near.step(0, 900 * d, true);
  const regions::CerebellumOut o = overlap.step(1, Eigen::Vector3d::Zero(), true);
  const regions::CerebellumOut n = near.step(1, 20 * d, true);
  ASSERT_TRUE(o.active);
  EXPECT_GT(cosine(o.tau_tilde, n.tau_tilde), 0.8)
      << "overlap tau " << o.tau_tilde.transpose() << ", near contact " << n.tau_tilde.transpose();
}
