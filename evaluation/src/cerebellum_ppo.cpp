#include "neuroservo/evaluation/cerebellum_ppo.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>
#include <thread>

#include <neuroservo/control/saturation.hpp>
#include <neuroservo/control/tuning.hpp>
#include <neuroservo/regions/cerebellum.hpp>
#include <neuroservo/regions/cerebellum_snn.hpp>
#include <neuroservo/sim/truth_distance.hpp>

namespace neuroservo::evaluation {

using nlohmann::json;

// ---- options ----------------------------------------------------------------------------------

const io::Table<CerebellumPpoOptions>& CerebellumPpoOptions::table() {
  using O = CerebellumPpoOptions;
  static const io::Table<O> t{
      "ppo",
      {{&O::env, {"env", kPpoEnvs, "where the episodes come from: loop or axis"}},
       {&O::episodes, {"episodes", io::at_least(1), "", "training episodes in all"}},
       {&O::episodes_per_iteration,
        {"episodes_per_iteration", io::in(1, 4096), "", "episodes a PPO iteration collects"}},
       {&O::max_steps, {"max_steps", io::in(1, 1000), "", "acting steps before an episode is cut"}},
       {&O::gamma_c, {"gamma_c", io::non_negative(), "s²", "torque weight of eq. 7"}},
       {&O::memory_weight,
        {"memory_weight", io::non_negative(), "", "weight of the s~ auxiliary loss"}},
       {&O::eval_episodes, {"eval_episodes", io::in(1, 100000), "", "held-out episodes"}},
       {&O::threads, {"threads", io::in(1, 64), "", "rollout threads"}}}};
  return t;
}

void CerebellumPpoOptions::validate() const {
  table().check(*this);
  ppo.validate();
  if (eval_seed == seed)
    throw std::invalid_argument("ppo.eval_seed must differ from ppo.seed (" +
                                std::to_string(seed) + "): the held-out episodes are never "
                                "trained on");
}

json CerebellumPpoOptions::identity() const {
  const snn::PpoParams& p = ppo;
  return {{"env", kPpoEnvs[size_t(env)]},   {"episodes_per_iteration", episodes_per_iteration},
          {"max_steps", max_steps},         {"gamma_c", gamma_c},
          {"memory_weight", memory_weight}, {"seed", seed},
          {"gamma", p.gamma},               {"lambda", p.lambda},
          {"clip", p.clip},                 {"epochs", p.epochs},
          {"minibatch", p.minibatch},       {"actor_lr", p.actor_lr},
          {"critic_lr", p.critic_lr},       {"init_std", p.init_std},
          {"min_std", p.min_std},           {"entropy", p.entropy},
          {"critic_hidden", p.critic_hidden}, {"chunks", p.chunks}};
}

namespace {

// Streams: training episodes (world, noise), minibatches, the critic's init; held-out episodes.
constexpr std::uint64_t kTrainWorld = 11, kTrainNoise = 12, kShuffle = 13, kCritic = 14,
                        kEvalWorld = 21;

std::uint64_t mix(std::uint64_t seed, std::uint64_t salt, std::uint64_t index) {
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ull ^ (salt + 0x632BE59BD9B4E019ull) * 0xBF58476D1CE4E5B9ull;
  z ^= (index + 1) * 0x94D049BB133111EBull;
  for (int i = 0; i < 2; ++i) {
    z ^= z >> 30;
    z *= 0xBF58476D1CE4E5B9ull;
    z ^= z >> 27;
    z *= 0x94D049BB133111EBull;
    z ^= z >> 31;
  }
  return z;
}

/// One episode's world: observe s_t, step with τ_r.
class World {
 public:
  virtual ~World() = default;
  struct Obs {
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    double r = 0;
    bool valid = false, contact = false;
    /// The world cannot go on (loop: an axis along a view axis, where the image angle and the
    /// planner's Jacobian are undefined); the other fields are the last step's.
    bool ended = false;
  };
  virtual Obs observe() = 0;
  virtual void step(const task::Drive& tau_r) = 0;
  virtual int limit() const = 0;  ///< steps at most
};

class AxisWorld final : public World {
 public:
  AxisWorld(const PpoWorld& w, const CerebellumPpoOptions& o, std::uint64_t seed) : w_(w), o_(o) {
    control::RepulsionTuningOptions io;
    io.seed = seed;
    io.episodes = 1;
    io.s_T = w.task.s_T;
    io.dt = w.dt;
    io.tau_max = w.task.tau_max;
    const control::IntrusionEpisode ep = control::random_intrusions(io).at(0);
    for (int i = 0; i < 3; ++i) {
      ax_[i] = {ep.p_a(i), ep.v_a(i)};
      ax_[3 + i] = {ep.p_b(i), ep.v_b(i)};
    }
  }
  Obs observe() override {
    Obs ob;
    ob.s = Eigen::Vector3d(ax_[3].q - ax_[0].q, ax_[4].q - ax_[1].q, ax_[5].q - ax_[2].q);
    ob.r = ob.s.norm();
    ob.valid = true;
    ob.contact = ob.r < 1.0;
    return ob;
  }
  void step(const task::Drive& tau_r) override {
    const Eigen::VectorXd tau = control::saturate_norm(Eigen::VectorXd(tau_r), w_.task.tau_max);
    for (int i = 0; i < 6; ++i) ax_[i] = control::step_axis(w_.axis, ax_[i], tau(i), w_.dt);
  }
  int limit() const override { return o_.max_steps + 1; }

