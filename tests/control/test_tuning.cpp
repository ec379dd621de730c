#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <complex>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>

#include "helpers.hpp"
#include "neuroservo/control/gains.hpp"
#include "neuroservo/control/saturation.hpp"
#include "neuroservo/control/tuning.hpp"
#include <neuroservo/control/axis.hpp>

using namespace neuroservo::control;
using neuroservo::control::test::Random;

namespace {
const std::string kGainsPath = std::string(NEUROSERVO_SOURCE_DIR) + "/config/control/gains.yaml";

/// Linear part of the positional P loop's one-step map on (q, v, u_prev), built from step_axis.
Eigen::Matrix3d p_loop_matrix(double K, const ZieglerNicholsOptions& o) {
  auto step = [&](const Eigen::Vector3d& z) {
    const double u = -K * z(0);  // e = −q for the homogeneous part
    const AxisState n = step_axis(o.axis, {z(0), z(1)}, (u - z(2)) / o.dt, o.dt);
    return Eigen::Vector3d(n.q, n.v, u);
  };
  Eigen::Matrix3d A;
  for (int i = 0; i < 3; ++i) A.col(i) = step(Eigen::Vector3d::Unit(i));
  return A;
}
}  // namespace

TEST(ZieglerNichols, UltimateGainAndPeriodMatchClosedLoopEigenvalues) {
  for (double tau_m : {0.01, 0.05, 0.2}) {
    ZieglerNicholsOptions o;
    o.axis.time_constant_s = tau_m;
    const ZieglerNicholsResult zn = ziegler_nichols(o);
    // The incremental P loop keeps one neutral mode, λ = 1 (the offset between q and the
    // positional command, which the increments never see); the oscillation is the other mode.
    const auto oscillatory = [&](double K) {
      const Eigen::EigenSolver<Eigen::Matrix3d> es(p_loop_matrix(K, o));
      std::complex<double> best = 0.0;
      for (int i = 0; i < 3; ++i) {
        const std::complex<double> l = es.eigenvalues()(i);
        if (std::abs(l - 1.0) < 1e-9) continue;
        if (std::abs(l) > std::abs(best)) best = l;
      }
      return best;
    };
    const std::complex<double> lam = oscillatory(zn.K_u);
    EXPECT_NEAR(std::abs(lam), 1.0, 2e-3) << "tau_m " << tau_m;
    EXPECT_NEAR(zn.T_u, 2.0 * M_PI * o.dt / std::abs(std::arg(lam)), 0.02 * zn.T_u);
    // Below K_u stable, above unstable.
    const auto rho = [&](double K) { return std::abs(oscillatory(K)); };
    EXPECT_LT(rho(0.95 * zn.K_u), 1.0);
    EXPECT_GT(rho(1.05 * zn.K_u), 1.0);
    EXPECT_NEAR(zn.K_p, 0.45 * zn.K_u, 1e-12);
    EXPECT_NEAR(zn.K_ap, zn.K_p / o.dt, 1e-12);
    EXPECT_NEAR(zn.K_ai, zn.K_p * 1.2 / zn.T_u, 1e-12);
  }
}

// The ZN gains close the 12-D visual-servo loop through the Jacobian on the axis model.
TEST(ZieglerNichols, TunedAttractionConvergesOnAxisModel) {
  const ControlGains g = load_gains(kGainsPath);
  ImageJacobians J;
  const double m = 2.0 / 3.45;
  J.Ju << m, 0.02, 0, 0, 0, -m, 0.03, m, 0, 0, 0.01, -m;
  J.Jalpha << 1.0, 0.05, -0.04, 1.0;
  AttractionPlanner planner(g.attraction_params(J));
  const Eigen::MatrixXd F = stacked_jacobian(J);
  AxisParams axis;  // the model the gains were tuned on
  AxisState ax[kDriveSize];
  Eigen::VectorXd q_d(kDriveSize);
  q_d << 300, -200, 100, -150, 250, 50, 0.2, -0.1, 0.05, 0.15;
  const Eigen::VectorXd x_d = F * q_d;
  const double e0 = x_d.norm();
  double peak_overshoot = 0.0;
  for (int t = 0; t < 120; ++t) {
    Eigen::VectorXd q(kDriveSize);
    for (int i = 0; i < kDriveSize; ++i) q(i) = ax[i].q;
    const Eigen::VectorXd x = F * q;
    const Eigen::VectorXd tau = planner.step(x, x_d);
    for (int i = 0; i < kDriveSize; ++i) {
      ax[i] = step_axis(axis, ax[i], tau(i), g.dt);
      peak_overshoot = std::max(peak_overshoot, (ax[i].q - q_d(i)) / q_d(i));
    }
  }
  Eigen::VectorXd q(kDriveSize);
  for (int i = 0; i < kDriveSize; ++i) q(i) = ax[i].q;
  EXPECT_LT((x_d - F * q).norm(), 1e-3 * e0);
  EXPECT_LT(peak_overshoot, 1.0);  // ZN PI overshoots, but does not double the move
}

