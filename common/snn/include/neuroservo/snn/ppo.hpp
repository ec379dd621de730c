#pragma once
/// @file ppo.hpp
/// PPO fine-tuning with a spiking actor (SPEC §2 "Fine tuning"; Schulman et al. 2017, the
/// clipped surrogate; PopSAN, Tang et al. 2020, for the population-coded actor): the policy is a
/// Gaussian around a linear map M of the actor network's decoded outputs (mean μ = M v̂, a
/// learned state-independent log-std per action), so its log-probability's gradient reaches the
/// network through the rate decoding and STBP (Network::decoded_loss_and_gradient). The critic
/// is a small conventional network (Mlp, tanh hidden layers): no C++ RL library is packaged in
/// the Debian release this project builds on, and the whole algorithm is a page.
/// Besides the policy, outputs of the actor that are not actions (the cerebellum's memory s̃) can
/// be held to supervised targets by an auxiliary squared error (`aux_weight`), so fine-tuning the
/// policy does not unlearn them. Deterministic for a seed: minibatches are drawn from the
/// caller's seed, and each minibatch is cut into a fixed number of chunks summed in order.
#include "neuroservo/snn/trainer.hpp"

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <neuroservo/io/param.hpp>

namespace neuroservo::snn {

struct PpoParams {
  double gamma = 0.95;       ///< discount per control step, in [0, 1]
  double lambda = 0.95;      ///< GAE λ, in [0, 1]
  double clip = 0.2;         ///< ε of the clipped ratio, in (0, 1)
  int epochs = 4;            ///< passes over an iteration's samples, in [1, 100]
  int minibatch = 64;        ///< samples per Adam step, in [1, 65536]
  double actor_lr = 1e-4;    ///< Adam's rate for the actor network and the log-std, > 0
  double critic_lr = 1e-3;   ///< Adam's rate for the critic, > 0
  double init_std = 100.0;   ///< initial σ of every action [action units], > 0
  double min_std = 1.0;      ///< σ is kept >= this [action units], > 0
  double entropy = 0.0;      ///< entropy bonus weight, >= 0
  int critic_hidden = 64;    ///< width of the critic's two hidden layers, in [1, 4096]
  int chunks = 2;            ///< fixed pieces of a minibatch (threads never change a result)
  int threads = 2;           ///< worker threads, in [1, 64]
  static const io::Table<PpoParams>& table();
  /// Throws io::ParamError (a std::invalid_argument) naming the field and its range.
  void validate(const std::string& where = "ppo") const;
};

/// A small fully connected network, tanh hidden layers and a linear scalar output: the critic.
class Mlp {
 public:
  /// `in` inputs, hidden layers of the given widths; weights uniform ±sqrt(6/(fan_in+fan_out))
  /// from `seed`, biases 0.
  Mlp(int in, std::vector<int> hidden, std::uint64_t seed);
  int inputs() const { return in_; }
  const Vector& parameters() const { return p_; }
  void set_parameters(const Vector& p);
  /// Values of the columns of X (in x N).
  Eigen::VectorXd forward(const Eigen::MatrixXd& X) const;
  /// 0.5 Σ_n (V(x_n) − y_n)², and its gradient added (scaled) to *grad.
  double squared_error(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, double scale,
                       Vector* grad) const;