 private:
  const PpoWorld& w_;
  const CerebellumPpoOptions& o_;
  control::AxisState ax_[6];
};

class LoopWorld final : public World {
 public:
  LoopWorld(const PpoWorld& w, std::uint64_t seed)
      : w_(w), loop_(w.loop, Controller::attraction_cerebellum, Perception::truth) {
    sim::SamplerConfig sc = w.scenario;
    sc.seed = seed;
    sc.crossing_fraction = 1.0;
    sim::ScenarioSampler sampler(w.loop.rig, sc);
    sampler.set_closest_distance(sim::certified_closest_distance());
    loop_.start(sampler.sample());
  }
  Obs observe() override {
    const LoopStep* step = nullptr;
    try {
      step = &loop_.decide();
    } catch (const std::invalid_argument&) {  // e.g. alpha_jacobian: axis along a view axis
      last_.ended = true;
      return last_;
    }
    const LoopStep& st = *step;
    tau_plan_ = st.tau_plan;
    Obs& ob = last_;
    ob = Obs{};
    ob.valid = st.distance.valid && st.distance.s.allFinite();
    if (st.truth.closest) {
      ob.r = st.truth.closest->r;
      ob.contact = st.truth.closest->overlap || st.truth.closest->r <= 0.0;
    }
    if (ob.valid) ob.s = st.distance.s;
    return ob;
  }
  void step(const task::Drive& tau_r) override { loop_.advance_with(tau_plan_ + tau_r); }
  int limit() const override { return w_.loop.episode.max_steps; }

 private:
  const PpoWorld& w_;
  InProcessLoop loop_;
  task::Drive tau_plan_ = task::Drive::zero();
  Obs last_;
};

std::unique_ptr<World> make_world(const PpoWorld& w, const CerebellumPpoOptions& o,
                                  std::uint64_t seed) {
  if (o.env == PpoEnv::axis) return std::make_unique<AxisWorld>(w, o, seed);
  return std::make_unique<LoopWorld>(w, seed);
}

task::Drive bounded_repulsion(const Eigen::Vector3d& tau_tilde, double tau_max) {
  return task::Drive(
      control::saturate_norm(Eigen::VectorXd(task::Drive::repulsion(tau_tilde)), tau_max));
}

}  // namespace

double PpoEpisode::ret() const {
  double s = 0;
  for (double r : rewards) s += r;
  return s;
}

namespace {

/// An episode being scored: the truth of every step from the first acting one, and the
/// reward of each acting step once the next step's distance is known.
struct Scorer {
  PpoEpisode ep;
  double s_T;
  double pending = -1;  ///< the torque cost γ_c |τ_r|² of the last acting step, awaiting r_{t+1}

