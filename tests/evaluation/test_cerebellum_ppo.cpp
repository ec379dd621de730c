// PPO fine-tuning of the cerebellum (evaluation/cerebellum_ppo.hpp, snn/ppo.hpp) on tiny actors
// and a few episodes: the policy gradient's sign, determinism for a seed, resume, the network
// policy being the snn backend, and a few iterations raising the mean return.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>
#include <cstdio>
#include <filesystem>
#include <string>

#include "neuroservo/evaluation/cerebellum_ppo.hpp"
#include "neuroservo/evaluation/config.hpp"
#include "neuroservo/regions/cerebellum_snn.hpp"
#include "../support/tiny_nets.hpp"
#include "neuroservo/snn/description.hpp"
#include "neuroservo/snn/model_file.hpp"

namespace fs = std::filesystem;
using namespace neuroservo;

namespace {

const std::string kSource = NEUROSERVO_SOURCE_DIR;

// The cerebellum layout at T = 10 with small layers (tests/support/tiny_nets.hpp), four neurons a
// push-pull population: the policy tests' thresholds rest on that resolution.
const std::string kTiny = neuroservo::testing::tiny_cerebellum("cerebellum_ppo_tiny", 4);

snn::Network tiny_net() {
  const std::string path = (fs::temp_directory_path() / "cerebellum_ppo_tiny.yaml").string();
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fputs(kTiny.c_str(), f);
    std::fclose(f);
  }
  snn::Network net(snn::load_description(path));
  regions::CerebellumCoding::check(net.description(), path);
  return net;
}

evaluation::PpoWorld world() {
  const auto dep = evaluation::load_deployment(evaluation::LoopFiles::under(kSource));
  evaluation::PpoWorld w;
  w.loop = dep.loop;
  w.loop.record_trace = false;
  w.scenario = dep.scenario;
  w.task = dep.loop.task;
  w.dt = dep.loop.gains.dt;
  return w;
}

evaluation::CerebellumPpoOptions axis_options(long episodes) {
  evaluation::CerebellumPpoOptions o;
  o.env = evaluation::PpoEnv::axis;
  o.episodes = episodes;
  o.episodes_per_iteration = 8;
  o.max_steps = 20;
  o.eval_episodes = 24;
  o.ppo.minibatch = 32;
  o.ppo.actor_lr = 2e-3;
  o.ppo.init_std = 150;
  return o;
}

std::string tmp(const std::string& name) { return (fs::temp_directory_path() / name).string(); }

}  // namespace

TEST(CerebellumPpo, PolicyGradientMovesTheMeanTowardsAGoodActionAndAwayFromABadOne) {
  // One state, one action above the network's mean: with a positive advantage the update must
  // raise the decoded τ̃_x towards it, with a negative one lower it.
  for (const double sign : {+1.0, -1.0}) {
    snn::Network net = tiny_net();
    snn::Mlp critic(8, {4}, 1);
    snn::PpoParams p;
    p.epochs = 3;
    p.minibatch = 16;
    p.actor_lr = 3e-3;
    regions::CerebellumRule rule(400.0);
    const snn::Raster in =
        net.encode_input(rule.inputs(net.description(), Eigen::Vector3d(150.0, 60.0, -40.0)));
    auto mean_x = [&] {
      auto ws = net.make_workspace();
      const snn::Matrix c = net.forward_counts({in}, 0, 1, *ws);
      const auto v = net.decode_output(c.col(0));
      return v[0] - v[1];
    };
    // μ_x = plus − minus through the cerebellum's own map.
    Eigen::MatrixXd M = Eigen::MatrixXd::Zero(3, 12);
    for (int i = 0; i < 3; ++i) M(i, 2 * i) = 1, M(i, 2 * i + 1) = -1;
    snn::PpoLearner learner(net, M, Eigen::VectorXd::Zero(12), critic, p);
    const double before = mean_x();
    snn::PpoBatch b;
    const int n = 16;
    b.actions = Eigen::MatrixXd::Zero(3, n);
    b.critic_inputs = Eigen::MatrixXd::Zero(8, n);
    b.aux_targets = Eigen::MatrixXd::Zero(12, n);
    b.advantages.resize(n);
    b.returns = Eigen::VectorXd::Zero(n);
    for (int i = 0; i < n; ++i) {
      b.inputs.push_back(in);
      // Half the samples 150 µm/s above the mean, half as far below; the advantage favours
      // (sign +1) or disfavours (−1) the upper ones.
      const bool up = i % 2 == 0;
      b.actions(0, i) = before + (up ? 150.0 : -150.0);
      b.advantages[i] = (up ? 1.0 : -1.0) * sign;
    }
    learner.update(b, 3);
    const double after = mean_x();
    if (sign > 0)
      EXPECT_GT(after, before) << "a good action above the mean must raise it";
    else
      EXPECT_LT(after, before) << "a bad action above the mean must lower it";
  }
}

