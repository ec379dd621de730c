#pragma once
// A training run: epochs of Trainer over a training split, early stopping on a held-out split,
// a checkpoint after every epoch and --resume from it. What every `neuroservo train` module uses,
// so they share progress, stopping, determinism and resume.
#include "neuroservo/snn/trainer.hpp"

#include <functional>
#include <set>
#include <string>
#include <vector>

namespace neuroservo::snn {

struct FitOptions {
  /// Stop after this many epochs in a row without a better validation loss (0: never early).
  int patience = 5;
  /// Checkpoint file, rewritten (atomically) after every epoch; empty: none.
  std::string checkpoint;
  /// Continue from `checkpoint`: it must come from the same network, data and options (checked;
  /// a mismatch throws std::runtime_error naming what differs). The run then gives exactly the
  /// network an uninterrupted run gives.
  bool resume = false;
  void validate() const;
};

struct EpochReport {
  long epoch = 0;  ///< 1-based
  double train_loss = 0, val_loss = 0;
  bool best = false;  ///< the best validation loss so far
  double seconds = 0; ///< wall time of the epoch (progress display only)
};

struct FitResult {
  long epochs_run = 0;    ///< total, including those before a resume
  long best_epoch = 0;    ///< the network holds this epoch's parameters on return (0: initial)
  double best_val_loss = 0;
  bool stopped_early = false;
  std::vector<EpochReport> history;  ///< every epoch, including those before a resume
};

/// Trains `net` for up to opt.epochs epochs and leaves it at the parameters of the best
/// validation loss. `on_epoch` is called after each epoch (also for the epochs replayed from a
/// checkpoint's history, with their stored figures). Validation loss is Trainer::evaluate's.
FitResult fit(Network& net, const Dataset& train, const Dataset& val, const TrainOptions& opt,
              const FitOptions& fit_options,
              const std::function<void(const EpochReport&)>& on_epoch = {});

/// How held_out_episodes picks the validation episodes.
///  - spread: the episode at position i of the sorted list is held out when
///    frac((i + 1) / φ) < share (φ the golden ratio). Low-discrepancy, so both a set made of
///    blocks of one kind after another and one whose episodes alternate kinds (a dataset's
///    drivers alternate by episode) give every kind about `share` of its episodes.
///  - stride: every (1/share)-th episode in order. Spread over blocks, but with alternating
///    kinds and an even stride it holds out one kind only (measured: every held-out plan
///    episode was of the random driver). Kept so the models trained with it can be rebuilt.
inline const std::vector<std::string> kValPickValues{"spread", "stride"};

/// The episodes (ids) held out for validation: whole episodes, since the samples of one episode
/// are correlated. `episodes` are the distinct ids (any order); `share` in (0, 1). Throws
/// std::invalid_argument for a bad share or pick, or when no episode (or every one) is held out.
std::set<long> held_out_episodes(std::vector<long> episodes, double share,
                                 const std::string& pick = "spread");

}  // namespace neuroservo::snn
