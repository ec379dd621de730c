// PFC planning's snn backend (regions/planning_snn.hpp): each tiny subnetwork, trained here on
// the teacher's equations, beats predicting the mean; the intrusion gate silences its block when
// min r̄ > s_T and lets it act below; the planner built from a config answers within τ_max and
// refuses models, tasks and parameters it cannot serve.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <random>

#include <neuroservo/control/gains.hpp>
#include <neuroservo/control/drive.hpp>
#include <neuroservo/control/predictive.hpp>
#include <neuroservo/control/saturation.hpp>
#include <neuroservo/evaluation/exact_calibration.hpp>
#include <neuroservo/io/config.hpp>
#include <neuroservo/regions/backends.hpp>
#include <neuroservo/regions/planning.hpp>
#include <neuroservo/regions/planning_snn.hpp>
#include <neuroservo/sim/rig.hpp>
#include <neuroservo/snn/fit.hpp>
#include <neuroservo/snn/model_file.hpp>

using namespace neuroservo;
namespace fs = std::filesystem;
using regions::PfcPlanCoding;
using Sub = PfcPlanCoding::Subnet;

namespace {

constexpr double kTauMax = 2000.0, kST = 400.0;

std::string pp(const std::string& n, double hi, int k) {
  return "    - {name: " + n + "_plus, lo: 0, hi: " + std::to_string(hi) + ", neurons: " +
         std::to_string(k) + "}\n    - {name: " + n + "_minus, lo: 0, hi: " + std::to_string(hi) +
         ", neurons: " + std::to_string(k) + "}\n";
}

/// Tiny descriptions (T = 10). Attraction: the image errors only (push-pull [0, 30] px) and the
/// angle errors; intrusion: r_min (gate), r_j, d_j, σ_j; saturation: push-pull τ parts.
std::string tiny_yaml(Sub s) {
  std::string in, out, layers;
  int n_in = 0, n_out = 0;
  auto add_in = [&](const std::string& c, int neurons) { in += c; n_in += neurons; };
  if (s == Sub::attraction) {
    for (int i = 0; i < 8; ++i) add_in(pp("e" + std::to_string(i), 30, 6), 12);
    for (int i = 8; i < 12; ++i) add_in(pp("e" + std::to_string(i), 0.3, 4), 8);
    for (int i = 0; i < 6; ++i) out += pp("tau_p1_" + std::to_string(i), 2000, 6);
    for (int i = 6; i < 10; ++i) out += pp("tau_p1_" + std::to_string(i), 15, 2);
    n_out = 6 * 12 + 4 * 4;
  } else if (s == Sub::intrusion) {
    // r_min on [0, 500] with 50 neurons: 40 spikes a step at 400 µm, so the gate's weight is
    // 0.5 / 40.
    add_in("    - {name: r_min, lo: 0, hi: 500, neurons: 50}\n", 50);
    for (int j = 1; j <= 3; ++j) {
      add_in("    - {name: r" + std::to_string(j) + ", lo: 250, hi: 450, neurons: 10}\n", 10);
      for (char a : {'x', 'y', 'z'})
        add_in("    - {name: d" + std::to_string(j) + "_" + a + ", lo: -1, hi: 1, neurons: 6}\n", 6);
      add_in("    - {name: sigma" + std::to_string(j) + ", lo: 0, hi: 50, neurons: 4}\n", 4);
    }
    for (char a : {'x', 'y', 'z'}) out += pp(std::string("tau_p2_") + a, 1415, 6);
    n_out = 36;
    layers = "  - {name: gate, type: gate, size: 1, k_r: 0.0, bias: false, from: [{layer: input, "
             "slice: [0, 50], constant: 0.0125, trainable: false}], inhibits: [h, out], "
             "strength: 10.0}\n";
  } else {
    for (int i = 0; i < 6; ++i) add_in(pp("tau_p1_" + std::to_string(i), 2000, 6), 12);
    for (char a : {'x', 'y', 'z'}) add_in(pp(std::string("tau_p2_") + a, 1415, 6), 12);
    for (int i = 0; i < 6; ++i) out += pp("tau_p_" + std::to_string(i), 2000, 6);
    for (int i = 6; i < 10; ++i) out += pp("tau_p_" + std::to_string(i), 15, 2);
    n_out = 6 * 12 + 4 * 4;
  }
  layers += "  - {name: h, type: dense, size: 64, from: input}\n"
            "  - {name: out, type: dense, size: " + std::to_string(n_out) + ", from: h}\n";
  return "name: pfc_plan_tiny\nmodule: pfc_plan\npreset: custom\nT: 10\nseed: 2\ninput:\n  size: " +
         std::to_string(n_in) + "\n  coding:\n" + in + "layers:\n" + layers +
         "output:\n  layer: out\n  coding:\n" + out;
}

snn::NetworkDesc tiny(Sub s) { return snn::parse_description(snn::yaml_to_json(tiny_yaml(s))); }

const regions::Calibration& calibration() {
  static const regions::Calibration c = [] {
    sim::RigConfig cfg;
    for (auto& cam : cfg.cameras) cam.downscale = 4.0;
    return evaluation::exact_calibration(sim::Rig(cfg), "test");
  }();
  return c;
}

control::ControlGains gains() {
  return control::load_gains(std::string(NEUROSERVO_SOURCE_DIR) + "/config/control/gains.yaml");
}

struct Sample {
  std::vector<double> in;
  Eigen::VectorXd target;
};

/// The teacher's samples of subnet s in `d`'s coding: attraction near the goal (image errors
/// within ±25 px, where eq. 16 leaves the bound), intrusion summaries around s_T (eq. 17 with
/// the shipped K_ar and σ₀), saturation of random bounded parts (eq. 19, priority).
std::vector<Sample> samples(Sub s, const snn::NetworkDesc& d, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> g(0, 1);
  std::vector<Sample> out;
  const control::ControlGains cg = gains();
  regions::PlanningTeacher::Params tp;
  tp.gains = cg;
  tp.stall_steps = 0;
  tp.boundary_attraction = "full";
  regions::PlanningTeacher teacher(calibration(), tp);
  sim::RigConfig cfg;
  for (auto& cam : cfg.cameras) cam.downscale = 4.0;
  const task::StateX x0 = sim::Rig(cfg).state_x();
  const control::PredictiveRepulsion rep(cg.predictive_params({kST, kTauMax}, Eigen::Matrix3d::Identity()));
  for (int i = 0; i < n; ++i) {
    Sample smp;
    if (s == Sub::attraction) {
      task::StateX x_d = x0;
      for (int j = 0; j < 8; ++j) x_d[j] += 25.0 * u(rng);
      for (int j = 8; j < 12; ++j) x_d[j] += 0.2 * u(rng);
      teacher.reset();
      smp.target = PfcPlanCoding::bounded(teacher.step(0, x0, x_d, std::nullopt).tau_p1, kTauMax);
      smp.in = PfcPlanCoding::attraction_inputs(d, x0, x0, x_d);
    } else if (s == Sub::intrusion) {
      regions::SummaryOut su;
      su.members = 3;
      su.horizon = 3;
      const Eigen::Vector3d dir = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
      const double r1 = 330.0 + 100.0 * (u(rng) + 1) / 2, dr = 10.0 * u(rng);
      std::vector<control::PredictedDistance> preds;
      for (int j = 0; j < 3; ++j) {
        su.mean.push_back((r1 + j * dr) * dir);
        su.sigma.push_back(10.0 * (u(rng) + 1));
        preds.push_back(control::PredictedDistance::from_vector(su.mean.back(), su.sigma.back()));
      }
      smp.target = PfcPlanCoding::bounded_tilde(rep.tau_tilde(preds), kTauMax);
      smp.in = PfcPlanCoding::intrusion_inputs(d, su, kST);
    } else {
      Eigen::VectorXd p1 = Eigen::VectorXd::Zero(10);
      for (int j = 0; j < 6; ++j) p1[j] = g(rng);
      p1 *= (i % 3 == 0 ? 800.0 : 2000.0) / p1.norm();
      Eigen::Vector3d t = Eigen::Vector3d::Zero();
      if (i % 2 == 0) t = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized() * 900.0 * (u(rng) + 1) / 2;
      const Eigen::VectorXd rep_drive = control::repulsion_drive(t);
      const double left = std::max(0.0, kTauMax - rep_drive.norm());
      smp.target = rep_drive + control::saturate_norm(p1, left);
      smp.in = PfcPlanCoding::saturation_inputs(d, p1, t);
    }
    out.push_back(std::move(smp));
  }
  return out;
}

snn::Dataset to_dataset(const snn::Network& net, const std::vector<Sample>& v) {
  snn::Dataset d;
  const auto slots = PfcPlanCoding::output_slots(net.description());
  for (const Sample& x : v) {
    d.inputs.push_back(net.encode_input(x.in));
    const auto t = PfcPlanCoding::targets(slots, x.target);
    snn::Vector tv(long(t.size()));
    for (size_t j = 0; j < t.size(); ++j) tv[long(j)] = snn::Scalar(t[j]);
    d.targets.push_back(tv);
  }
  return d;
}

struct Dir {
  fs::path p = fs::temp_directory_path() /
               ("ns_plansnn_" + std::to_string(::getpid()) + "_" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name());
  Dir() { fs::create_directories(p); }
  ~Dir() { fs::remove_all(p); }
};

/// dir/plan_<subnet>.nsm, trained for `epochs` on the teacher (0: initial weights).
std::string save_tiny(const fs::path& dir, Sub s, int epochs, double tau_max = kTauMax) {
  snn::Network net(tiny(s));
  if (epochs > 0) {
    const auto train = to_dataset(net, samples(s, net.description(), 600, 1));
    const auto val = to_dataset(net, samples(s, net.description(), 100, 2));
    snn::TrainOptions o;
    o.epochs = epochs;
    o.batch_size = 16;
    o.learning_rate = 3e-3;
    snn::FitOptions f;
    f.patience = 0;
    snn::fit(net, train, val, o, f);
  }
  snn::Provenance p;
  p.metrics["s_T_um"] = kST;
  p.metrics["tau_max"] = tau_max;
  p.metrics["subnet"] = PfcPlanCoding::name(s);
  const std::string path = (dir / ("plan_" + PfcPlanCoding::name(s) + ".nsm")).string();
  snn::save_model(path, net, p);
  return path;
}

/// rms error of the trained tiny subnet and of predicting the training mean, on a test set.
std::pair<double, double> errors(Sub s, int epochs) {
  Dir dir;
  regions::PlanSubnet net(save_tiny(dir.p, s, epochs), s);
  const auto train = samples(s, net.description(), 600, 1);
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(train[0].target.size());
  for (const auto& x : train) mean += x.target / double(train.size());
  double se = 0, se_mean = 0;
  const auto test = samples(s, net.description(), 200, 3);
  for (const auto& x : test) {
    se += (net.run(x.in) - x.target).squaredNorm();
    se_mean += (mean - x.target).squaredNorm();
  }
  return {std::sqrt(se / double(test.size())), std::sqrt(se_mean / double(test.size()))};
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

TEST(PlanningSnn, EachTinySubnetworkTrainedOnTheTeacherBeatsPredictingTheMean) {
  for (Sub s : {Sub::attraction, Sub::intrusion, Sub::saturation}) {
    const auto [rms, rms_mean] = errors(s, 10);
    std::printf("[pfc_plan] tiny %s: rms error %.1f (predicting the mean: %.1f)\n",
                PfcPlanCoding::name(s).c_str(), rms, rms_mean);
    EXPECT_LT(rms, 0.6 * rms_mean) << PfcPlanCoding::name(s);  // stated factor
  }
}

TEST(PlanningSnn, AFinePairCarriesTheValueWithinItsRangeAndTheCoarsePairTheRest) {
  // The tiny attraction with fine pairs [0, 0.3] rad/s on rotations 6 and 8.
  std::string yaml = tiny_yaml(Sub::attraction);
  const std::string fine = pp("tau_p1_6_fine", 0.3, 4) + pp("tau_p1_8_fine", 0.3, 4);
  yaml.replace(yaml.find("size: 88,"), 9, "size: 104,");
  const snn::NetworkDesc d = snn::parse_description(snn::yaml_to_json(yaml + fine));
  EXPECT_EQ(PfcPlanCoding::check(d, "tiny"), Sub::attraction);
  Eigen::VectorXd v = Eigen::VectorXd::Zero(10);
  v[0] = 900;    // no fine pair: all coarse
  v[6] = 0.1;    // within the fine range: all fine, the coarse pair silent
  v[8] = -2.0;   // beyond it: fine -0.3, coarse -1.7
  v[9] = 0.05;   // no fine pair
  const auto slots = PfcPlanCoding::output_slots(d);
  const std::vector<double> t = PfcPlanCoding::targets(slots, v);
  ASSERT_EQ(t.size(), 24u);
  EXPECT_DOUBLE_EQ(t[0], 900);
  EXPECT_DOUBLE_EQ(t[12], 0.0);   // tau_p1_6 coarse
  EXPECT_DOUBLE_EQ(t[13], 0.0);
  EXPECT_DOUBLE_EQ(t[16], 0.0);   // tau_p1_8 coarse plus
  EXPECT_DOUBLE_EQ(t[17], 1.7);   // and minus
  EXPECT_DOUBLE_EQ(t[20], 0.1);   // tau_p1_6 fine plus
  EXPECT_DOUBLE_EQ(t[23], 0.3);   // tau_p1_8 fine minus
  const Eigen::VectorXd back = PfcPlanCoding::decode(slots, t);
  ASSERT_EQ(back.size(), 10);
  EXPECT_LT((back - v).norm(), 1e-12);
  // A fine pair without its coarse pair before it, or before the coarse pairs, is refused.
  std::string base = yaml;
  base.replace(base.find("size: 104,"), 10, "size: 112,");  // room for one more pair
  for (const auto& [extra, message] : std::vector<std::pair<std::string, std::string>>{
           {pp("tau_p1_12_fine", 0.3, 4), "no coarse pair tau_p1_12_plus/_minus before it"},
           {pp("tau_p1_6_fine", 0.3, 4), "a second fine pair"},
           {pp("tau_p1_10", 0.3, 4), "coarse pairs come before the fine ones"}}) {
    const snn::NetworkDesc bad = snn::parse_description(snn::yaml_to_json(base + fine + extra));
    try {
      PfcPlanCoding::check(bad, "bad");
      ADD_FAILURE() << "accepted: " << message;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    }
  }
}

TEST(PlanningSnn, AnglesComeAsCosineAndSineSoAWrapAtPiIsNoJump) {
  // c<i> / s<i>: the current angle as cos / sin, equal on both sides of the wrap at ±π, where
  // x<i> (the angle itself) jumps by 2π. A cosine of a pixel coordinate is refused.
  const std::string in = "    - {name: x8, lo: -3.2, hi: 3.2, neurons: 4}\n"
                         "    - {name: c8, lo: -1, hi: 1, neurons: 4}\n"
                         "    - {name: s8, lo: -1, hi: 1, neurons: 4}\n";
  std::string yaml = tiny_yaml(Sub::attraction);
  yaml.replace(yaml.find("size: 128\n"), 9, "size: 140");  // the input
  yaml.insert(yaml.find("layers:\n"), in);
  const snn::NetworkDesc d = snn::parse_description(snn::yaml_to_json(yaml));
  EXPECT_EQ(PfcPlanCoding::check(d, "tiny"), Sub::attraction);
  task::StateX below = task::StateX::Zero(), above = task::StateX::Zero();
  below[8] = M_PI - 1e-3;
  above[8] = -M_PI + 1e-3;
  const std::vector<double> a = PfcPlanCoding::attraction_inputs(d, below, below, below);
  const std::vector<double> b = PfcPlanCoding::attraction_inputs(d, above, above, above);
  const std::size_t n = a.size();
  ASSERT_EQ(n, d.input_coding.size());
  EXPECT_NEAR(a[n - 3] - b[n - 3], 2 * M_PI - 2e-3, 1e-9);  // x8 jumps
  EXPECT_NEAR(a[n - 2], -1.0, 1e-6);                         // cos
  EXPECT_NEAR(a[n - 2], b[n - 2], 1e-9);
  EXPECT_NEAR(a[n - 1], 1e-3, 1e-6);                         // sin, continuous
  EXPECT_NEAR(a[n - 1], -b[n - 1], 1e-9);
  std::string bad = yaml;
  bad.replace(bad.find("name: c8,"), 9, "name: c3,");
  EXPECT_THROW(PfcPlanCoding::attraction_inputs(snn::parse_description(snn::yaml_to_json(bad)),
                                                below, below, below),
               std::invalid_argument);
}

TEST(PlanningSnn, TheIntrusionGateSilencesTheBlockAboveSTAndLetsItActBelow) {
  Dir dir;
  regions::PlanSubnet net(save_tiny(dir.p, Sub::intrusion, 0), Sub::intrusion);
  const Eigen::Vector3d d = Eigen::Vector3d(1, -2, 2).normalized();
  auto summary = [&](double r_min) {
    regions::SummaryOut su;
    su.members = 3;
    su.horizon = 3;
    for (double r : {r_min + 30.0, r_min + 10.0, r_min}) {  // the last step is the closest
      su.mean.push_back(r * d);
      su.sigma.push_back(5.0);
    }
    return su;
  };
  for (double r : {410.0, 600.0, 3000.0}) {
    const Eigen::VectorXd o = net.run(PfcPlanCoding::intrusion_inputs(net.description(), summary(r), kST));
    EXPECT_TRUE(o.isZero()) << r << ": " << o.transpose();
    for (const auto& l : net.last_stats())
      if (l.name == "h" || l.name == "out") {
        EXPECT_EQ(l.spikes, 0) << l.name << " at r_min = " << r;
      }
    EXPECT_EQ(net.gate_spikes(), net.steps()) << r;
  }
  for (double r : {100.0, 300.0, 390.0}) {
    net.run(PfcPlanCoding::intrusion_inputs(net.description(), summary(r), kST));
    EXPECT_EQ(net.gate_spikes(), 0) << r;
    long h = 0;
    for (const auto& l : net.last_stats())
      if (l.name == "h") h = l.spikes;
    EXPECT_GT(h, 0) << r;
  }
}

TEST(PlanningSnn, TheConfiguredPlannerAnswersWithinTauMaxAndRefusesWhatItCannotServe) {
  Dir dir;
  for (Sub s : {Sub::attraction, Sub::intrusion, Sub::saturation}) save_tiny(dir.p, s, 0);
  const std::string cfg = (dir.p / "pfc_plan.yaml").string();
  const std::string calib = std::string(NEUROSERVO_SOURCE_DIR) + "/deploy/config/calibration.yaml";
  const std::string gains_file = std::string(NEUROSERVO_SOURCE_DIR) + "/config/control/gains.yaml";
  auto load = [&](const std::string& extra) {
    auto r = io::ConfigReader::from_string("backend: snn\ncalibration: " + calib + "\ngains: " +
                                               gains_file + "\n" + extra,
                                           cfg);
    return regions::load_planning_config(r);
  };
  const auto c = load("model: plan_{subnet}.nsm\n");
  const auto planner = regions::make_planning(c);
  ASSERT_NE(dynamic_cast<const regions::PlanningSnn*>(planner.get()), nullptr);
  sim::RigConfig rc;
  for (auto& cam : rc.cameras) cam.downscale = 4.0;
  const task::StateX x = sim::Rig(rc).state_x();
  task::StateX x_d = x;
  x_d.head<8>().array() += 40.0;
  regions::SummaryOut su;
  su.members = 3;
  su.horizon = 3;
  su.mean.assign(3, Eigen::Vector3d(0, 0, 300));
  su.sigma.assign(3, 1.0);
  const auto a = planner->step(0, x, x_d, su, {true, true, true, true});
  EXPECT_EQ(a.tau_p.size(), 10);
  EXPECT_LE(a.tau_p.norm(), kTauMax * (1 + 1e-9));
  const auto b = planner->step(0, x, x_d, su, {true, true, true, true});  // re-published step: same answer
  EXPECT_TRUE(a.tau_p.isApprox(b.tau_p));
  // The rules around the networks are the teacher's (AttractionRules): while a is seen by no
  // camera, b gets no attraction ("hold", the default); with "ignore" it does.
  const std::array<bool, 4> a_unseen{false, false, true, true};
  EXPECT_EQ(planner->step(1, x, x_d, su, a_unseen).tau_p1.norm(), 0.0);
  EXPECT_TRUE(planner->status().suspended[1]);
  const auto ignoring = regions::make_planning(load("model: plan_{subnet}.nsm\nhidden_partner: ignore\n"));
  EXPECT_GT(ignoring->step(1, x, x_d, su, a_unseen).tau_p1.segment<3>(3).norm(), 0.0);
  EXPECT_FALSE(ignoring->status().suspended[1]);
  // A task the models were not trained for.
  task::TaskParams t;
  t.s_T = 300.0;
  EXPECT_NE(error_of([&] { regions::make_planning(c, t); }).find("trained for s_T = 400"),
            std::string::npos);
  // Another eq. 19 than priority.
  EXPECT_NE(error_of([&] { regions::make_planning(load("model: plan_{subnet}.nsm\nsaturation: joint\n")); })
                .find("saturation: priority"),
            std::string::npos);
  // A model of another subnet in a subnet's place names both.
  fs::copy_file(dir.p / "plan_attraction.nsm", dir.p / "swap_intrusion.nsm");
  fs::copy_file(dir.p / "plan_attraction.nsm", dir.p / "swap_attraction.nsm");
  fs::copy_file(dir.p / "plan_saturation.nsm", dir.p / "swap_saturation.nsm");
  const std::string e = error_of([&] { regions::make_planning(load("model: swap_{subnet}.nsm\n")); });
  EXPECT_NE(e.find(cfg + ": key 'model'"), std::string::npos) << e;
  EXPECT_NE(e.find("is the attraction subnetwork, expected the intrusion one"), std::string::npos) << e;
  // Another module's model.
  EXPECT_NE(error_of([&] { regions::PlanSubnet(std::string(NEUROSERVO_SOURCE_DIR) +
                                                   "/models/cerebellum_compact.nsm",
                                               Sub::attraction); })
                .find("cerebellum"),
            std::string::npos);
}
