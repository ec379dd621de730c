// Tests of the teacher regions: signs (repulsion increases r, attraction reduces |x_d − x| on the
// simulated rig), predictor exactness, summary statistics, gating, re-published steps, vh against
// the rig's certified truth distance, v1 against the rig's exact features.
#include <neuroservo/evaluation/exact_calibration.hpp>
#include <neuroservo/regions/calibration.hpp>
#include <neuroservo/regions/cerebellum.hpp>
#include <neuroservo/regions/high_visual_cortex.hpp>
#include <neuroservo/regions/planning.hpp>
#include <neuroservo/regions/prediction.hpp>
#include <neuroservo/regions/visual_cortex.hpp>
#include <neuroservo/sim/render.hpp>
#include <neuroservo/sim/rig.hpp>
#include <neuroservo/sim/scenario.hpp>
#include <neuroservo/sim/truth_distance.hpp>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <functional>
#include <iostream>
#include <map>

#include <cmath>
#include <numbers>
#include <sstream>

using namespace neuroservo;
using regions::Calibration;

namespace {

using Vec12 = Eigen::Matrix<double, 12, 1>;

sim::RigConfig rig_config(double downscale = 4.0) {
  sim::RigConfig cfg;
  for (auto& c : cfg.cameras) c.downscale = downscale;
  return cfg;
}

Calibration calibration_of(const sim::Rig& rig) { return evaluation::exact_calibration(rig, "test"); }

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

regions::PredictionMemberTeacher::Params member(int m, int horizon = 3, int order = -1, int history = 0) {
  regions::PredictionMemberTeacher::Params p;
  p.member = m;
  p.horizon = horizon;
  p.order = order;
  p.history = history;
  return p;
}

regions::PredictionSummary::Params summary_params(int members, double deadline_s, int horizon) {
  regions::PredictionSummary::Params p;
  p.expected_members = members;
  p.deadline_s = deadline_s;
  p.horizon = horizon;
  return p;
}

control::ControlGains gains() {
  return control::load_gains(std::string(NEUROSERVO_SOURCE_DIR) + "/config/control/gains.yaml");
}

}  // namespace

// ---------------------------------------------------------------- calibration
TEST(Calibration, RoundTripsThroughYaml) {
  const sim::Rig rig(rig_config());
  const Calibration c = calibration_of(rig);
  std::ostringstream os;
  regions::write_calibration(os, c, "source: test\nsecond line");
  const Calibration back = regions::parse_calibration(os.str(), "cal.yaml");
  EXPECT_LT((back.J_u - c.J_u).norm(), 1e-9 * c.J_u.norm());
  for (int o = 0; o < 2; ++o) {
    EXPECT_LT((back.J_alpha[o] - c.J_alpha[o]).norm(), 1e-9);
    EXPECT_DOUBLE_EQ(back.radius_um[o], c.radius_um[o]);
    EXPECT_DOUBLE_EQ(back.length_um[o], c.length_um[o]);
    EXPECT_DOUBLE_EQ(back.v0_px[o], c.v0_px[o]);
  }
  EXPECT_EQ(os.str().rfind("# source: test\n", 0), 0u);
  EXPECT_NEAR(back.px_per_um(0), rig.camera(0).px_per_um(), 1e-12);
}

TEST(Calibration, ErrorsNameTheKey) {
  const sim::Rig rig(rig_config());
  std::ostringstream os;
  regions::write_calibration(os, calibration_of(rig), "");
  const std::string good = os.str();
  auto without = [&](const std::string& key) {
    YAML::Node n = YAML::Load(good);
    n.remove(key);
    return YAML::Dump(n);
  };
  for (const char* key : {"J_u", "J_alpha_a", "J_alpha_b", "radius_um", "length_um", "v0_px"}) {
    const auto m = message_of([&] { regions::parse_calibration(without(key), "cal.yaml"); });
    EXPECT_NE(m.find(std::string("cal.yaml: key '") + key + "' is required"), std::string::npos) << m;
  }
  YAML::Node n = YAML::Load(good);
  n["J_alpha_b"] = YAML::Load("[[1, 0]]");
  auto m = message_of([&] { regions::parse_calibration(YAML::Dump(n), "cal.yaml"); });
  EXPECT_NE(m.find("cal.yaml: key 'J_alpha_b' must be 2 rows of 2 numbers"), std::string::npos) << m;
  n = YAML::Load(good);
  n["J_u"] = YAML::Load("[[1, 0, 0], [0, 0, -1], [1, 0, 0], [0, 0, -1]]");  // rank 2
  m = message_of([&] { regions::parse_calibration(YAML::Dump(n), "cal.yaml"); });
  EXPECT_NE(m.find("cal.yaml: key 'J_u' must have rank 3"), std::string::npos) << m;
  n = YAML::Load(good);
  n["colour"] = "blue";
  m = message_of([&] { regions::parse_calibration(YAML::Dump(n), "cal.yaml"); });
  EXPECT_NE(m.find("cal.yaml: unknown key(s) 'colour'"), std::string::npos) << m;
}

TEST(Calibration, BadValuesNameTheKeyAndTheRange) {
  const sim::Rig rig(rig_config());
  std::ostringstream os;
  regions::write_calibration(os, calibration_of(rig), "");
  YAML::Node n = YAML::Load(os.str());
  n["radius_um"] = YAML::Load("[492.5, -1]");
  auto m = message_of([&] { regions::parse_calibration(YAML::Dump(n), "cal.yaml"); });
  EXPECT_EQ(m, "cal.yaml: key 'radius_um[1]' must be > 0 and finite, got -1");
  // The class's check refuses the same value with the same declaration.
  Calibration c = calibration_of(rig);
  c.radius_um[1] = -1;
  EXPECT_EQ(message_of([&] { c.validate(); }), "Calibration.radius_um[1] must be > 0 and finite, got -1");
  n = YAML::Load(os.str());
  n["length_um"] = YAML::Load("[.inf, 6000]");  // semi-infinite is allowed
  EXPECT_TRUE(std::isinf(regions::parse_calibration(YAML::Dump(n), "cal.yaml").length_um[0]));
}

TEST(Calibration, ShippedFileLoads) {
  const auto c = regions::load_calibration(std::string(NEUROSERVO_SOURCE_DIR) +
                                           "/deploy/config/calibration.yaml");
  EXPECT_NE(c.source.find("neuroservo calibrate"), std::string::npos) << c.source;
}