TEST(Tuning, DeterministicForSeedAndImprovesLoss) {
  RepulsionTuningOptions o;
  o.episodes = 8;
  o.steps = 30;
  o.max_evaluations = 40;
  o.seed = 7;
  const RepulsionTuningResult a = tune_repulsion(o), b = tune_repulsion(o);
  EXPECT_EQ(a.K_rs, b.K_rs);
  EXPECT_EQ(a.K_rd, b.K_rd);
  EXPECT_EQ(a.loss, b.loss);
  EXPECT_LT(a.loss, a.loss_initial);
  EXPECT_NEAR(repulsion_loss(a.K_rs, a.K_rd, o), a.loss, 1e-9 * a.loss);
  o.seed = 8;
  EXPECT_NE(tune_repulsion(o).loss, a.loss);
  o.seed = 7;
  const BaselineTuningResult c = tune_baseline(o), d = tune_baseline(o);
  EXPECT_EQ(c.k_s, d.k_s);
  EXPECT_LE(c.loss, c.loss_initial);
  o.episodes = 0;
  EXPECT_THROW(tune_repulsion(o), std::invalid_argument);
}

// From random intrusions on the axis model the tuned repulsion drives r back to s_T and stays
// out: no re-entry, at most one turning point of r (the initial approach being stopped). A
// spring whose rest length is s_T may settle on the boundary from below (the drive fades as
// r → s_T), so the end is checked to within kBoundaryTol.
constexpr double kBoundaryTol = 0.5;  // [µm]
template <typename Controller>
void expect_clean_exit(const ControlGains& g, const neuroservo::task::TaskParams& task,
                       Controller make, std::uint64_t seed) {
  Random rnd(seed);
  AxisParams axis;
  for (int trial = 0; trial < 100; ++trial) {
    auto ctrl = make();
    const Eigen::Vector3d d = rnd.unit();
    const Eigen::Vector3d p_a = rnd.vec(1000.0);
    const Eigen::Vector3d p_b = p_a + rnd.uniform(0.0, task.s_T) * d;
    const double closing = rnd.uniform(0.0, 400.0);
    AxisState ax[6];
    for (int i = 0; i < 3; ++i) {
      ax[i] = {p_a(i), 0.5 * closing * d(i)};
      ax[3 + i] = {p_b(i), -0.5 * closing * d(i)};
    }
    std::vector<double> r;
    for (int t = 0; t < 80; ++t) {
      const Eigen::Vector3d s(ax[3].q - ax[0].q, ax[4].q - ax[1].q, ax[5].q - ax[2].q);
      r.push_back(s.norm());
      const Eigen::VectorXd tau = saturate_norm(ctrl.step(s), task.tau_max);
      for (int i = 0; i < 6; ++i) ax[i] = step_axis(axis, ax[i], tau(i), g.dt);
    }
    EXPECT_GE(r.back(), task.s_T - kBoundaryTol) << "trial " << trial;
    bool exited = false;
    int reentries = 0, turns = 0;
    for (std::size_t t = 1; t < r.size(); ++t) {
      if (r[t] > task.s_T - kBoundaryTol) exited = true;
      else if (exited) ++reentries;
      if (t + 1 < r.size() && (r[t] - r[t - 1]) * (r[t + 1] - r[t]) < 0.0) ++turns;
    }
    EXPECT_EQ(reentries, 0) << "trial " << trial;
    EXPECT_LE(turns, 1) << "trial " << trial;
  }
}