 private:
  int in_;
  std::vector<int> sizes_;  ///< in, hidden..., 1
  Vector p_;
};

/// Generalised advantage estimation of one episode: rewards r_t, values V(s_t) (t = 0..n−1)
/// and `last_value`, V of the state after the last step (0 when the episode terminated,
/// V(s_n) when it was cut). Returns {advantages, returns = advantages + values}.
std::pair<Eigen::VectorXd, Eigen::VectorXd> gae(const Eigen::VectorXd& rewards,
                                                const Eigen::VectorXd& values, double last_value,
                                                double gamma, double lambda);

/// log N(a; μ, diag σ²) summed over the actions.
double gaussian_log_prob(const Eigen::VectorXd& a, const Eigen::VectorXd& mu,
                         const Eigen::VectorXd& log_std);

/// One iteration's samples (column n = sample n).
struct PpoBatch {
  std::vector<Raster> inputs;   ///< the actor's input rasters
  Eigen::MatrixXd actions;      ///< A x N, the actions taken
  Eigen::MatrixXd critic_inputs;  ///< F x N, the critic's features of the same states
  Eigen::MatrixXd aux_targets;  ///< J x N, targets of the decoded outputs with aux_weight > 0
  Eigen::VectorXd advantages, returns;  ///< N
  size_t size() const { return inputs.size(); }
};

struct PpoStats {
  double policy_loss = 0, value_loss = 0, aux_loss = 0;  ///< means over the last epoch
  double approx_kl = 0;   ///< mean (log π_old − log π_new) over the last epoch
  double clip_fraction = 0;  ///< share of samples whose ratio was clipped (last epoch)
};

/// The actor network, its Gaussian head and the critic, with their optimisers.
class PpoLearner {
 public:
  /// `mean_map` (A x J, J = the actor's output codings): μ = mean_map · v̂. `aux_weight` (J):
  /// weight of ((v̂_j − target_j)/(hi_j − lo_j))² in the loss (0: no target). Keeps references
  /// to `actor` and `critic`.
  PpoLearner(Network& actor, Eigen::MatrixXd mean_map, Eigen::VectorXd aux_weight, Mlp& critic,
             PpoParams params);
  ~PpoLearner();
  const PpoParams& params() const { return p_; }
  const Eigen::MatrixXd& mean_map() const { return mean_map_; }
  Eigen::VectorXd log_std() const { return log_std_.cast<double>(); }
  Eigen::VectorXd std_dev() const { return log_std().array().exp(); }
  /// μ of one decoded output vector.
  Eigen::VectorXd mean(const std::vector<double>& decoded) const;
  /// `epochs` passes of clipped-surrogate steps on shuffled minibatches (drawn from `seed`),
  /// then the critic's regression to the returns on the same minibatches. Advantages are
  /// normalised over the batch.
  PpoStats update(const PpoBatch& batch, std::uint64_t seed);

  /// What a checkpoint keeps besides the actor's and the critic's parameters.
  struct State {
    Eigen::VectorXd log_std;
    Eigen::VectorXd actor_m, actor_v, std_m, std_v, critic_m, critic_v;
    long actor_steps = 0, std_steps = 0, critic_steps = 0;
  };
  State state() const;
  void set_state(const State& s);

 private:
  void actor_step(const PpoBatch& b, const std::vector<size_t>& idx,
                    const Eigen::VectorXd& logp_old, const Eigen::VectorXd& adv, PpoStats& acc);
  Eigen::MatrixXd batched_means(const PpoBatch& b);
  Network& actor_;
  Eigen::MatrixXd mean_map_;
  Eigen::VectorXd aux_weight_;
  Mlp& critic_;
  PpoParams p_;
  Vector log_std_;
  Adam actor_adam_, std_adam_, critic_adam_;
  std::vector<Network::WorkspacePtr> ws_;
};

/// A PPO run's checkpoint: the caller's header (its identity, iteration, history), the actor's
/// and the critic's parameters and the learner's state. Layout: "NSPPOCKP" | u32 version (1) |
/// u64 header length | header JSON (with the blob sizes) | float32 actor | float32 critic |
/// float64 log-std and Adam moments | u32 CRC-32 (zlib) of all preceding bytes; written via a
/// temporary file and rename.
struct PpoCheckpoint {
  nlohmann::json header = nlohmann::json::object();
  Vector actor, critic;
  PpoLearner::State state;
};
void save_ppo_checkpoint(const std::string& path, const PpoCheckpoint& c);
/// Throws std::runtime_error naming the file: missing, not a PPO checkpoint, unsupported version,
/// checksum mismatch or truncation.
PpoCheckpoint load_ppo_checkpoint(const std::string& path);

}  // namespace neuroservo::snn