// ---------------------------------------------------------------- cerebellum
TEST(Cerebellum, GatedOffOutsideTheRegion) {
  regions::CerebellumTeacher cb;
  const auto out = cb.step(0, Eigen::Vector3d(0, 500, 0));
  EXPECT_FALSE(out.active);
  EXPECT_EQ(out.tau.norm(), 0.0);
  const auto invalid = cb.step(1, Eigen::Vector3d(0, 100, 0), false);
  EXPECT_FALSE(invalid.active);
  EXPECT_EQ(invalid.tau.norm(), 0.0);
}

TEST(Cerebellum, RepulsionIncreasesDistance) {
  regions::CerebellumTeacher::Params p;
  p.repulsion = gains().repulsion_params(task::TaskParams{});
  regions::CerebellumTeacher cb(p);
  const double dt = p.repulsion.dt;
  for (const Eigen::Vector3d& s0 : {Eigen::Vector3d(300, 0, 0), Eigen::Vector3d(-50, 120, 80),
                                   Eigen::Vector3d(0, 0, -10)}) {
    cb.reset();
    Eigen::Vector3d s = s0;
    for (std::uint64_t k = 0; k < 5; ++k) {
      const auto out = cb.step(k, s);
      ASSERT_TRUE(out.active);
      // a moves by tau[0..2] dt, b by tau[3..5] dt: s = p_b − p_a changes by their difference.
      const Eigen::Vector3d next = s + (out.tau.segment<3>(3) - out.tau.segment<3>(0)) * dt;
      EXPECT_GT(next.norm(), s.norm()) << "step " << k << " from " << s0.transpose();
      if (next.norm() > p.repulsion.s_T) break;
      s = next;
    }
  }
}

TEST(Cerebellum, RepublishedStepGetsTheSameAnswer) {
  regions::CerebellumTeacher cb;
  cb.step(0, Eigen::Vector3d(350, 0, 0));
  const auto first = cb.step(1, Eigen::Vector3d(300, 0, 0));
  const auto again = cb.step(1, Eigen::Vector3d(300, 0, 0));
  EXPECT_LT((first.tau - again.tau).norm(), 1e-12);
}

// ---------------------------------------------------------------- prediction members
TEST(PredictionMemberTeacher, ExactOnConstantVelocity) {
  const Eigen::Vector3d s0(900, -300, 50), v(-40, 12, 3);
  for (int m : {0, 1, 2, 4}) {
    regions::PredictionMemberTeacher pm(member(m, 3));
    ASSERT_GE(pm.order(), 1) << m;
    std::vector<Eigen::Vector3d> pred;
    for (std::uint64_t k = 0; k < 6; ++k) pred = pm.step(k, s0 + v * double(k));
    ASSERT_EQ(pred.size(), 3u);
    for (int j = 0; j < 3; ++j)
      EXPECT_LT((pred[j] - (s0 + v * double(5 + j + 1))).norm(), 1e-9) << "member " << m;
  }
  // The constant model lags, by |v| per step of horizon plus half its history.
  regions::PredictionMemberTeacher hold(member(3, 3));
  EXPECT_EQ(hold.order(), 0);
  std::vector<Eigen::Vector3d> pred;
  for (std::uint64_t k = 0; k < 6; ++k) pred = hold.step(k, s0 + v * double(k));
  EXPECT_GT((pred[0] - (s0 + v * 6.0)).norm(), v.norm());
}

TEST(PredictionMemberTeacher, MembersDifferOnAcceleratedMotion) {
  std::vector<std::vector<Eigen::Vector3d>> preds;
  for (int m = 0; m < 5; ++m) {
    regions::PredictionMemberTeacher pm(member(m, 3));
    std::vector<Eigen::Vector3d> p;
    for (std::uint64_t k = 0; k < 8; ++k) {
      const double t = double(k);
      p = pm.step(k, Eigen::Vector3d(1000 - 5 * t * t, 20 * t, 0));
    }
    preds.push_back(p);
  }
  const auto s = regions::PredictionSummary::summarise(7, preds, 3);
  EXPECT_GT(s.sigma[0], 1.0);
  EXPECT_GT(s.sigma[2], s.sigma[0]);  // spread grows with the horizon
  // The constant-acceleration member is exact here.
  EXPECT_NEAR(preds[1][2].x(), 1000 - 5 * 100.0, 1e-8);
}

TEST(PredictionMemberTeacher, RepublishedStepAndInvalidInput) {
  regions::PredictionMemberTeacher pm(member(0, 3));
  for (std::uint64_t k = 0; k < 4; ++k) pm.step(k, Eigen::Vector3d(10.0 * k, 0, 0));
  const auto a = pm.step(4, Eigen::Vector3d(40, 0, 0));
  const auto b = pm.step(4, Eigen::Vector3d(40, 0, 0));
  ASSERT_EQ(a.size(), 3u);
  EXPECT_LT((a[0] - b[0]).norm(), 1e-12);
  regions::PredictionMemberTeacher empty(member(0, 3));
  EXPECT_TRUE(empty.step(0, Eigen::Vector3d::Zero(), false).empty());
}

TEST(PredictionMemberTeacher, ParamsChecked) {
  EXPECT_NE(message_of([] { (void)regions::PredictionMemberTeacher(member(0, 0)); }).find("horizon must be in [1, 100], got 0"),
            std::string::npos);
  EXPECT_NE(message_of([] { (void)regions::PredictionMemberTeacher(member(0, 3, 3)); }).find("order must be in [-1, 2], got 3"),
            std::string::npos);
  EXPECT_NE(message_of([] { (void)regions::PredictionMemberTeacher(member(0, 3, -1, 6)); }).find("history"),
            std::string::npos);
  EXPECT_NE(message_of([] { (void)regions::PredictionMemberTeacher(member(-1, 3)); }).find("member must be in [0, 1000], got -1"),
            std::string::npos);
}

// ---------------------------------------------------------------- summary
TEST(PredictionSummary, MeanAndSigma) {
  using V = Eigen::Vector3d;
  const auto s = regions::PredictionSummary::summarise(
      4, {{V(0, 0, 0), V(1, 0, 0)}, {V(2, 0, 0), V(1, 4, 0)}}, 2);
  EXPECT_EQ(s.members, 2);
  EXPECT_LT((s.mean[0] - V(1, 0, 0)).norm(), 1e-12);
  EXPECT_LT((s.mean[1] - V(1, 2, 0)).norm(), 1e-12);
  EXPECT_NEAR(s.sigma[0], 1.0, 1e-12);
  EXPECT_NEAR(s.sigma[1], 2.0, 1e-12);
}