  void start(const World::Obs& x) {
    ep.intruded = true;
    ep.r_min = ep.r_start = x.r;
    score(x);
  }
  void score(const World::Obs& x) {
    ep.r_min = std::min(ep.r_min, x.r);
    ep.steps_inside += x.r <= s_T ? 1 : 0;
    ep.collision_steps += x.contact ? 1 : 0;
  }
  /// r_{t+1} arrived: the last acting step's reward (eq. 7, scaled by 1/s_T²).
  void reward(const World::Obs& next) {
    if (pending < 0) return;
    const double depth = std::max(0.0, s_T - next.r);
    ep.rewards.push_back(-(depth * depth + pending) / (s_T * s_T));
    pending = -1;
  }
  void cut(const World::Obs& x, const Eigen::Vector3d& s_last) {
    ep.cut = true;
    ep.s_end = x.s;
    ep.s_end_prev = s_last;
  }
};

}  // namespace

PpoEpisode run_ppo_episode(const PpoWorld& w, const CerebellumPpoOptions& o, std::uint64_t seed,
                           std::uint64_t salt, long index, const PpoPolicy& policy) {
  const std::unique_ptr<World> world = make_world(w, o, mix(seed, salt, std::uint64_t(index)));
  Scorer sc{{}, w.task.s_T};
  PpoEpisode& ep = sc.ep;
  PpoObservation ob;
  World::Obs now = world->observe();
  for (int k = 0; k < world->limit() && !now.ended; ++k) {
    sc.reward(now);
    if (ep.intruded) sc.score(now);
    if (ep.intruded && ob.acting_step == o.max_steps) {
      sc.cut(now, ob.s);
      break;
    }
    ob.s_prev = ob.valid ? ob.s : now.s;
    ob.s = now.s;
    ob.valid = now.valid;
    const PpoDecision d = policy(ob);
    if (!ep.intruded && d.active) sc.start(now);
    if (ep.intruded && !d.active) break;  // the intrusion is over: terminal
    task::Drive tau_r = task::Drive::zero();
    if (d.active) {
      tau_r = bounded_repulsion(d.tau_tilde, w.task.tau_max);
      sc.pending = o.gamma_c * tau_r.squaredNorm();
      ++ob.acting_step;
    }
    world->step(tau_r);
    now = world->observe();
  }
  ep.aborted = now.ended;
  if (sc.pending >= 0) {  // the world's step limit, or the loop could not go on: cut
    sc.reward(now);  // ended: `now` is the last step's, already scored
    if (!now.ended) sc.score(now);
    sc.cut(now, ob.s);
  }
  ep.depth = ep.intruded ? std::max(0.0, sc.s_T - ep.r_min) : 0.0;
  return ep;
}

// ---- policies ---------------------------------------------------------------------------------

namespace {

/// The network inside CerebellumSnn's rule; with `noise`, actions drawn around its mean and
/// every acting step kept as a sample.
class Actor {
 public:
  struct Sample {
    snn::Raster input;
    Eigen::Vector3d action, s, s_prev;
    int acting_step = 0;
  };
  Actor(const snn::Network& net, double s_T, const Eigen::VectorXd* std_dev, std::uint64_t seed)
      : net_(net), session_(net), rule_(s_T), std_(std_dev), rng_(seed),
        gate_(net.description().index_of("gate")) {}

  PpoDecision operator()(const PpoObservation& ob) {
    PpoDecision d;
    if (!ob.valid) return d;
    snn::Raster in = net_.encode_input(rule_.inputs(net_.description(), ob.s));
    session_.run(in);
    const auto out = regions::CerebellumCoding::decode(session_.decoded());
    d.active = session_.stats()[size_t(gate_)].spikes < net_.steps();
    rule_.update(d.active, out.s_tilde);
    if (!d.active) return d;
    d.tau_tilde = out.tau_tilde;
    if (std_) {
      std::normal_distribution<double> n01;
      for (int i = 0; i < 3; ++i) d.tau_tilde(i) += (*std_)(i) * n01(rng_);
      samples.push_back({std::move(in), d.tau_tilde, ob.s, ob.s_prev, ob.acting_step});
    }
    return d;
  }
  std::vector<Sample> samples;