TEST(ClosedLoop, TunedRepulsionLeavesRegionWithoutOscillation) {
  const ControlGains g = load_gains(kGainsPath);
  const neuroservo::task::TaskParams task;
  expect_clean_exit(g, task, [&] { return RepulsionController(g.repulsion_params(task)); }, 31);
}

TEST(ClosedLoop, TunedBaselineLeavesRegionWithoutOscillation) {
  const ControlGains g = load_gains(kGainsPath);
  const neuroservo::task::TaskParams task;
  expect_clean_exit(g, task, [&] { return BaselineSpringDamper(g.baseline_params(task)); }, 32);
}

TEST(Gains, YamlRoundTripAndHeader) {
  ControlGains g;
  g.K_rs(0, 1) = 0.25;
  g.K_ap = {1.5, 2.5, 3.5, 4.5};
  g.baseline_k_d = 0.125;
  std::ostringstream out;
  write_gains_yaml(out, g, "seed: 5\nloss: 1.0");
  EXPECT_EQ(out.str().rfind("# seed: 5\n# loss: 1.0\n", 0), 0u);
  const ControlGains h = parse_gains(out.str());
  EXPECT_TRUE(h.K_rs.isApprox(g.K_rs));
  EXPECT_TRUE(h.K_rd.isApprox(g.K_rd));
  EXPECT_EQ(h.K_ap, g.K_ap);
  EXPECT_DOUBLE_EQ(h.baseline_k_d, 0.125);
  EXPECT_EQ(out.str().find("s_T"), std::string::npos);  // the task's, not the gains file's
  EXPECT_EQ(out.str().find("tau_max"), std::string::npos);
}

TEST(Gains, ShippedFileLoadsAndSaysHowItWasMade) {
  const ControlGains g = load_gains(kGainsPath);
  EXPECT_GT(g.K_rs.trace(), 0.0);
  std::ifstream in(kGainsPath);
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const char* stage : {"repulsion", "baseline", "attraction", "predictive"}) {
    const std::string command = std::string("\n# ") + stage + ": neuroservo tune " + stage;
    EXPECT_NE(all.find(command), std::string::npos) << stage;
  }
}

TEST(Gains, ErrorsNameTheBadKey) {
  std::ostringstream out;
  write_gains_yaml(out, ControlGains{}, "");
  const std::string good = out.str();
  auto expect_key = [](const std::string& text, const std::string& key) {
    try {
      parse_gains(text, "gains.yaml");
      FAIL() << "accepted: " << key;
    } catch (const neuroservo::io::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("gains.yaml: key '" + key + "'"), std::string::npos)
          << e.what();
    }
  };
  auto replace = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const auto pos = s.find(from);
    EXPECT_NE(pos, std::string::npos) << from;
    return s.replace(pos, from.size(), to);
  };
  expect_key(replace("epsilon:", "epsilonx:"), "repulsion.epsilon");
  expect_key(replace("K_ap: [4, 4, 4, 4]", "K_ap: [4, 4, 4]"), "attraction.K_ap");
  expect_key(replace("sigma0: 13.6", "sigma0: abc"), "predictive.sigma0");
  expect_key(replace("sigma0: 13.6", "sigma0: -1"), "predictive.sigma0");
  expect_key(replace("k_s: 4", "k_s: 0"), "baseline.k_s");
  expect_key(replace("dt: 0.05", "dt: -5"), "dt");
  expect_key(replace("- [4, 0, 0]", "- [-4, 0, 0]"), "repulsion.K_rs");
  EXPECT_THROW(load_gains("/nonexistent/gains.yaml"), std::runtime_error);
}