TEST(PredictionSummary, EmitsWhenCompleteOrAtDeadline) {
  using V = Eigen::Vector3d;
  using C = regions::PredictionSummary::Clock;
  regions::PredictionSummary ps(summary_params(3, 0.1, 1));
  const auto t0 = C::now();
  EXPECT_FALSE(ps.add(7, 0, {V(1, 0, 0)}, t0));
  EXPECT_FALSE(ps.add(7, 1, {V(3, 0, 0)}, t0));
  auto done = ps.add(7, 2, {V(5, 0, 0)}, t0);
  ASSERT_TRUE(done);
  EXPECT_TRUE(done->complete);
  EXPECT_EQ(done->members, 3);
  EXPECT_NEAR(done->mean[0].x(), 3.0, 1e-12);
  // Step 8: one member only; nothing before the deadline, the summary of one member after it.
  EXPECT_FALSE(ps.add(8, 1, {V(2, 0, 0)}, t0));
  EXPECT_TRUE(ps.poll(t0 + std::chrono::milliseconds(50)).empty());
  auto late = ps.poll(t0 + std::chrono::milliseconds(150));
  ASSERT_EQ(late.size(), 1u);
  EXPECT_EQ(late[0].step, 8u);
  EXPECT_FALSE(late[0].complete);
  EXPECT_EQ(late[0].members, 1);
  // One member's spread is 0; a round short of members gets the full rounds' σ̂ (so far step 7's
  // σ = sqrt(8/3)) widened by sqrt(N/n) = sqrt(3).
  EXPECT_NEAR(late[0].sigma[0], std::sqrt(8.0 / 3.0) * std::sqrt(3.0), 1e-12);
  // A late member of step 8 is dropped; member 1 again means step 8 was re-published: new round.
  EXPECT_FALSE(ps.add(8, 2, {V(9, 0, 0)}, t0 + std::chrono::milliseconds(160)));
  EXPECT_TRUE(ps.poll(t0 + std::chrono::milliseconds(400)).empty());
  EXPECT_FALSE(ps.add(8, 1, {V(2, 0, 0)}, t0 + std::chrono::milliseconds(400)));
  EXPECT_EQ(ps.poll(t0 + std::chrono::milliseconds(600)).size(), 1u);
  // A wrong horizon is an error naming both.
  const auto m = message_of([&] { ps.add(9, 0, {V(1, 0, 0), V(2, 0, 0)}, t0); });
  EXPECT_NE(m.find("predicts 2 steps, horizon is 1"), std::string::npos) << m;
  EXPECT_NE(message_of([] { (void)regions::PredictionSummary(summary_params(0, 0.1, 3)); }).find("expected_members"),
            std::string::npos);
  EXPECT_NE(message_of([] { (void)regions::PredictionSummary(summary_params(3, 0.0, 3)); }).find("deadline_s"),
            std::string::npos);
}

TEST(PredictionSummary, ALiveEnsembleAnswersAtTheMembersAliveAndWidensSigmaAsTheyDropOut) {
  using V = Eigen::Vector3d;
  using C = regions::PredictionSummary::Clock;
  regions::PredictionSummary ps(summary_params(3, 10.0, 1));  // a deadline no test step reaches
  const auto t0 = C::now();
  // Full rounds: members at 0, 2, 4 µm → σ = sqrt(8/3) each round.
  for (std::uint64_t k = 1; k <= 3; ++k) {
    ps.add(k, 0, {V(0, 0, 0)}, t0);
    ps.add(k, 1, {V(2, 0, 0)}, t0);
    ASSERT_TRUE(ps.add(k, 2, {V(4, 0, 0)}, t0));
  }
  const double full = std::sqrt(8.0 / 3.0);
  ASSERT_EQ(ps.full_sigma().size(), 1u);
  EXPECT_NEAR(ps.full_sigma()[0], full, 1e-12);
  // Member 2 dies: without liveliness a round waits for it (here: for ever, the deadline is 10 s).
  ps.add(4, 0, {V(0, 0, 0)}, t0);
  EXPECT_FALSE(ps.add(4, 1, {V(2, 0, 0)}, t0));
  EXPECT_TRUE(ps.poll(t0).empty());
  // Liveliness says 2 writers alive: the waiting round is answered at the next poll, complete,
  // and later rounds at their second member.
  ps.set_alive_members(2);
  EXPECT_EQ(ps.round_size(), 2);
  auto now = ps.poll(t0);
  ASSERT_EQ(now.size(), 1u);
  EXPECT_TRUE(now[0].complete);
  EXPECT_EQ(now[0].members, 2);
  // Two members 2 µm apart: spread 1, below σ̂ → σ = σ̂ · sqrt(3/2), wider than any full round.
  const double two = full * std::sqrt(1.5);
  EXPECT_NEAR(now[0].sigma[0], two, 1e-12);
  ps.add(5, 0, {V(0, 0, 0)}, t0);
  auto r5 = ps.add(5, 1, {V(2, 0, 0)}, t0);
  ASSERT_TRUE(r5);
  EXPECT_NEAR(r5->sigma[0], two, 1e-12);
  // Down to one member: wider still (σ grows as members drop out).
  ps.set_alive_members(1);
  auto r6 = ps.add(6, 0, {V(0, 0, 0)}, t0);
  ASSERT_TRUE(r6);
  EXPECT_EQ(r6->members, 1);
  EXPECT_NEAR(r6->sigma[0], full * std::sqrt(3.0), 1e-12);
  EXPECT_GT(r6->sigma[0], r5->sigma[0]);
  // Members come back (a restart, or a new host's member): rounds wait for all of them again,
  // and σ is the members' own spread.
  ps.set_alive_members(3);
  ps.add(7, 0, {V(0, 0, 0)}, t0);
  EXPECT_FALSE(ps.add(7, 1, {V(2, 0, 0)}, t0));
  auto r7 = ps.add(7, 2, {V(4, 0, 0)}, t0);
  ASSERT_TRUE(r7);
  EXPECT_NEAR(r7->sigma[0], full, 1e-12);
  EXPECT_NE(message_of([&] { ps.set_alive_members(-1); }).find("alive members must be >= 0"),
            std::string::npos);
}