 private:
  const snn::Network& net_;
  snn::InferenceSession session_;
  regions::CerebellumRule rule_;
  const Eigen::VectorXd* std_;
  std::mt19937_64 rng_;
  int gate_;
};

/// Runs f(i) for i in [0, n) on up to `threads` threads (each i once; results by index).
template <class F>
void parallel_for(long n, int threads, F&& f) {
  threads = int(std::max<long>(1, std::min<long>(threads, n)));
  if (threads == 1) {
    for (long i = 0; i < n; ++i) f(i);
    return;
  }
  std::vector<std::thread> pool;
  std::vector<std::exception_ptr> errors(static_cast<size_t>(threads));
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&, t] {
      try {
        for (long i = t; i < n; i += threads) f(i);
      } catch (...) {
        errors[size_t(t)] = std::current_exception();
      }
    });
  for (auto& th : pool) th.join();
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace

std::function<PpoPolicy()> network_policy(const snn::Network& net, double s_T) {
  return [&net, s_T] {
    auto actor = std::make_shared<Actor>(net, s_T, nullptr, 0);
    return PpoPolicy([actor](const PpoObservation& ob) { return (*actor)(ob); });
  };
}

std::function<PpoPolicy()> teacher_policy(const control::ControlGains& gains,
                                          const task::TaskParams& task) {
  return [gains, task] {
    regions::CerebellumTeacher::Params p;
    p.repulsion = gains.repulsion_params(task);
    auto t = std::make_shared<regions::CerebellumTeacher>(p);
    auto k = std::make_shared<std::uint64_t>(0);
    return PpoPolicy([t, k](const PpoObservation& ob) {
      const regions::CerebellumOut out = t->step((*k)++, ob.s, ob.valid);
      return PpoDecision{out.active, out.tau_tilde};
    });
  };
}

PpoEvalRow evaluate_ppo(const std::string& name, const PpoWorld& w, const CerebellumPpoOptions& o,
                        const std::function<PpoPolicy()>& make_policy) {
  std::vector<PpoEpisode> eps(size_t(o.eval_episodes));
  parallel_for(o.eval_episodes, o.threads, [&](long i) {
    eps[size_t(i)] = run_ppo_episode(w, o, o.eval_seed, kEvalWorld, i, make_policy());
  });
  PpoEvalRow row;
  row.policy = name;
  row.episodes = o.eval_episodes;
  for (const PpoEpisode& e : eps) {
    row.aborted += e.aborted ? 1 : 0;
    if (!e.intruded) continue;
    ++row.intruded;
    row.mean_depth += e.depth;
    row.mean_deeper += e.deeper();
    row.mean_steps_inside += e.steps_inside;
    row.mean_return += e.ret();
    row.collision_steps += e.collision_steps;
    row.collision_episodes += e.collision_steps > 0 ? 1 : 0;
  }
  if (row.intruded > 0) {
    row.mean_depth /= row.intruded;
    row.mean_deeper /= row.intruded;
    row.mean_steps_inside /= row.intruded;
    row.mean_return /= row.intruded;
  }
  return row;
}

// ---- the run ----------------------------------------------------------------------------------

namespace {

constexpr int kCriticFeatures = 8;

Eigen::VectorXd critic_features(const Actor::Sample& x, double s_T, int max_steps) {
  Eigen::VectorXd f(kCriticFeatures);
  f.head<3>() = x.s / s_T;
  f[3] = x.s.norm() / s_T;
  f.segment<3>(4) = (x.s - x.s_prev) / s_T;
  f[7] = double(x.acting_step) / max_steps;
  return f;
}

/// The cerebellum's actions from its decoded outputs: τ̃_i = plus_i − minus_i (CerebellumCoding).
Eigen::MatrixXd cerebellum_mean_map() {
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(3, long(regions::CerebellumCoding::kOutputs.size()));
  for (int i = 0; i < 3; ++i) {
    M(i, 2 * i) = 1.0;
    M(i, 2 * i + 1) = -1.0;
  }
  return M;
}

Eigen::VectorXd memory_weights(double w) {
  Eigen::VectorXd a = Eigen::VectorXd::Zero(long(regions::CerebellumCoding::kOutputs.size()));
  a.tail(6).setConstant(w);  // s̃ (plus, minus) per axis
  return a;
}

struct Rollout {
  std::vector<PpoEpisode> episodes;
  std::vector<std::vector<Actor::Sample>> samples;
};

Rollout collect(const snn::Network& net, const PpoWorld& w, const CerebellumPpoOptions& o,
                const Eigen::VectorXd& std_dev, long first, long count) {
  Rollout ro;
  ro.episodes.resize(size_t(count));
  ro.samples.resize(size_t(count));
  parallel_for(count, o.threads, [&](long i) {
    const long e = first + i;
    auto actor = std::make_shared<Actor>(net, w.task.s_T, &std_dev, mix(o.seed, kTrainNoise, std::uint64_t(e)));
    const PpoPolicy policy = [actor](const PpoObservation& ob) { return (*actor)(ob); };
    ro.episodes[size_t(i)] = run_ppo_episode(w, o, o.seed, kTrainWorld, e, policy);
    ro.samples[size_t(i)] = std::move(actor->samples);
    if (ro.samples[size_t(i)].size() != ro.episodes[size_t(i)].rewards.size())
      throw std::logic_error("PPO rollout: samples and rewards disagree");
  });
  return ro;
}

snn::PpoBatch make_batch(const Rollout& ro, const snn::Mlp& critic, const PpoWorld& w,
                         const CerebellumPpoOptions& o) {
  long n = 0;
  for (const auto& s : ro.samples) n += long(s.size());
  snn::PpoBatch b;
  b.actions.resize(3, n);
  b.critic_inputs.resize(kCriticFeatures, n);
  b.aux_targets.resize(long(regions::CerebellumCoding::kOutputs.size()), n);
  b.advantages.resize(n);
  b.returns.resize(n);
  long c = 0;
  for (size_t e = 0; e < ro.samples.size(); ++e) {
    const auto& ss = ro.samples[e];
    if (ss.empty()) continue;
    Eigen::MatrixXd X(kCriticFeatures, long(ss.size()));
    for (size_t t = 0; t < ss.size(); ++t)
      X.col(long(t)) = critic_features(ss[t], w.task.s_T, o.max_steps);
    const Eigen::VectorXd v = critic.forward(X);
    double last = 0.0;  // terminal: the intrusion is over
    if (ro.episodes[e].cut) {  // bootstrapped: V of the state after the last acting step
      Actor::Sample after;
      after.s = ro.episodes[e].s_end;
      after.s_prev = ro.episodes[e].s_end_prev;
      after.acting_step = o.max_steps;
      last = critic.forward(critic_features(after, w.task.s_T, o.max_steps))[0];
    }
    const Eigen::VectorXd r = Eigen::Map<const Eigen::VectorXd>(ro.episodes[e].rewards.data(),
                                                                long(ss.size()));
    const auto [adv, ret] = snn::gae(r, v, last, o.ppo.gamma, o.ppo.lambda);
    for (size_t t = 0; t < ss.size(); ++t, ++c) {
      b.inputs.push_back(ss[t].input);
      b.actions.col(c) = ss[t].action;
      b.critic_inputs.col(c) = X.col(long(t));
      const auto tg = regions::CerebellumCoding::targets(Eigen::Vector3d::Zero(), ss[t].s);
      b.aux_targets.col(c) = Eigen::Map<const Eigen::VectorXd>(tg.data(), long(tg.size()));
      b.advantages[c] = adv[long(t)];
      b.returns[c] = ret[long(t)];
    }
  }
  return b;
}

json report_json(const PpoIterationReport& r) {
  return {{"iteration", r.iteration}, {"episodes", r.episodes}, {"intruded", r.intruded},
          {"samples", r.samples}, {"mean_return", r.mean_return}, {"mean_depth", r.mean_depth},
          {"std", std::vector<double>(r.std_dev.data(), r.std_dev.data() + r.std_dev.size())},
          {"policy_loss", r.stats.policy_loss}, {"value_loss", r.stats.value_loss},
          {"aux_loss", r.stats.aux_loss}, {"approx_kl", r.stats.approx_kl},
          {"clip_fraction", r.stats.clip_fraction}};
}

PpoIterationReport report_from_json(const json& j, long iterations) {
  PpoIterationReport r;
  r.iteration = j.at("iteration");
  r.iterations = iterations;
  r.episodes = j.at("episodes");
  r.intruded = j.at("intruded");
  r.samples = j.at("samples");
  r.mean_return = j.at("mean_return");
  r.mean_depth = j.at("mean_depth");
  const std::vector<double> sd = j.at("std");
  r.std_dev = Eigen::Map<const Eigen::VectorXd>(sd.data(), long(sd.size()));
  r.stats = {j.at("policy_loss"), j.at("value_loss"), j.at("aux_loss"), j.at("approx_kl"),
             j.at("clip_fraction")};
  return r;
}

/// FNV-1a 64 of the actor's parameters: which model a checkpoint started from.
std::string parameter_hash(const snn::Network& net) {
  snn::Dataset d;
  d.inputs.push_back(net.parameters());
  d.targets.push_back(net.fixed_weights());
  return snn::dataset_hash(d);
}

}  // namespace

namespace {

/// What an iteration's rollout shows before the update.
PpoIterationReport rollout_report(const Rollout& ro, long it, long iterations) {
  PpoIterationReport rep;
  rep.iteration = it + 1;
  rep.iterations = iterations;
  rep.episodes = long(ro.episodes.size());
  for (const PpoEpisode& e : ro.episodes)
    if (e.intruded) {
      ++rep.intruded;
      rep.mean_return += e.ret();
      rep.mean_depth += e.depth;
    }
  if (rep.intruded > 0) {
    rep.mean_return /= double(rep.intruded);
    rep.mean_depth /= double(rep.intruded);
  }
  return rep;
}

/// The actor, the critic and the learner of one run, and its checkpoint.
struct Run {
  snn::Network& actor;
  snn::Mlp critic;
  snn::PpoLearner learner;
  json identity;
  std::vector<PpoIterationReport> history;

