// VH's snn backend (regions/high_visual_cortex_snn.hpp) and its config: a tiny network trained
// here on certified distances beats predicting the training mean; a re-published step answers the
// same; models of another module, layout or calibration are refused naming what is wrong.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>

#include <neuroservo/geometry/distance.hpp>
#include <neuroservo/io/config.hpp>
#include <neuroservo/regions/backends.hpp>
#include <neuroservo/regions/high_visual_cortex_snn.hpp>
#include <neuroservo/snn/fit.hpp>
#include <neuroservo/snn/model_file.hpp>

using namespace neuroservo;
namespace fs = std::filesystem;
using regions::VhCoding;

namespace {

/// A tiny VH on the calibrated inputs (T = 10); r on [0, 4000] µm.
const char* kTiny = R"(
name: vh_tiny
module: vh
preset: custom
T: 10
seed: 2
input:
  size: 180
  coding:
    - {name: p_x, lo: -4000, hi: 4000, neurons: 30}
    - {name: p_y, lo: -4000, hi: 4000, neurons: 30}
    - {name: p_z, lo: -4000, hi: 4000, neurons: 30}
    - {name: p_r, lo: 0, hi: 6000, neurons: 30}
    - {name: da_x, lo: -1, hi: 1, neurons: 10}
    - {name: da_y, lo: -1, hi: 1, neurons: 10}
    - {name: da_z, lo: -1, hi: 1, neurons: 10}
    - {name: db_x, lo: -1, hi: 1, neurons: 10}
    - {name: db_y, lo: -1, hi: 1, neurons: 10}
    - {name: db_z, lo: -1, hi: 1, neurons: 10}
layers:
  - {name: h, type: dense, size: 96, from: input}
  - {name: out, type: dense, size: 60, from: h}
output:
  layer: out
  coding:
    - {name: r, lo: 0, hi: 4000, neurons: 40}
    - {name: theta, lo: -3.141592653589793, hi: 3.141592653589793, neurons: 10}
    - {name: phi, lo: 0, hi: 3.141592653589793, neurons: 10}
)";

snn::NetworkDesc tiny() { return snn::parse_description(snn::yaml_to_json(kTiny)); }

/// Two orthographic horizontal cameras at 0.05 px/µm (camera 1 sees x, −z; camera 2 y, −z), as
/// the simulated rig's at downscale 4.
regions::Calibration calibration() {
  regions::Calibration c;
  const double k = 0.05;
  c.J_u << k, 0, 0, 0, 0, -k, 0, k, 0, 0, 0, -k;
  c.radius_um = {492.5, 492.5};
  c.length_um = {6000.0, 6000.0};
  return c;
}

struct Sample {
  task::StateX x;
  Eigen::Vector3d sph;
};

/// Random pairs of cylinders (a's axis near −x, b's near +x, tilted), their image features
/// through `cal` and the certified distance: what `neuroservo dataset --module vh` holds.
std::vector<Sample> samples(int n, unsigned seed, const regions::Calibration& cal) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Sample> out;
  const Eigen::Vector4d c0(300, 250, 300, 250);
  while (int(out.size()) < n) {
    geometry::Cylinder a, b;
    a.p = Eigen::Vector3d(-800 + 600 * u(rng), 1200 * u(rng), 800 * u(rng));
    b.p = Eigen::Vector3d(800 + 600 * u(rng), 1200 * u(rng), 800 * u(rng));
    a.d = Eigen::Vector3d(-1, 0.4 * g(rng), 0.2 + 0.3 * g(rng)).normalized();
    b.d = Eigen::Vector3d(1, 0.4 * g(rng), 0.2 + 0.3 * g(rng)).normalized();
    a.radius = cal.radius_um[0];
    b.radius = cal.radius_um[1];
    a.length = cal.length_um[0];
    b.length = cal.length_um[1];
    Sample s;
    s.x.segment<4>(0) = cal.J_u * a.p + c0;
    s.x.segment<4>(4) = cal.J_u * b.p + c0;
    for (int o = 0; o < 2; ++o)
      for (int i = 0; i < 2; ++i) {
        const Eigen::Vector4d img = cal.J_u * (o == 0 ? a.d : b.d);
        s.x(8 + 2 * o + i) = std::atan2(img(2 * i + 1), img(2 * i));
      }
    const geometry::DistanceResult r = geometry::shortest_distance(a, b);
    s.sph = Eigen::Vector3d(r.sph.r, r.sph.theta, r.sph.phi);
    out.push_back(s);
  }
  return out;
}