TEST(PredictionSummary, ASummariserWhoseSigmaCoversMissingMembersIsNotWidenedAgain) {
  using V = Eigen::Vector3d;
  using C = regions::PredictionSummary::Clock;
  // Stands in for the snn summary (trained on member subsets): σ = 1 whatever it is given.
  struct Fixed final : regions::PredictionSummariser {
    regions::SummaryOut summarise(std::uint64_t k,
                                  const std::vector<std::vector<V>>& preds) override {
      regions::SummaryOut o = regions::PredictionSummary::summarise(k, preds, 1);
      o.sigma = {1.0};
      return o;
    }
    int horizon() const override { return 1; }
    bool sigma_covers_missing_members() const override { return true; }
  };
  regions::PredictionSummary ps(summary_params(3, 10.0, 1), std::make_shared<Fixed>());
  const auto t0 = C::now();
  for (int m = 0; m < 3; ++m) ps.add(1, m, {V(2.0 * m, 0, 0)}, t0);
  ps.set_alive_members(1);
  auto one = ps.add(2, 0, {V(0, 0, 0)}, t0);
  ASSERT_TRUE(one);
  EXPECT_EQ(one->members, 1);
  EXPECT_EQ(one->sigma[0], 1.0);
}

// ---------------------------------------------------------------- planning
TEST(Planning, AttractionReducesGoalErrorOnTheRig) {
  sim::Rig rig(rig_config());
  const Calibration cal = calibration_of(rig);
  regions::PlanningTeacher::Params p;
  p.gains = gains();
  regions::PlanningTeacher plan(cal, p);
  // Goal: both end faces moved by a few hundred µm, small turns.
  sim::Rig at_goal(rig_config());
  for (int o = 0; o < 2; ++o) {
    sim::Pose g = rig.pose(o);
    g.position_um += Eigen::Vector3d(o ? -300 : 250, 200, o ? 150 : -100);
    g.yaw_rad += 0.05;
    g.pitch_rad -= 0.04;
    at_goal.set_pose(o, g);
  }
  const Vec12 x_d = at_goal.state_x();
  const double e0 = (x_d - rig.state_x()).norm();
  double e = e0;
  for (std::uint64_t k = 0; k < 60; ++k) {
    const Vec12 x = rig.state_x();
    const auto out = plan.step(k, x, x_d, std::nullopt);
    EXPECT_EQ(out.tau_p2.norm(), 0.0);
    EXPECT_LE(out.tau_p.norm(), p.tau_max * (1 + 1e-12));
    rig.step(out.tau_p, p.gains.dt);
    e = (x_d - rig.state_x()).norm();
  }
  EXPECT_LT(e, 0.05 * e0) << "from " << e0;
  // Per block as well: positions in px and angles in rad.
  const Vec12 err = x_d - rig.state_x();
  EXPECT_LT(err.head<8>().cwiseAbs().maxCoeff(), 1.0);
  EXPECT_LT(err.tail<4>().cwiseAbs().maxCoeff(), 0.01);
}

TEST(Planning, CurrentAlphaJacobianMatchesTheSimulator) {
  const sim::RigConfig cfg = rig_config();
  sim::Rig rig(cfg);
  sim::SamplerConfig sc;
  sc.seed = 9;
  sim::ScenarioSampler sampler(cfg, sc);
  for (int i = 0; i < 20; ++i) {
    const sim::Scenario s = sampler.sample();
    rig.set_pose(0, s.start[0]);
    rig.set_pose(1, s.goal[1]);
    const sim::Truth t = rig.truth();
    for (int o = 0; o < 2; ++o) {
      const Eigen::Matrix2d J = regions::alpha_jacobian(t.J_u, t.cylinder[o].d);
      EXPECT_LT((J - t.J_alpha[o]).norm(), 1e-9 * (1 + t.J_alpha[o].norm())) << i << " " << o;
    }
  }
}

TEST(Planning, PredictedIntrusionPushesApartAndIsDeterministic) {
  sim::Rig rig(rig_config());
  regions::PlanningTeacher::Params p;
  p.gains = gains();
  regions::PlanningTeacher plan(calibration_of(rig), p);
  const Vec12 x = rig.state_x();
  regions::SummaryOut s;
  s.step = 3;
  s.members = 3;
  s.horizon = 3;
  const Eigen::Vector3d dir = Eigen::Vector3d(1, 2, -0.5).normalized();
  s.mean = {dir * 450, dir * 380, dir * 300};  // entering the region in two steps
  s.sigma = {2.0, 5.0, 40.0};
  const auto out = plan.step(3, x, x, s);
  EXPECT_LT(out.tau_p1.norm(), 1e-9);  // at the goal, at rest
  const Eigen::Vector3d rel = out.tau_p2.segment<3>(3) - out.tau_p2.segment<3>(0);
  EXPECT_GT(rel.dot(dir), 0.0);  // b moves away from a along s
  const auto again = plan.step(3, x, x, s);
  EXPECT_LT((again.tau_p - out.tau_p).norm(), 1e-12);
  // Far predictions: no predictive term.
  s.mean = {dir * 900, dir * 800, dir * 700};
  EXPECT_EQ(plan.step(4, x, x, s).tau_p2.norm(), 0.0);
  Vec12 bad = x;
  bad[3] = NAN;
  EXPECT_THROW(plan.step(5, bad, x, std::nullopt), std::invalid_argument);
}