  Run(snn::Network& a, const CerebellumPpoOptions& o)
      : actor(a),
        critic(kCriticFeatures, {o.ppo.critic_hidden, o.ppo.critic_hidden}, mix(o.seed, kCritic, 0)),
        learner(a, cerebellum_mean_map(), memory_weights(o.memory_weight), critic, o.ppo),
        identity(o.identity()) {
    identity["from"] = parameter_hash(a);
    identity["parameters"] = a.parameters().size();
  }

  void save(const std::string& path) const {
    snn::PpoCheckpoint ck;
    ck.header["identity"] = identity;
    json hist = json::array();
    for (const PpoIterationReport& h : history) hist.push_back(report_json(h));
    ck.header["history"] = hist;
    ck.actor = actor.parameters();
    ck.critic = critic.parameters();
    ck.state = learner.state();
    snn::save_ppo_checkpoint(path, ck);
  }

  /// Restores `path`'s run (refused, naming what differs, when it is another run's).
  void restore(const std::string& path, long iterations,
               const std::function<void(const PpoIterationReport&)>& on_iteration) {
    const snn::PpoCheckpoint ck = snn::load_ppo_checkpoint(path);
    const json& old = ck.header.at("identity");
    for (auto it = identity.begin(); it != identity.end(); ++it)
      if (old.value(it.key(), json()) != it.value())
        throw std::runtime_error("PPO checkpoint '" + path + "' was made by another run: its " +
                                 it.key() + " is " + old.value(it.key(), json()).dump() +
                                 ", this run's is " + it.value().dump());
    actor.set_parameters(ck.actor);
    critic.set_parameters(ck.critic);
    learner.set_state(ck.state);
    for (const json& h : ck.header.at("history")) {
      history.push_back(report_from_json(h, iterations));
      if (on_iteration) on_iteration(history.back());
    }
  }