snn::Dataset to_dataset(const snn::Network& net, const std::vector<Sample>& v,
                        const regions::Calibration& cal) {
  snn::Dataset d;
  for (const Sample& s : v) {
    d.inputs.push_back(net.encode_input(VhCoding::inputs(net.description(), cal, s.x)));
    const auto t = VhCoding::targets(s.sph);
    d.targets.push_back(snn::Vector(Eigen::Vector3d(t[0], t[1], t[2]).cast<snn::Scalar>()));
  }
  return d;
}

struct Dir {
  fs::path p = fs::temp_directory_path() /
               ("ns_vhsnn_" + std::to_string(::getpid()) + "_" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name());
  Dir() { fs::create_directories(p); }
  ~Dir() { fs::remove_all(p); }
};

/// A model file of the tiny network trained for `epochs`, recording `cal` (as train vh does).
std::string save_tiny(const fs::path& dir, int epochs, const regions::Calibration& cal,
                      const std::string& text = kTiny) {
  snn::Network net(snn::parse_description(snn::yaml_to_json(text)));
  if (epochs > 0) {
    const auto train = to_dataset(net, samples(1500, 1, cal), cal);
    const auto val = to_dataset(net, samples(150, 2, cal), cal);
    snn::TrainOptions o;
    o.epochs = epochs;
    o.batch_size = 16;
    o.learning_rate = 3e-3;
    snn::FitOptions f;
    f.patience = 0;
    snn::fit(net, train, val, o, f);
  }
  snn::Provenance p;
  p.metrics["calibration"] = VhCoding::calibration_facts(cal);
  const std::string path = (dir / "vh.nsm").string();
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

TEST(VhSnn, ATinyNetworkTrainedOnCertifiedDistancesBeatsPredictingTheMean) {
  Dir dir;
  const regions::Calibration cal = calibration();
  regions::HighVisualCortexSnn snn(save_tiny(dir.p, 8, cal), cal);
  double mean = 0;
  for (const Sample& s : samples(1500, 1, cal)) mean += s.sph(0) / 1500.0;
  const auto test = samples(300, 3, cal);
  double se = 0, se_mean = 0;
  for (size_t i = 0; i < test.size(); ++i) {
    const regions::DistanceEstimate d = snn.step(i, test[i].x);
    ASSERT_TRUE(d.valid) << d.reason;
    EXPECT_NEAR(d.s.norm(), d.sph.r, 1e-6);
    se += std::pow(d.sph.r - test[i].sph(0), 2);
    se_mean += std::pow(mean - test[i].sph(0), 2);
  }
  const double rms = std::sqrt(se / 300.0), rms_mean = std::sqrt(se_mean / 300.0);
  std::printf("[vh] tiny snn: r rms error %.1f um (predicting the mean: %.1f)\n", rms, rms_mean);
  EXPECT_LT(rms, 0.5 * rms_mean);  // stated factor: half the trivial predictor's error
}

TEST(VhSnn, ARepublishedStepAnswersTheSameAndMissingFeaturesAreInvalid) {
  Dir dir;
  const regions::Calibration cal = calibration();
  regions::HighVisualCortexSnn snn(save_tiny(dir.p, 0, cal), cal);
  const auto s = samples(2, 4, cal);
  const auto a = snn.step(1, s[0].x);
  snn.step(2, s[1].x);
  const auto b = snn.step(1, s[0].x);
  ASSERT_TRUE(a.valid && b.valid);
  EXPECT_EQ(a.sph.r, b.sph.r);
  EXPECT_EQ(a.sph.theta, b.sph.theta);
  task::StateX x = s[0].x;
  x(3) = std::nan("");
  const auto c = snn.step(3, x);
  EXPECT_FALSE(c.valid);
  EXPECT_EQ(c.reason, "state has missing features");  // the teacher's reason
}

TEST(VhSnn, ConfigKeysAndModelErrorsNameTheFileAndWhatIsWrong) {
  Dir dir;
  const regions::Calibration cal = calibration();
  const std::string model = save_tiny(dir.p, 0, cal);
  const std::string cfg = (dir.p / "vh.yaml").string();
  auto load = [&](const std::string& text) {
    auto r = io::ConfigReader::from_string(text, cfg);
    auto c = regions::load_high_visual_cortex_config(r);
    c.calibration = cal;  // as if read from the config's calibration file
    return c;
  };
  EXPECT_NE(error_of([&] { load("backend: snn\n"); })
                .find(cfg + ": key 'model' is required with backend: snn"),
            std::string::npos);
  EXPECT_NE(error_of([&] { load("model: vh.nsm\n"); }).find("key 'model' is used only with backend: snn"),
            std::string::npos);
  EXPECT_NE(error_of([&] { load("backend: snn\nmodel: vh.nsm\ndirection: eq10\n"); })
                .find("key 'direction' is used only by the teacher"),
            std::string::npos);
  const auto c = load("backend: snn\nmodel: vh.nsm\n");
  EXPECT_EQ(fs::path(c.model.path), fs::path(model));
  EXPECT_NE(dynamic_cast<const regions::HighVisualCortexSnn*>(regions::make_high_visual_cortex(c).get()),
            nullptr);

  // Another calibration: radius, then J_u (a 5 % larger magnification).
  auto other = c;
  other.calibration.radius_um[1] = 300.0;
  std::string e = error_of([&] { regions::make_high_visual_cortex(other); });
  EXPECT_NE(e.find(cfg + ": key 'model': model file"), std::string::npos) << e;
  EXPECT_NE(e.find("radius_um[b] = 492.5, the calibration has 300"), std::string::npos) << e;
  other = c;
  other.calibration.J_u *= 1.05;
  e = error_of([&] { regions::make_high_visual_cortex(other); });
  EXPECT_NE(e.find("another camera calibration: J_u differs by 5 %"), std::string::npos) << e;
  // Within the tolerance (a calibrate run is 0.07 % off the exact model): accepted.
  other = c;
  other.calibration.J_u *= 1.001;
  EXPECT_EQ(error_of([&] { regions::make_high_visual_cortex(other); }), "(no error)");

  // A model of another module.
  std::string cb = kTiny;
  cb.replace(cb.find("module: vh"), 10, "module: cerebellum");
  snn::Network net(snn::parse_description(snn::yaml_to_json(cb)));
  snn::save_model((dir.p / "cb.nsm").string(), net, {});
  e = error_of([&] { regions::make_high_visual_cortex(load("backend: snn\nmodel: cb.nsm\n")); });
  EXPECT_NE(e.find("cb.nsm"), std::string::npos) << e;
  EXPECT_NE(e.find("cerebellum"), std::string::npos) << e;
  // Another output layout.
  std::string lay = kTiny;
  lay.replace(lay.find("{name: theta"), 12, "{name: theta_x");
  save_tiny(dir.p / "..", 0, cal, lay);  // writes DIR/../vh.nsm
  fs::rename(dir.p / ".." / "vh.nsm", dir.p / "layout.nsm");
  e = error_of([&] { regions::make_high_visual_cortex(load("backend: snn\nmodel: layout.nsm\n")); });
  EXPECT_NE(e.find("output coding is [r, theta_x, phi], expected [r, theta, phi]"), std::string::npos)
      << e;
  // A model without the calibration record.
  snn::Network plain(tiny());
  snn::save_model((dir.p / "nocal.nsm").string(), plain, {});
  e = error_of([&] { regions::make_high_visual_cortex(load("backend: snn\nmodel: nocal.nsm\n")); });
  EXPECT_NE(e.find("provenance has no calibration"), std::string::npos) << e;
}

// The calibrated stage's inputs in the cylinders' own frames: for two long cylinders side by
// side, antiparallel, the offset between their axes is pa_perp and pb_perp directly.
TEST(VhSnn, OwnFrameInputsGiveTheOffsetOfAntiparallelCylindersSideBySide) {
  const regions::Calibration cal = calibration();
  // a's end face at the origin pointing +x (tilted 0.1 rad up), b's at (5000, 300, 1200)
  // pointing back along a: p_s = (5000, 300, 1200).
  const Eigen::Vector3d da = Eigen::Vector3d(1, 0, 0.1).normalized(), db = -da;
  const Eigen::Vector3d p(5000, 300, 1200);
  task::StateX x;
  const Eigen::Vector4d c0(300, 250, 300, 250);
  x.segment<4>(0) = c0;
  x.segment<4>(4) = cal.J_u * p + c0;
  for (int o = 0; o < 2; ++o)
    for (int i = 0; i < 2; ++i) {
      const Eigen::Vector4d img = cal.J_u * (o == 0 ? da : db);
      x(8 + 2 * o + i) = std::atan2(img(2 * i + 1), img(2 * i));
    }
  std::string frames = kTiny;
  frames.replace(frames.find("    - {name: db_z"), 0,
                 "    - {name: pa_along, lo: -8000, hi: 8000, neurons: 10}\n"
                 "    - {name: pa_perp, lo: 0, hi: 4000, neurons: 10}\n"
                 "    - {name: pb_along, lo: -8000, hi: 8000, neurons: 10}\n"
                 "    - {name: pb_perp, lo: 0, hi: 4000, neurons: 10}\n"
                 "    - {name: d_dot, lo: -1, hi: 1, neurons: 10}\n");
  frames.replace(frames.find("size: 180"), 9, "size: 230");
  const snn::NetworkDesc d = snn::parse_description(snn::yaml_to_json(frames));
  VhCoding::check(d, "frames");
  ASSERT_TRUE(VhCoding::calibrated(d));
  const std::vector<double> in = VhCoding::inputs(d, cal, x);
  auto at = [&](const std::string& n) -> double {
    for (std::size_t i = 0; i < d.input_coding.size(); ++i)
      if (d.input_coding[i].name == n) return in[i];
    return NAN;
  };
  EXPECT_NEAR(at("pa_along"), p.dot(da), 1e-6);
  EXPECT_NEAR(at("pa_perp"), (p - p.dot(da) * da).norm(), 1e-6);
  EXPECT_NEAR(at("pb_along"), p.dot(da), 1e-6);  // a's end face seen from b: −p along −d_a
  EXPECT_NEAR(at("pb_perp"), at("pa_perp"), 1e-6);
  EXPECT_NEAR(at("d_dot"), -1.0, 1e-12);
  EXPECT_LT(at("pa_perp"), 0.2 * p.norm());  // the axes' offset (758 um), not |p_s| (5 146 um)
}

TEST(VhSnn, CartesianPushPullOutputsDecodeToTheSameSphericalDistance) {
  std::string cart = kTiny;
  const std::string from = cart.substr(cart.find("    - {name: r,"));
  cart.replace(cart.find(from), from.size(),
               "    - {name: s_x_plus, lo: 0, hi: 4000, neurons: 10}\n"
               "    - {name: s_x_minus, lo: 0, hi: 4000, neurons: 10}\n"
               "    - {name: s_y_plus, lo: 0, hi: 4000, neurons: 10}\n"
               "    - {name: s_y_minus, lo: 0, hi: 4000, neurons: 10}\n"
               "    - {name: s_z_plus, lo: 0, hi: 4000, neurons: 10}\n"
               "    - {name: s_z_minus, lo: 0, hi: 4000, neurons: 10}\n");
  const snn::NetworkDesc d = snn::parse_description(snn::yaml_to_json(cart));
  VhCoding::check(d, "cartesian");
  ASSERT_TRUE(VhCoding::cartesian_outputs(d));
  const Eigen::Vector3d s(-300, 1200, -50);
  const auto t = VhCoding::targets(d, s, Eigen::Vector3d::Zero());
  ASSERT_EQ(t.size(), 6u);
  EXPECT_EQ(t[0], 0.0);  // x < 0: only the minus population fires
  EXPECT_EQ(t[1], 300.0);
  const Eigen::Vector3d sph = VhCoding::spherical(d, t);
  EXPECT_NEAR(sph(0), s.norm(), 1e-9);
  EXPECT_NEAR(sph(1), std::atan2(1200.0, -300.0), 1e-12);
  // A silent network is contact: r = 0.
  EXPECT_EQ(VhCoding::spherical(d, std::vector<double>(6, 0.0))(0), 0.0);
  // A push-pull output must start at 0.
  std::string bad = cart;
  bad.replace(bad.find("{name: s_y_plus, lo: 0"), 22, "{name: s_y_plus, lo: -1");
  EXPECT_NE(error_of([&] { VhCoding::check(snn::parse_description(snn::yaml_to_json(bad)), "bad"); })
                .find("push-pull output 's_y_plus' must be coded from 0"),
            std::string::npos);
}