// Eq. 19 on the planner that runs, in each of its saturation modes: |τ_p| <= τ_max, τ_p2 is
// eq. 17's drive of the summary's predictions, "joint" is sat(τ_p1 + τ_p2) (the paper's),
// "priority" keeps τ_p2 whole and gives τ_p1 what is left, and below the bound
// τ_p = τ_p1 + τ_p2.
TEST(Planning, EquationNineteenBoundsTheSumInEverySaturationMode) {
  sim::Rig rig(rig_config());
  const Calibration cal = calibration_of(rig);
  sim::Rig at_goal(rig_config());  // a far goal: an attraction far above τ_max
  for (int o = 0; o < 2; ++o) {
    sim::Pose g = rig.pose(o);
    g.position_um += Eigen::Vector3d(o ? -600 : 500, 400, o ? 300 : -200);
    at_goal.set_pose(o, g);
  }
  const Vec12 x = rig.state_x(), x_far = at_goal.state_x();
  regions::SummaryOut s;
  s.step = 0;
  s.members = 3;
  s.horizon = 3;
  const Eigen::Vector3d dir = Eigen::Vector3d(1, 2, -0.5).normalized();
  s.mean = {dir * 450, dir * 390, dir * 380};  // a predicted intrusion of 10 and 20 µm
  s.sigma = {2.0, 5.0, 40.0};
  regions::PlanningTeacher::Params p;
  p.gains = gains();
  control::PredictiveParams pp = p.gains.predictive_params({p.s_T, p.tau_max}, p.R_m);
  const Eigen::VectorXd tau_p2 =
      control::PredictiveRepulsion(pp).drive(regions::PlanningTeacher::predictions(s));
  ASSERT_GT(tau_p2.norm(), 0.0);
  p.tau_max = 2.0 * tau_p2.norm();  // τ_p2 fits, τ_p1 + τ_p2 does not
  for (const std::string& mode : regions::PlanningTeacher::Params::kSaturationValues) {
    p.saturation = mode;
    regions::PlanningTeacher plan(cal, p);
    const auto out = plan.step(0, x, x_far, s);
    EXPECT_TRUE(out.tau_p2.isApprox(tau_p2)) << mode;
    ASSERT_GT((out.tau_p1 + out.tau_p2).norm(), 2.0 * p.tau_max) << mode;
    EXPECT_LE(out.tau_p.norm(), p.tau_max * (1 + 1e-12)) << mode;
    if (mode == "joint") {
      EXPECT_NEAR(out.tau_p.norm(), p.tau_max, 1e-9 * p.tau_max);
      EXPECT_NEAR(out.tau_p.normalized().dot((out.tau_p1 + out.tau_p2).normalized()), 1.0, 1e-12);
    }
    if (mode == "priority") {
      const Eigen::VectorXd rest = out.tau_p - out.tau_p2;
      EXPECT_NEAR(rest.norm(), p.tau_max - tau_p2.norm(), 1e-9 * p.tau_max);
      EXPECT_NEAR(rest.normalized().dot(out.tau_p1.normalized()), 1.0, 1e-12);
    }
    // Half a pixel from the goal, nothing predicted: below the bound, τ_p = τ_p1 + τ_p2 = τ_p1.
    Vec12 x_near = x;
    x_near.head<8>().array() += 0.5;
    const auto small = plan.step(1, x, x_near, std::nullopt);
    EXPECT_GT(small.tau_p1.norm(), 0.0) << mode;
    EXPECT_EQ(small.tau_p2.norm(), 0.0) << mode;
    EXPECT_LT(small.tau_p.norm(), p.tau_max) << mode;
    EXPECT_TRUE(small.tau_p.isApprox(small.tau_p1 + small.tau_p2)) << mode;
  }
  p.tau_max = 0.0;
  EXPECT_THROW(regions::PlanningTeacher(cal, p), std::invalid_argument);
}

TEST(Planning, TangentialAttractionDropsOnlyTheApproachNearTheOther) {
  sim::Rig rig(rig_config());
  const Eigen::Vector3d dir = Eigen::Vector3d(1, 2, -0.5).normalized();  // ŝ = (p_b − p_a)/r
  const Eigen::Vector3d side = dir.cross(Eigen::Vector3d::UnitZ()).normalized();
  // Goal: a moves toward b along ŝ and sideways, b toward a along −ŝ.
  sim::Rig at_goal(rig_config());
  for (int o = 0; o < 2; ++o) {
    sim::Pose g = rig.pose(o);
    g.position_um += o == 0 ? Eigen::Vector3d(200 * dir + 150 * side) : Eigen::Vector3d(-200 * dir);
    at_goal.set_pose(o, g);
  }
  const Vec12 x = rig.state_x(), x_d = at_goal.state_x();
  regions::SummaryOut s;
  s.step = 0;
  s.members = 3;
  s.horizon = 3;
  s.sigma = {2.0, 5.0, 40.0};
  auto plan_with = [&](const std::string& mode, double r) {
    regions::PlanningTeacher::Params p;
    p.gains = gains();
    p.boundary_attraction = mode;
    regions::PlanningTeacher plan(calibration_of(rig), p);
    s.mean = {dir * r, dir * r, dir * r};
    return plan.step(0, x, x_d, s);
  };
  // Near (r̄ = 450 µm, within s_T + boundary_band_um = 500; no predicted intrusion yet).
  const auto full = plan_with("full", 450), tan = plan_with("tangential", 450);
  ASSERT_EQ(full.tau_p2.norm(), 0.0);
  EXPECT_GT(full.tau_p1.segment<3>(0).dot(dir), 1.0);    // full: a drives toward b
  EXPECT_LT(full.tau_p1.segment<3>(3).dot(dir), -1.0);   // and b toward a
  EXPECT_NEAR(tan.tau_p1.segment<3>(0).dot(dir), 0.0, 1e-9);  // tangential: neither does
  EXPECT_NEAR(tan.tau_p1.segment<3>(3).dot(dir), 0.0, 1e-9);
  // What is left is the full attraction's part across ŝ, and the rotations as they were.
  const auto across = [&](const Eigen::Vector3d& v) { return Eigen::Vector3d(v - v.dot(dir) * dir); };
  EXPECT_LT((tan.tau_p1.segment<3>(0) - across(full.tau_p1.segment<3>(0))).norm(), 1e-9);
  EXPECT_GT(tan.tau_p1.segment<3>(0).dot(side), 1.0);  // a still slides sideways to its goal
  EXPECT_LT((tan.tau_p1.segment<3>(3) - across(full.tau_p1.segment<3>(3))).norm(), 1e-9);
  EXPECT_LT((tan.tau_p1.tail<4>() - full.tau_p1.tail<4>()).norm(), 1e-12);
  // Far from the other (r̄ = 900 µm): the full attraction.
  EXPECT_LT((plan_with("tangential", 900).tau_p1 - plan_with("full", 900).tau_p1).norm(), 1e-12);
  // Bad values are refused.
  regions::PlanningTeacher::Params p;
  p.gains = gains();
  p.boundary_attraction = "sideways";
  EXPECT_THROW(regions::PlanningTeacher(calibration_of(rig), p), std::invalid_argument);
  p.boundary_attraction = "tangential";
  p.boundary_band_um = -1;
  EXPECT_THROW(regions::PlanningTeacher(calibration_of(rig), p), std::invalid_argument);
}

