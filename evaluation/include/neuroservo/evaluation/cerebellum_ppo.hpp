#pragma once
/// @file cerebellum_ppo.hpp
/// The paper's second training stage for the cerebellum: PPO fine-tuning of its trained SNN
/// (snn/ppo.hpp) on intrusion episodes, behind `neuroservo train cerebellum --ppo`.
///
/// Episodes (where the cerebellum has to act; it acts only inside s_T):
///  - PpoEnv::loop: the declared loop in one process (InProcessLoop, exact distances as the
///    training sets use, Perception::truth), the attraction planner τ_p1 alone driving a
///    crossing scenario (Controller::attraction_cerebellum, as `neuroservo dataset`'s driver 2,
///    with the sampler's crossing_fraction 1), the policy in the cerebellum's place: the gateway
///    gets τ_p1 + τ_r. The loop runs up to the episode rules' max_steps until the cerebellum
///    acts; the PPO episode is that intrusion.
///  - PpoEnv::axis: random intrusions on the manipulator axis model (control::random_intrusions,
///    as the repulsion gains were tuned and `neuroservo eval control` and the dataset's driver 3
///    run): the pair starts inside s_T closing at up to 400 µm/s.
/// An episode starts at the first step the policy acts (the network's comparison neuron lets it
/// through) and ends, terminally, at the first step it no longer acts (the intrusion is over), or
/// is cut after `max_steps` acting steps (its last value then bootstrapped by the critic).
///
/// Reward of acting step t (action ã_t, the sampled τ̃; τ_r,t = sat([−ã_t; ã_t; 0₄], τ_max) as
/// the gateway bounds it; r_{t+1} the true distance at the next step), eq. 7 of the paper made a
/// reward and scaled by 1/s_T² (dimensionless):
///   reward_t = −[ max(0, s_T − r_{t+1})² + γ_c τ_r,tᵀ τ_r,t ] / s_T²     (µm², γ_c in s²)
/// discounted by ppo.gamma per step. The return reported is the undiscounted sum over an
/// episode, in the same units.
///
/// The actor is the model's network inside the rule CerebellumSnn runs (regions::CerebellumRule:
/// memory s̃ fed back, entry rule); the policy is N(τ̃_decoded, diag σ²) with a learned log σ per
/// axis. The memory outputs s̃ are no action: an auxiliary squared error holds them to s_t (the
/// label `neuroservo train cerebellum` uses), weight `memory_weight`. The gradient does not flow
/// through the memory fed back from one step to the next (it is part of the state). The critic
/// (snn::Mlp, 2 tanh layers) sees [s/s_T, r/s_T, (s_t − s_{t−1})/s_T, acting step/max_steps].
/// Everything is drawn from `seed` per episode and per iteration, so a run depends on the seed
/// only (never on the thread count), and a resumed run gives the model an uninterrupted one gives.
#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <neuroservo/control/axis.hpp>
#include <neuroservo/evaluation/closed_loop.hpp>
#include <neuroservo/io/param.hpp>
#include <neuroservo/sim/scenario.hpp>
#include <neuroservo/snn/ppo.hpp>