  /// Iteration `it`: its episodes with the current policy, then the update.
  PpoIterationReport iterate(const PpoWorld& w, const CerebellumPpoOptions& o, long it,
                             long iterations) {
    const auto t0 = std::chrono::steady_clock::now();
    const long first = it * o.episodes_per_iteration;
    const long count = std::min<long>(o.episodes_per_iteration, o.episodes - first);
    const Rollout ro = collect(actor, w, o, learner.std_dev(), first, count);
    PpoIterationReport rep = rollout_report(ro, it, iterations);
    const snn::PpoBatch batch = make_batch(ro, critic, w, o);
    rep.samples = long(batch.size());
    if (batch.size() > 0)
      rep.stats = learner.update(batch, mix(o.seed, kShuffle, std::uint64_t(it)));
    rep.std_dev = learner.std_dev();
    rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return rep;
  }
};

}  // namespace

std::vector<PpoIterationReport> fine_tune_cerebellum(
    snn::Network& actor, const PpoWorld& w, const CerebellumPpoOptions& o,
    const std::string& checkpoint, bool resume,
    const std::function<void(const PpoIterationReport&)>& on_iteration) {
  o.validate();
  if (resume && checkpoint.empty())
    throw std::invalid_argument("PPO: --resume needs a checkpoint file");
  Run run(actor, o);
  const long iterations = (o.episodes + o.episodes_per_iteration - 1) / o.episodes_per_iteration;
  if (resume) run.restore(checkpoint, iterations, on_iteration);
  for (long it = long(run.history.size()); it < iterations; ++it) {
    run.history.push_back(run.iterate(w, o, it, iterations));
    if (!checkpoint.empty()) run.save(checkpoint);
    if (on_iteration) on_iteration(run.history.back());
  }
  return run.history;
}

}  // namespace neuroservo::evaluation