// ---------------------------------------------------------------- vh
TEST(HighVisualCortex, MatchesRigTruthOnExactFeatures) {
  const sim::RigConfig cfg = rig_config();
  sim::Rig rig(cfg);
  rig.set_closest_distance(sim::certified_closest_distance());
  const Calibration cal = calibration_of(rig);
  regions::HighVisualCortexTeacher vh(cal, {});
  sim::SamplerConfig sc;
  sc.seed = 5;
  sim::ScenarioSampler sampler(cfg, sc);
  sampler.set_closest_distance(sim::certified_closest_distance());
  double worst = 0.0;
  int n = 0;
  for (int i = 0; i < 30; ++i) {
    const sim::Scenario s = sampler.sample();
    for (double f : {0.0, 0.5, 1.0}) {
      rig.set_pose(0, sim::ScenarioSampler::interpolate(s.start[0], s.goal[0], f));
      rig.set_pose(1, sim::ScenarioSampler::interpolate(s.start[1], s.goal[1], f));
      const sim::Truth t = rig.truth();
      ASSERT_TRUE(t.closest);
      const auto est = vh.estimate(t.x);
      ASSERT_TRUE(est.valid) << est.reason;
      worst = std::max(worst, (est.s - t.closest->s).norm());
      EXPECT_EQ(est.overlap, t.closest->overlap);
      ++n;
    }
  }
  EXPECT_LT(worst, 1e-3) << n << " poses";
  Vec12 missing = rig.state_x();
  missing[0] = NAN;
  EXPECT_FALSE(vh.estimate(missing).valid);
  EXPECT_NE(message_of([&] {
              regions::HighVisualCortexTeacher::Params p;
              p.direction = "guess";
              (void)regions::HighVisualCortexTeacher(cal, p);
            }).find("direction must be one of [eq10, exact]"),
            std::string::npos);
}

// ---------------------------------------------------------------- v1
TEST(VisualCortex, FeaturesOfRenderedFramesMatchTruth) {
  // Separated poses (the default tips-facing pair, moved about): v1's job here is assembling x_t,
  // radii and validity from common/vision; the extractor's own accuracy is tested in tests/vision.
  const sim::RigConfig cfg = rig_config();
  sim::Rig rig(cfg);
  sim::Renderer renderer(cfg.render);
  regions::VisualCortexTeacher v1(calibration_of(rig), {});
  const std::array<sim::Pose, 2> initial{rig.pose(0), rig.pose(1)};
  const Eigen::Vector3d shifts[] = {{0, 0, 0}, {300, -200, 400}, {-400, 300, -300}};
  int valid = 0, total = 0;
  for (int i = 0; i < 3; ++i) {
    for (int o = 0; o < 2; ++o) {
      sim::Pose p = initial[o];
      p.position_um += shifts[i];
      p.pitch_rad = (o ? -0.1 : 0.15) * i;
      rig.set_pose(o, p);
    }
    v1.reset();
    const auto st = v1.step(renderer.render(rig, 0, 10 + i), renderer.render(rig, 1, 20 + i));
    const sim::Truth t = rig.truth();
    for (int o = 0; o < 2; ++o)
      for (int c = 0; c < 2; ++c) {
        ++total;
        if (!st.valid[2 * o + c]) continue;
        ++valid;
        EXPECT_NEAR(st.x[4 * o + 2 * c], t.x[4 * o + 2 * c], 1.0) << i;
        EXPECT_NEAR(st.x[4 * o + 2 * c + 1], t.x[4 * o + 2 * c + 1], 1.0) << i;
        EXPECT_LT(std::abs(std::remainder(st.x[8 + 2 * o + c] - t.x[8 + 2 * o + c],
                                          2 * std::numbers::pi)),
                  0.02)
            << i;
        EXPECT_NEAR(st.radius_px[2 * o + c], t.radius_px(o, c), 1.0) << i;
      }
  }
  EXPECT_EQ(valid, total);
  // An empty frame: nothing reliable, x held (NaN before anything was seen).
  v1.reset();
  const cv::Mat blank(rig.camera(0).height(), rig.camera(0).width(), CV_8UC1, cv::Scalar(200));
  const auto st = v1.step(blank, blank);
  EXPECT_FALSE(st.valid[0] || st.valid[1] || st.valid[2] || st.valid[3]);
  EXPECT_TRUE(std::isnan(st.x[0]));
  EXPECT_THROW(v1.step(cv::Mat(4, 4, CV_8UC1), blank), std::invalid_argument);
}

TEST(VisualCortex, UnreliableViewIsEstimatedNotFrozen) {
  const sim::RigConfig cfg = rig_config();
  sim::Rig rig(cfg);
  sim::Renderer renderer(cfg.render);
  regions::VisualCortexTeacher::Params p;
  p.hidden_motion = "velocity";  // an object that keeps moving unwatched
  regions::VisualCortexTeacher v1(calibration_of(rig), p);
  const cv::Mat blank(rig.camera(0).height(), rig.camera(0).width(), CV_8UC1, cv::Scalar(200));
  // Two steps of steady motion seen by both cameras, then camera 1 goes blind.
  sim::Drive tau = sim::Drive::Zero();
  tau[0] = 400;   // a along +x (camera 1's u)
  tau[5] = -300;  // b down
  rig.step(tau, 0.5);  // reach the commanded rate first (stage lag)
  for (int k = 0; k < 2; ++k) {
    const auto st = v1.step(renderer.render(rig, 0, k).clone(), renderer.render(rig, 1, k).clone());
    ASSERT_TRUE(st.all_valid());
    rig.step(tau, 0.05);
  }
  for (int k = 0; k < 3; ++k) {
    const auto st = v1.step(blank, renderer.render(rig, 1, 5 + k).clone());
    const sim::Truth t = rig.truth();
    EXPECT_FALSE(st.valid[0] || st.valid[2]);
    EXPECT_TRUE(st.valid[1] && st.valid[3]);
    // Height from camera 2 (exact relation of two horizontal cameras), u extrapolated.
    EXPECT_NEAR(st.x[1], t.x[1], 1.0);
    EXPECT_NEAR(st.x[5], t.x[5], 1.0);
    EXPECT_NEAR(st.x[0], t.x[0], 0.5);
    rig.step(tau, 0.05);
  }
}