TEST(Gains, ErrorsNameTheRangeAndUnknownKeys) {
  std::ostringstream out;
  write_gains_yaml(out, ControlGains{}, "");
  const std::string good = out.str();
  auto error_of = [](const std::string& text) {
    try {
      parse_gains(text, "gains.yaml");
    } catch (const neuroservo::io::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  std::string bad = good;
  bad.replace(bad.find("sigma0: 13.6"), 12, "sigma0: -1");
  EXPECT_EQ(error_of(bad), "gains.yaml: key 'predictive.sigma0' must be > 0 and finite, got -1");
  bad = good;
  bad.replace(bad.find("k_d: 0.2"), 8, "k_d: -0.5");
  EXPECT_EQ(error_of(bad), "gains.yaml: key 'baseline.k_d' must be >= 0 and finite, got -0.5");
  bad = good;
  bad.replace(bad.find("- [4, 0, 0]"), 11, "- [-4, 0, 0]");
  EXPECT_EQ(error_of(bad),
            "gains.yaml: key 'repulsion.K_rs' must be finite with a positive definite symmetric part");
  EXPECT_NE(error_of(good + "colour: blue\n").find("unknown key(s) 'colour'; allowed keys: dt, repulsion"),
            std::string::npos);
  EXPECT_NE(error_of(good + "baseline_extra: 1\n").find("'baseline_extra'"), std::string::npos);
  bad = good;
  bad.replace(bad.find("repulsion:"), 10, "repulsion:\n  K_rx: 1");
  EXPECT_NE(error_of(bad).find("unknown key(s) 'repulsion.K_rx'"), std::string::npos) << error_of(bad);
}

// One source per task parameter: a gains file that still carries s_T or tau_max is refused,
// naming the file, the key and where the value belongs.
TEST(Gains, StaleTaskKeysAreRefusedNamingTheFileAndTheTask) {
  std::ostringstream out;
  write_gains_yaml(out, ControlGains{}, "");
  for (const std::string key : {"s_T", "tau_max"}) {
    try {
      parse_gains(key + ": 400\n" + out.str(), "gains.yaml");
      FAIL() << key << " accepted";
    } catch (const neuroservo::io::ConfigError& e) {
      EXPECT_EQ(std::string(e.what()),
                "gains.yaml: key '" + key + "' is the task's, not the gains file's: set task." + key +
                    " in the rig's config (rig.yaml `task:`; every loop takes it from task/goal)");
    }
  }
}

// One declaration, two users: the gains file's keys are bound to the controllers' own
// declarations, and the controller refuses what the reader refuses, with the same range.
TEST(Gains, FileKeysUseTheControllersDeclarations) {
  const auto& file = ControlGains::table();
  EXPECT_EQ(file.spec<double>("sigma0").range.text(), PredictiveParams::table().spec<double>("sigma0").range.text());
  EXPECT_EQ(file.spec<double>("epsilon").range.text(), RepulsionParams::table().spec<double>("epsilon").range.text());
  EXPECT_EQ(file.spec<double>("k_d").range.text(), BaselineParams::table().spec<double>("k_d").range.text());
  EXPECT_EQ(file.spec<Eigen::Matrix3d>("K_rd").rule.text,
            RepulsionParams::table().spec<Eigen::Matrix3d>("K_rd").rule.text);
  for (const double k_d : {-0.5, std::nan(""), 0.0, 3.0}) {
    BaselineParams p;
    p.k_d = k_d;
    bool class_ok = true;
    try {
      BaselineSpringDamper c(p);
    } catch (const std::invalid_argument& e) {
      class_ok = false;
      EXPECT_NE(std::string(e.what()).find("BaselineParams.k_d must be >= 0 and finite"), std::string::npos)
          << e.what();
    }
    ControlGains g;
    g.baseline_k_d = k_d;
    std::ostringstream out;
    write_gains_yaml(out, g, "");
    bool file_ok = true;
    try {
      parse_gains(out.str(), "gains.yaml");
    } catch (const neuroservo::io::ConfigError& e) {
      file_ok = false;
      EXPECT_NE(std::string(e.what()).find("key 'baseline.k_d' must be >= 0 and finite"), std::string::npos)
          << e.what();
    }
    EXPECT_EQ(class_ok, file_ok) << "k_d " << k_d;
  }
  RepulsionParams r;
  r.epsilon = 0;
  EXPECT_THROW(RepulsionController{r}, neuroservo::io::ParamError);
}

TEST(Tuning, ReactionStatsOfShippedGainsLeaveEveryIntrusion) {
  const ControlGains g = load_gains(kGainsPath);
  RepulsionTuningOptions o;
  o.episodes = 50;
  o.seed = 3;
  for (bool baseline : {false, true}) {
    const ReactionStats st = reaction_stats(g, baseline, o);
    EXPECT_EQ(st.episodes, 50);
    EXPECT_GE(st.max_exit_steps, 0) << "baseline " << baseline;  // every episode left
    EXPECT_GE(st.final_r_min, o.s_T - 0.5);
    EXPECT_GT(st.mean_loss, 0.0);
  }
}