namespace neuroservo::evaluation {

enum class PpoEnv { loop, axis };
inline const std::vector<std::string> kPpoEnvs{"loop", "axis"};

struct CerebellumPpoOptions {
  PpoEnv env = PpoEnv::loop;
  long episodes = 256;               ///< training episodes in all, >= 1
  int episodes_per_iteration = 16;   ///< episodes a PPO iteration collects, in [1, 4096]
  int max_steps = 40;                ///< acting steps before an episode is cut, in [1, 1000]
  double gamma_c = 0.01;             ///< torque weight of eq. 7 [s²], >= 0
  double memory_weight = 1.0;        ///< weight of the s̃ auxiliary loss, >= 0
  std::uint64_t seed = 1;            ///< training episodes, noise, minibatches, critic init
  std::uint64_t eval_seed = 2;       ///< held-out episodes (must differ from seed)
  int eval_episodes = 100;           ///< held-out episodes per evaluation, in [1, 100000]
  int threads = 2;                   ///< rollout threads, in [1, 64]
  snn::PpoParams ppo;
  static const io::Table<CerebellumPpoOptions>& table();
  void validate() const;
  /// Everything a checkpoint must share with the run that resumes it (all but episodes, the
  /// evaluation and the thread counts).
  nlohmann::json identity() const;
};

/// What the episodes run on: the loop's deployment (PpoEnv::loop; its cerebellum region runs on
/// its teacher, unused: the policy takes its place) and the task.
struct PpoWorld {
  LoopConfig loop;
  sim::SamplerConfig scenario;  ///< PpoEnv::loop; crossing_fraction is set to 1
  task::TaskParams task;        ///< s_T, τ_max
  double dt = 0.05;             ///< axis env control period [s] (the gains' dt)
  control::AxisParams axis;     ///< axis env
};

/// What a policy sees at one step, and what it answers.
struct PpoObservation {
  Eigen::Vector3d s = Eigen::Vector3d::Zero(), s_prev = Eigen::Vector3d::Zero();
  bool valid = false;
  int acting_step = 0;  ///< acting steps so far in the episode
};
struct PpoDecision {
  bool active = false;
  Eigen::Vector3d tau_tilde = Eigen::Vector3d::Zero();  ///< the action (µm/s)
};
using PpoPolicy = std::function<PpoDecision(const PpoObservation&)>;

/// One episode as scored (from the truth) and its rewards, one per acting step.
struct PpoEpisode {
  bool intruded = false;       ///< the policy acted at all
  double r_min = 0, depth = 0; ///< min r and max(0, s_T − r_min) over the episode [µm]
  double r_start = 0;          ///< r where the policy first acted [µm]
  double deeper() const { return std::max(0.0, r_start - r_min); }  ///< past the entry [µm]
  int steps_inside = 0;        ///< observed steps with r <= s_T
  int collision_steps = 0;     ///< loop: the true shapes touch; axis: r < 1 µm
  std::vector<double> rewards;
  bool cut = false;            ///< ended by max_steps (or the loop's), not by leaving s_T
  /// The loop could not go on (an axis along a view axis: features and the planner's angle
  /// Jacobian undefined); the episode ends there, cut.
  bool aborted = false;
  /// cut: s at the step after the last acting step, and s of that last acting step
  Eigen::Vector3d s_end = Eigen::Vector3d::Zero(), s_end_prev = Eigen::Vector3d::Zero();
  double ret() const;          ///< Σ rewards
};

/// Episode `index` of the stream (seed, salt) with `policy` (reset before, by the caller).
PpoEpisode run_ppo_episode(const PpoWorld& w, const CerebellumPpoOptions& o, std::uint64_t seed,
                           std::uint64_t salt, long index, const PpoPolicy& policy);

struct PpoEvalRow {
  std::string policy;
  int episodes = 0, intruded = 0;
  double mean_depth = 0, mean_steps_inside = 0;  ///< over the intruded episodes
  double mean_deeper = 0;  ///< mean PpoEpisode::deeper() over the intruded episodes
  int collision_steps = 0, collision_episodes = 0;
  int aborted = 0;  ///< episodes the loop could not finish (PpoEpisode::aborted)
  double mean_return = 0;  ///< over the intruded episodes, reward units
};
/// The held-out episodes (o.eval_seed, o.eval_episodes); `make_policy()` gives a fresh policy
/// per episode (one per thread).
PpoEvalRow evaluate_ppo(const std::string& name, const PpoWorld& w,
                        const CerebellumPpoOptions& o,
                        const std::function<PpoPolicy()>& make_policy);
/// The deterministic policy of a network (its mean; exactly CerebellumSnn's answer).
std::function<PpoPolicy()> network_policy(const snn::Network& net, double s_T);
/// The cerebellum teacher (eqs. 13–15) with `gains`.
std::function<PpoPolicy()> teacher_policy(const control::ControlGains& gains,
                                          const task::TaskParams& task);

struct PpoIterationReport {
  long iteration = 0, iterations = 0;  ///< 1-based
  long episodes = 0, intruded = 0, samples = 0;
  double mean_return = 0, mean_depth = 0;  ///< of the iteration's (stochastic) episodes
  Eigen::VectorXd std_dev;                 ///< σ per axis after the update
  snn::PpoStats stats;
  double seconds = 0;                      ///< 0 for an iteration replayed from a checkpoint
};

/// Fine-tunes `actor` (a cerebellum network, CerebellumCoding::check'ed by the caller) in place:
/// ceil(episodes / episodes_per_iteration) iterations, a checkpoint (`checkpoint`, when not
/// empty) after each; `resume` continues it (refused, naming what differs, when it comes from
/// another model or options). `on_iteration` is called after each iteration (also those replayed
/// from a checkpoint's history). Returns the history.
std::vector<PpoIterationReport> fine_tune_cerebellum(
    snn::Network& actor, const PpoWorld& w, const CerebellumPpoOptions& o,
    const std::string& checkpoint, bool resume,
    const std::function<void(const PpoIterationReport&)>& on_iteration = {});

}  // namespace neuroservo::evaluation