// hidden_motion "other_view" (default): a view hidden while the controller has stopped the
// object's unseen motion stays where it is and follows what the other camera sees; "velocity"
// would carry it on at the speed it had when it was last seen.
TEST(VisualCortex, HiddenViewMovesAsTheOtherCameraSees) {
  const sim::RigConfig cfg = rig_config();
  const cv::Mat blank(sim::Rig(cfg).camera(0).height(), sim::Rig(cfg).camera(0).width(), CV_8UC1,
                      cv::Scalar(200));
  std::map<std::string, double> u_error, v_error;
  double coast = 0;
  for (const std::string mode : {"other_view", "velocity"}) {
    sim::Rig rig(cfg);
    sim::Renderer renderer(cfg.render);
    regions::VisualCortexTeacher::Params p;
    p.hidden_motion = mode;
    regions::VisualCortexTeacher v1(calibration_of(rig), p);
    sim::Drive tau = sim::Drive::Zero();
    tau[0] = 400;  // a along +x: camera 1's u, camera 2's view axis
    rig.step(tau, 0.5);
    double u_seen = 0;  // where camera 1 saw a last
    for (int k = 0; k < 2; ++k) {
      ASSERT_TRUE(v1.step(renderer.render(rig, 0, k).clone(), renderer.render(rig, 1, k).clone())
                      .all_valid());
      u_seen = rig.truth().x[0];
      rig.step(tau, 0.05);
    }
    // Camera 1 goes blind; a is stopped along x (it coasts a little: stage lag) and moves down
    // (along z, which camera 2 sees).
    tau.setZero();
    tau[2] = -300;
    sim::Truth t;
    regions::VisualState st;
    for (int k = 0; k < 12; ++k) {
      st = v1.step(blank, renderer.render(rig, 1, 5 + k).clone());
      ASSERT_FALSE(st.valid[0]);
      ASSERT_TRUE(st.valid[1]);
      t = rig.truth();
      EXPECT_NEAR(std::remainder(st.x[8] - t.x[8], 2 * std::numbers::pi), 0.0, 0.01)
          << mode << ": a does not rotate";
      rig.step(tau, 0.05);
    }
    coast = t.x[0] - u_seen;
    u_error[mode] = std::abs(st.x[0] - t.x[0]);
    v_error[mode] = std::abs(st.x[1] - t.x[1]);
  }
  // The coast after the last sight is unobservable; nothing else is missed.
  EXPECT_LT(u_error["other_view"], std::abs(coast) + 0.5);
  EXPECT_LT(v_error["other_view"], 1.0);
  EXPECT_GT(u_error["velocity"], 3 * u_error["other_view"]) << "the test shows no difference";
  std::cout << "u error after 12 hidden steps: other_view " << u_error["other_view"]
            << " px, velocity " << u_error["velocity"] << " px (coast " << coast << " px)\n";
}

TEST(Planning, ObjectSeenByOneCameraMovesOnlyWhereThatCameraSees) {
  sim::Rig rig(rig_config());
  regions::PlanningTeacher::Params p;
  p.gains = gains();  // blind_policy "observed" (default)
  p.hidden_partner = "ignore";  // b is seen by no camera: with "hold", a would get nothing
  const regions::Calibration cal = calibration_of(rig);
  regions::PlanningTeacher plan(cal, p);
  const Vec12 x = rig.state_x();
  Vec12 x_d = x;
  x_d.head<8>().array() += 20.0;
  x_d.tail<4>().array() += 0.1;
  // a is hidden in camera 1 (valid a1 false), seen in camera 2; b is seen by neither.
  const auto out = plan.step(0, x, x_d, std::nullopt, {false, true, false, false});
  const Eigen::Vector3d tau_a = out.tau_p1.segment<3>(0);
  const Eigen::Matrix<double, 2, 3> J2 = cal.J_u.block<2, 3>(2, 0);
  const Eigen::Vector3d unseen = J2.row(0).transpose().cross(J2.row(1).transpose()).normalized();
  ASSERT_GT(tau_a.norm(), 0.0);
  EXPECT_LT(std::abs(tau_a.dot(unseen)), 1e-9 * tau_a.norm()) << "moves along camera 2's view axis";
  const Eigen::Vector2d e2 = x_d.segment<2>(2) - x.segment<2>(2);
  EXPECT_GT((J2 * tau_a).dot(e2), 0.0) << "towards the goal in camera 2";
  EXPECT_EQ(out.tau_p1.segment<2>(6).norm(), 0.0) << "no rotation on one view's angle";
  EXPECT_EQ(out.tau_p1.segment<3>(3).norm(), 0.0) << "b is seen by no camera";
  EXPECT_EQ(out.tau_p1.segment<2>(8).norm(), 0.0);
  EXPECT_TRUE(plan.suspended()[1]);
  EXPECT_FALSE(plan.suspended()[0]);
  p.blind_policy = "peek";
  EXPECT_THROW(plan.set_params(p), std::invalid_argument);
}

// The other object's position is v1's held estimate while no camera sees it: attraction past it
// could drive an object into it with a distance that does not fall (docs/snn.md, episode 3). So
// an object gets no attraction while the other is seen by no camera; the repulsion still acts.
TEST(Planning, AnObjectGetsNoAttractionWhileTheOtherIsSeenByNoCamera) {
  sim::Rig rig(rig_config());
  regions::PlanningTeacher::Params p;
  p.gains = gains();  // hidden_partner "hold" (default)
  regions::PlanningTeacher plan(calibration_of(rig), p);
  const Vec12 x = rig.state_x();
  Vec12 x_d = x;
  x_d.head<8>().array() += 20.0;
  x_d.tail<4>().array() += 0.1;
  regions::SummaryOut summary;  // predicted inside s_T: the repulsion acts
  summary.members = 3;
  summary.horizon = 1;
  summary.mean = {Eigen::Vector3d(0.0, 0.0, 300.0)};
  summary.sigma = {5.0};
  const std::array<bool, 4> a_unseen{false, false, true, true};
  const auto held = plan.step(0, x, x_d, summary, a_unseen);
  EXPECT_EQ(held.tau_p1.norm(), 0.0) << "a unseen, b attracted past it";
  EXPECT_TRUE(plan.suspended()[0]);
  EXPECT_TRUE(plan.suspended()[1]);
  EXPECT_GT(held.tau_p2.segment<3>(3).norm(), 0.0) << "the repulsion still acts";
  EXPECT_GT(held.tau_p.segment<3>(3).norm(), 0.0);
  // Seen again: b is attracted; with "ignore", b is attracted while a is unseen.
  EXPECT_GT(plan.step(1, x, x_d, summary, {true, true, true, true}).tau_p1.segment<3>(3).norm(), 0.0);
  p.hidden_partner = "ignore";
  plan.set_params(p);
  const auto ignored = plan.step(2, x, x_d, summary, a_unseen);
  EXPECT_GT(ignored.tau_p1.segment<3>(3).norm(), 0.0);
  EXPECT_EQ(ignored.tau_p1.segment<3>(0).norm(), 0.0) << "a itself is blind";
  EXPECT_FALSE(plan.suspended()[1]);
  // Far apart (r̄ beyond s_T + hidden_partner_band_um), b is attracted while a is unseen.
  p.hidden_partner = "hold";
  plan.set_params(p);
  regions::SummaryOut far = summary;
  far.mean = {Eigen::Vector3d(0.0, 0.0, p.s_T + p.hidden_partner_band_um + 50.0)};
  EXPECT_GT(plan.step(3, x, x_d, far, a_unseen).tau_p1.segment<3>(3).norm(), 0.0);
  EXPECT_FALSE(plan.suspended()[1]);
  p.hidden_partner = "wait";
  EXPECT_THROW(plan.set_params(p), std::invalid_argument);
}

