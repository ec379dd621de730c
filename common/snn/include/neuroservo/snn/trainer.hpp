#pragma once
// STBP training: minibatch BPTT with surrogate gradients (Network::loss_and_gradient), Adam,
// two threads, deterministic for a seed.
#include "neuroservo/snn/network.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace neuroservo::snn {

inline const std::vector<std::string> kLrSchedules{"constant", "cosine"};

/// Samples: input rasters (n_in x T, or one column for constant inputs) and target values in the
/// order of the output coding.
struct Dataset {
  std::vector<Raster> inputs;
  std::vector<Vector> targets;
  size_t size() const { return inputs.size(); }
};

/// Content hash of a data set (FNV-1a 64 over shapes and float bits, hex), for provenance.
/// Hand-written: a 20-line FNV is simpler than a crypto dependency and is not a security hash.
std::string dataset_hash(const Dataset& d);

struct TrainOptions {
  int epochs = 10;
  int batch_size = 32;
  double learning_rate = 1e-3;
  /// How the learning rate changes over the epochs: constant, or cosine (epoch e of `epochs`,
  /// from 0, runs at lr_final + (learning_rate - lr_final) (1 + cos(pi e / epochs)) / 2, with
  /// lr_final = lr_final_share * learning_rate). A fixed Adam rate leaves the validation loss
  /// jumping from epoch to epoch (docs/snn.md, VH: 137 -> 167 -> 171 -> 137 um); annealing
  /// lets the last epochs settle. The rate depends only on the epoch, so a resume is exact.
  std::string lr_schedule = "constant";
  double lr_final_share = 0.05;  ///< cosine: the last epochs' rate as a share, in [0, 1]
  /// The rate of epoch `epoch` (0-based) under this schedule.
  double learning_rate_at(long epoch) const;
  double beta1 = 0.9, beta2 = 0.999, epsilon = 1e-8;
  std::uint64_t seed = 1;  ///< shuffling
  int threads = 2;         ///< worker threads (the machine's two cores)
  /// Each minibatch is cut into this many fixed chunks whose gradients are summed in order, so
  /// results do not depend on `threads` (only on the seed and this number).
  int chunks = 2;
  void validate() const;
};

/// Adam (Kingma & Ba 2015) on the flat parameter vector.
class Adam {
 public:
  Adam(long n, double lr, double beta1, double beta2, double eps);
  void step(Vector& params, const Vector& grad);
  void set_learning_rate(double lr) { lr_ = lr; }
  long steps() const { return t_; }
  /// Moments and step count, for checkpoints (a resumed run continues bit for bit).
  const Eigen::VectorXd& first_moment() const { return m_; }
  const Eigen::VectorXd& second_moment() const { return v_; }
  /// Throws std::invalid_argument when the sizes do not fit this optimiser.
  void set_state(const Eigen::VectorXd& m, const Eigen::VectorXd& v, long steps);

 private:
  Eigen::VectorXd m_, v_;
  double lr_, b1_, b2_, eps_;
  long t_ = 0;
};

class Trainer {
 public:
  Trainer(Network& net, TrainOptions opt);
  ~Trainer();
  /// One epoch over the data set (shuffled with the seed); returns the mean training loss.
  double train_epoch(const Dataset& data);
  /// One Adam step on samples idx; returns their mean loss.
  double train_batch(const Dataset& data, const std::vector<size_t>& idx);
  /// Mean loss over a data set (no update).
  double evaluate(const Dataset& data);
  const TrainOptions& options() const { return opt_; }
  long epochs_done() const { return epochs_; }

  /// Everything a run remembers between epochs besides the network's parameters: restoring it
  /// (with the parameters) makes a resumed run identical to an uninterrupted one.
  struct State {
    Eigen::VectorXd adam_m, adam_v;
    long adam_steps = 0;
    std::uint64_t shuffle_state = 0;
    long epochs = 0;
  };
  State state() const;
  void set_state(const State& s);

 private:
  Network& net_;
  TrainOptions opt_;
  Adam adam_;
  std::vector<Network::WorkspacePtr> ws_;
  std::uint64_t shuffle_state_;
  long epochs_ = 0;
};

}  // namespace neuroservo::snn