TEST(CerebellumPpo, DeterministicForASeed) {
  const auto w = world();
  const auto o = axis_options(16);
  snn::Network a = tiny_net(), b = tiny_net(), c = tiny_net();
  const auto ha = evaluation::fine_tune_cerebellum(a, w, o, "", false);
  auto o1 = o;
  o1.threads = 1;  // the thread count never changes a result
  o1.ppo.threads = 1;
  const auto hb = evaluation::fine_tune_cerebellum(b, w, o1, "", false);
  ASSERT_EQ(ha.size(), 2u);
  EXPECT_TRUE(a.parameters() == b.parameters());
  EXPECT_FALSE(a.parameters() == tiny_net().parameters()) << "PPO changed nothing";
  auto o2 = o;
  o2.seed = 7;
  evaluation::fine_tune_cerebellum(c, w, o2, "", false);
  EXPECT_FALSE(a.parameters() == c.parameters()) << "another seed gave the same model";
}

TEST(CerebellumPpo, ResumeGivesTheModelOfAnUninterruptedRun) {
  const auto w = world();
  const std::string ck_a = tmp("ppo_resume_a.ckpt"), ck_b = tmp("ppo_resume_b.ckpt");
  fs::remove(ck_a);
  fs::remove(ck_b);
  snn::Network whole = tiny_net(), part = tiny_net();
  evaluation::fine_tune_cerebellum(whole, w, axis_options(24), ck_a, false);
  // Interrupted after the first iteration: a run of 8 episodes, then resumed to 24.
  evaluation::fine_tune_cerebellum(part, w, axis_options(8), ck_b, false);
  snn::Network resumed = tiny_net();  // a fresh process: the checkpoint holds everything
  std::vector<long> seen;
  const auto h = evaluation::fine_tune_cerebellum(
      resumed, w, axis_options(24), ck_b, true,
      [&](const evaluation::PpoIterationReport& r) { seen.push_back(r.iteration); });
  EXPECT_EQ(seen, (std::vector<long>{1, 2, 3}));
  EXPECT_EQ(h.front().seconds, 0.0) << "iteration 1 comes from the checkpoint";
  EXPECT_TRUE(resumed.parameters() == whole.parameters());
  // A checkpoint of other options is refused, naming the option.
  auto other = axis_options(24);
  other.ppo.clip = 0.3;
  snn::Network x = tiny_net();
  try {
    evaluation::fine_tune_cerebellum(x, w, other, ck_b, true);
    FAIL() << "resumed another run's checkpoint";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("clip"), std::string::npos) << e.what();
  }
}

TEST(CerebellumPpo, TheNetworkPolicyIsTheSnnBackend) {
  // The deterministic policy PPO evaluates is CerebellumSnn on the same model: same activity and
  // torque at every step of an intrusion, through its memory rule.
  const auto w = world();
  snn::Network net = tiny_net();
  snn::Provenance prov;
  prov.metrics["s_T_um"] = 400.0;
  const std::string path = tmp("ppo_policy_tiny.nsm");
  snn::save_model(path, net, prov);
  regions::CerebellumSnn snn(path);
  const evaluation::PpoPolicy policy = evaluation::network_policy(net, 400.0)();
  evaluation::PpoObservation ob;
  int active = 0;
  for (int k = 0; k < 30; ++k) {
    ob.s = Eigen::Vector3d(420.0 - 12.0 * k, 30.0 + 2.0 * k, -25.0);
    ob.valid = true;
    const auto d = policy(ob);
    const auto out = snn.step(std::uint64_t(k), ob.s, true);
    ASSERT_EQ(d.active, out.active) << "step " << k;
    EXPECT_TRUE(d.tau_tilde.isApprox(out.tau_tilde) || (d.tau_tilde - out.tau_tilde).norm() < 1e-9)
        << "step " << k;
    active += d.active ? 1 : 0;
  }
  EXPECT_GT(active, 10);
}