TEST(Planning, BlindObjectGetsNoAttraction) {
  sim::Rig rig(rig_config());
  regions::PlanningTeacher::Params p;
  p.gains = gains();
  p.max_blind_steps = 2;
  p.blind_policy = "suspend";
  regions::PlanningTeacher plan(calibration_of(rig), p);
  const Vec12 x = rig.state_x();
  Vec12 x_d = x;
  x_d.head<8>().array() += 20.0;
  const std::array<bool, 4> a_blind{false, true, true, true};
  for (std::uint64_t k = 0; k < 5; ++k) {
    const auto out = plan.step(k, x, x_d, std::nullopt, a_blind);
    const bool suspended = k >= 2;  // blind for more than 2 steps
    EXPECT_EQ(plan.suspended()[0], suspended) << k;
    EXPECT_FALSE(plan.suspended()[1]);
    EXPECT_EQ(out.tau_p1.segment<3>(0).norm() == 0.0, suspended) << k;
    EXPECT_GT(out.tau_p1.segment<3>(3).norm(), 0.0);
  }
  EXPECT_FALSE(plan.suspended()[0] && plan.step(5, x, x_d, std::nullopt).tau_p1.norm() == 0.0);
}

// A blind stall (both objects seen by no camera: nothing would move again) is broken by a
// retreat for retreat_steps steps along the direction both cameras see (vertical here), away
// from each other as s̄ says; then attraction again; at most max_retreats in a row.
TEST(Planning, BlindStallRetreatsWhereBothCamerasSee) {
  sim::Rig rig(rig_config());
  regions::PlanningTeacher::Params p;
  p.gains = gains();  // blind_policy "observed"
  p.stall_steps = 3;
  p.retreat_steps = 2;
  p.retreat_drive = 400.0;
  p.retreat_along = "both_views";
  regions::PlanningTeacher plan(calibration_of(rig), p);
  const Vec12 x = rig.state_x();
  Vec12 x_d = x;
  x_d.head<8>().array() += 20.0;
  regions::SummaryOut summary;
  summary.members = 3;
  summary.horizon = 1;
  summary.mean = {Eigen::Vector3d(600.0, 0.0, 800.0)};  // s̄ = p_b − p_a, r̄ = 1000 µm (> s_T)
  summary.sigma = {5.0};
  const std::array<bool, 4> unseen{false, false, false, false}, seen{true, true, true, true};
  const Eigen::Vector3d s_hat = summary.mean[0].normalized();
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();  // the rig's cameras both look horizontally
  for (std::uint64_t k = 0; k < 3; ++k) {  // 1..3 steps unseen: held still
    const auto out = plan.step(k, x, x_d, summary, unseen);
    EXPECT_FALSE(plan.retreating()) << k;
    EXPECT_EQ(out.tau_p1.norm(), 0.0) << k;
  }
  for (std::uint64_t k = 3; k < 5; ++k) {  // 4 steps unseen: retreat, 2 steps, seen or not
    const auto out = plan.step(k, x, x_d, summary, k == 3 ? unseen : seen);
    EXPECT_TRUE(plan.retreating()) << k;
    const Eigen::Vector3d ta = out.tau_p1.segment<3>(0), tb = out.tau_p1.segment<3>(3);
    EXPECT_NEAR(ta.norm(), 400.0, 1e-9);
    EXPECT_NEAR((tb - ta).dot(up), 800.0, 1e-6) << "b up, a down: s̄ points up";
    EXPECT_GT((tb - ta).dot(s_hat), 0.0) << "r grows";
    EXPECT_NEAR((tb + ta).norm(), 0.0, 1e-9);
    EXPECT_EQ(out.tau_p1.tail<4>().norm(), 0.0) << "no rotation while retreating";
    // A re-published step is answered the same.
    EXPECT_TRUE(plan.step(k, x, x_d, summary, k == 3 ? unseen : seen).tau_p1.isApprox(out.tau_p1));
  }
  const auto after = plan.step(5, x, x_d, summary, seen);
  EXPECT_FALSE(plan.retreating());
  const Eigen::Matrix<double, 4, 3> J = calibration_of(rig).J_u;
  const Eigen::Vector4d e_a = x_d.segment<4>(0) - x.segment<4>(0);
  EXPECT_GT((J * after.tau_p1.segment<3>(0)).dot(e_a), 0.0) << "attraction towards the goal again";
  // retreat_along "s": along ŝ itself.
  {
    auto q = p;
    q.retreat_along = "s";
    regions::PlanningTeacher along_s(calibration_of(rig), q);
    control::PlannerOutput last;
    for (std::uint64_t k = 0; k < 4; ++k) last = along_s.step(k, x, x_d, summary, unseen);
    ASSERT_TRUE(along_s.retreating());
    EXPECT_NEAR((last.tau_p1.segment<3>(3) - last.tau_p1.segment<3>(0)).dot(s_hat), 800.0, 1e-6);
    q.retreat_along = "sideways";
    EXPECT_THROW(along_s.set_params(q), std::invalid_argument);
  }
  // Unseen again: the next stall is counted from the end of the retreat; with max_retreats 1,
  // no second retreat until both objects were seen again.
  p.max_retreats = 1;
  regions::PlanningTeacher once(calibration_of(rig), p);
  int retreats = 0;
  for (std::uint64_t k = 0; k < 40; ++k) {
    once.step(k, x, x_d, summary, unseen);
    retreats += once.retreating();
  }
  EXPECT_EQ(retreats, 2) << "one retreat of retreat_steps";
  once.step(40, x, x_d, summary, seen);
  for (std::uint64_t k = 41; k < 46; ++k) once.step(k, x, x_d, summary, unseen);
  EXPECT_TRUE(once.retreating()) << "seen again: a new stall may retreat";
  // stall_steps 0: never.
  p.stall_steps = 0;
  regions::PlanningTeacher never(calibration_of(rig), p);
  for (std::uint64_t k = 0; k < 20; ++k) never.step(k, x, x_d, summary, unseen);
  EXPECT_FALSE(never.retreating());
  p.retreat_steps = 0;
  EXPECT_THROW(never.set_params(p), std::invalid_argument);
}
