#pragma once
// A training run: epochs of Trainer over a training split, early stopping on a held-out split,
// a checkpoint after every epoch and --resume from it. What every `neuroservo train` module uses,
// so they share progress, stopping, determinism and resume.
#include "neuroservo/snn/trainer.hpp"

#include <functional>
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

}  // namespace neuroservo::snn