TEST(CerebellumPpo, LearnsTheBestActionOfEachStateOfAContextualBandit) {
  // Two states, each with its own best action (τ̃_x = +300 and −300 µm/s), one-step episodes,
  // reward −((a_x − a*)/100)²: PPO's updates (sampled actions, critic, advantages, clipped
  // ratio, σ) must bring each state's mean near its best action. A wrong sign anywhere in the
  // chain drives the means away instead.
  snn::Network net = tiny_net();
  snn::Mlp critic(2, {8}, 3);
  snn::PpoParams p;
  p.minibatch = 32;
  p.actor_lr = 1e-3;
  p.critic_lr = 1e-2;
  p.init_std = 150;
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(3, 12);
  for (int i = 0; i < 3; ++i) M(i, 2 * i) = 1, M(i, 2 * i + 1) = -1;
  snn::PpoLearner learner(net, M, Eigen::VectorXd::Zero(12), critic, p);
  regions::CerebellumRule rule_a(400.0), rule_b(400.0);
  const std::vector<snn::Raster> in{
      net.encode_input(rule_a.inputs(net.description(), Eigen::Vector3d(200.0, 50.0, 30.0))),
      net.encode_input(rule_b.inputs(net.description(), Eigen::Vector3d(-120.0, -180.0, 60.0)))};
  const double best[2] = {300.0, -300.0};
  auto means = [&] {
    auto ws = net.make_workspace();
    const snn::Matrix c = net.forward_counts(in, 0, 2, *ws);
    return std::array<Eigen::VectorXd, 2>{learner.mean(net.decode_output(c.col(0))),
                                          learner.mean(net.decode_output(c.col(1)))};
  };
  auto error = [&] {
    const auto mu = means();
    return std::abs(mu[0][0] - best[0]) + std::abs(mu[1][0] - best[1]);
  };
  const double before = error();
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n01;
  for (int it = 0; it < 40; ++it) {
    const auto mu = means();
    const Eigen::VectorXd sd = learner.std_dev();
    const int n = 32;
    snn::PpoBatch b;
    b.actions.resize(3, n);
    b.critic_inputs = Eigen::MatrixXd::Zero(2, n);
    b.aux_targets = Eigen::MatrixXd::Zero(12, n);
    b.advantages.resize(n);
    b.returns.resize(n);
    Eigen::VectorXd rewards(n);
    for (int i = 0; i < n; ++i) {
      const int c = i % 2;
      b.inputs.push_back(in[size_t(c)]);
      for (int j = 0; j < 3; ++j) b.actions(j, i) = mu[size_t(c)][j] + sd[j] * n01(rng);
      b.critic_inputs(c, i) = 1.0;
      const double e = (b.actions(0, i) - best[c]) / 100.0;
      rewards[i] = -e * e;
    }
    const Eigen::VectorXd v = critic.forward(b.critic_inputs);
    for (int i = 0; i < n; ++i) {
      const auto [adv, ret] = snn::gae(rewards.segment(i, 1), v.segment(i, 1), 0.0, 0.95, 0.95);
      b.advantages[i] = adv[0];
      b.returns[i] = ret[0];
    }
    learner.update(b, std::uint64_t(it));
  }
  const double after = error();
  std::printf("sum |mu_x - best|: before %.1f after %.1f um/s\n", before, after);
  EXPECT_LT(after, 0.5 * before);
  EXPECT_LT(after, 200.0);
}

TEST(CerebellumPpo, AFewIterationsRaiseTheMeanReturnOnHeldOutIntrusions) {
  // The whole run on the axis model's intrusions, from a tiny actor whose torque populations
  // start nearly silent (the pair drifts on into s_T): the held-out mean return must rise.
  // (A smoke test of the pipeline: from so poor a start even a wrong-signed update raised it in
  // a trial; the two tests above are the ones a sign error fails.)
  const auto w = world();
  auto o = axis_options(192);
  o.memory_weight = 0;
  o.ppo.actor_lr = 1e-3;
  snn::Network net = tiny_net();
  snn::Vector p = net.parameters();
  const auto& dcn = net.nodes()[size_t(net.description().index_of("dcn"))];
  p.segment(dcn.bias_offset, dcn.n).setConstant(-0.3f);
  net.set_parameters(p);
  const auto before = evaluation::evaluate_ppo("before", w, o, evaluation::network_policy(net, 400));
  evaluation::fine_tune_cerebellum(net, w, o, "", false);
  const auto after = evaluation::evaluate_ppo("after", w, o, evaluation::network_policy(net, 400));
  std::printf("mean return before %.4f after %.4f (past entry %.1f -> %.1f um)\n",
              before.mean_return, after.mean_return, before.mean_deeper, after.mean_deeper);
  EXPECT_GT(after.mean_return, before.mean_return);
}

TEST(CerebellumPpo, OptionsAreChecked) {
  auto o = axis_options(8);
  o.eval_seed = o.seed;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = axis_options(8);
  o.ppo.clip = 1.5;
  try {
    o.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("clip"), std::string::npos) << e.what();
  }
}
