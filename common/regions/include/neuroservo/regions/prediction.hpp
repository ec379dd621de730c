#pragma once
/// @file prediction.hpp
/// The PFC prediction ensemble's teachers (SPEC §3–4): each member predicts the next q distance
/// vectors from the last m+1 = 5; the summary takes mean and σ over the members of a step.
#include <Eigen/Core>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <utility>
#include <string>
#include <vector>

#include <neuroservo/regions/interfaces.hpp>
#include <neuroservo/io/param.hpp>

namespace neuroservo::regions {

/// One ensemble member: a least-squares polynomial fit of each coordinate of s over the last
/// `history` steps (time = step index, so a missing step leaves a gap instead of bending the fit),
/// extrapolated to steps k+1..k+q. Members differ in model order and history, so the spread of
/// the ensemble grows where the motion departs from the simpler models (acceleration, turns).
/// The fit is Eigen's column-pivoting QR on the Vandermonde matrix (well-conditioned: times are
/// 0, −1, …, −4).
/// A prediction member's `teacher` backend.
class PredictionMemberTeacher final : public Predictor {
 public:
  struct Params {
    int member = 0;   ///< index; selects the default variant (variant_of)
    int horizon = 3;  ///< q, the steps predicted
    /// Polynomial order: 0 constant, 1 constant velocity, 2 constant acceleration;
    /// −1 (default): from the member index.
    int order = -1;
    /// Steps used, in [1, 5] (m + 1 = 5 at most); 0 (default): from the member index. The fit
    /// uses min(order, available − 1) while fewer steps are known.
    int history = 0;
    /// Every range above declared once: set_params and pfc_predict's config file use it.
    static const io::Table<Params>& table();
  };
  /// The default variant of member index k: (order, history) cycles through
  /// (1, 5), (2, 5), (1, 3), (0, 5), (2, 4).
  static std::pair<int, int> variant_of(int member);

  /// Throws std::invalid_argument naming the bad parameter and its allowed values.
  PredictionMemberTeacher();  ///< default Params
  explicit PredictionMemberTeacher(const Params& params);
  void set_params(const Params& params);
  const Params& params() const { return params_; }
  int order() const { return order_; }
  int history() const { return history_; }
  void reset() override { past_.clear(); }
  int member() const override { return params_.member; }
  int horizon() const override { return params_.horizon; }

  /// Adds the distance s of step k (valid = false: not added) and predicts steps k+1..k+q.
  /// Steps ≥ k already held are dropped first, so a re-published step (or a new episode starting
  /// at a lower step) gives the same answer as the first time. Returns q vectors, or none while
  /// no valid distance is known.
  std::vector<Eigen::Vector3d> step(std::uint64_t k, const Eigen::Vector3d& s,
                                    bool valid = true) override;

 private:
  Params params_;
  int order_ = 1, history_ = 5;
  std::map<std::uint64_t, Eigen::Vector3d> past_;
};

/// Collects member predictions per step; emits a step's summary as soon as every member that is
/// alive arrived, or when its deadline (from the first arrival) passed with at least one member
/// heard. A member heard again for a step already emitted starts a new round for that step (the
/// rig re-published it), so every round gets exactly one answer.
///
/// A live ensemble (members join and leave while the loop runs): set_alive_members() takes the
/// number of member writers DDS liveliness reports alive, so a round stops waiting for a dead
/// member at once instead of at every deadline, and a member that joins is waited for. A round
/// heard from fewer than `expected_members` (the ensemble's design size) gets a wider σ (rule,
/// not network; applied after a backend whose σ does not already cover missing members, i.e. the
/// teacher's spread; the snn summary was trained on member subsets):
///   σ_j ← max(σ_j, σ̂_j) · sqrt(N / n),
/// n members heard, N = expected_members, σ̂_j a running mean (weight 0.1) of σ_j over full rounds.
/// Why: the mean of n independent members errs sqrt(N/n) times more than the mean of N, and the
/// spread of fewer members underestimates the ensemble's (one member's spread is 0). So σ grows as
/// members drop out, and γ_j of eq. 17 trusts the prediction less.
class PredictionSummary {
 public:
  using Clock = std::chrono::steady_clock;
  struct Params {
    int expected_members = 3;  ///< ensemble size (the file's key: members)
    double deadline_s = 0.1;   ///< from the first member of a step [s]
    int horizon = 3;           ///< q; members with another horizon are rejected
    /// Every range above declared once: set_params and pfc_summary's config file use it.
    static const io::Table<Params>& table();
  };
  /// Throws std::invalid_argument naming the bad parameter.
  PredictionSummary();  ///< default Params
  /// `summariser`: the region that turns a round's predictions into the summary (backends.hpp);
  /// null: the teacher's mean and σ (summarise()).
  explicit PredictionSummary(const Params& params,
                             std::shared_ptr<PredictionSummariser> summariser = nullptr);
  void set_params(const Params& params);
  const Params& params() const { return params_; }

  /// A member's prediction for step k (empty: the member had nothing to predict from; it counts
  /// as heard, not as a contribution). Throws std::invalid_argument for a wrong horizon or member
  /// index < 0.
  std::optional<SummaryOut> add(std::uint64_t k, int member,
                                const std::vector<Eigen::Vector3d>& prediction, Clock::time_point now);
  /// Summaries whose deadline passed, oldest first.
  std::vector<SummaryOut> poll(Clock::time_point now);
  /// The member writers alive now (DDS liveliness of pfc/prediction/member); 0 = not known (the
  /// round then waits for expected_members). Throws std::invalid_argument for n < 0. Rounds that
  /// already hold as many members are answered by the next poll().
  void set_alive_members(int n);
  int alive_members() const { return alive_; }
  /// Members heard in a round: how many a round is answered at (alive, else expected_members).
  int round_size() const { return alive_ > 0 ? alive_ : params_.expected_members; }
  /// σ̂_j, the running mean of σ over rounds with every expected member (empty until one).
  const std::vector<double>& full_sigma() const { return full_sigma_; }
  /// Mean and σ of the given predictions (each of `horizon` vectors); exposed for tests/datasets.
  static SummaryOut summarise(std::uint64_t k, const std::vector<std::vector<Eigen::Vector3d>>& preds,
                              int horizon);

 private:
  struct Pending {
    std::map<int, std::vector<Eigen::Vector3d>> by_member;
    Clock::time_point deadline;
  };
  SummaryOut finish(std::uint64_t k, Pending& p, bool complete);
  Params params_;
  std::shared_ptr<PredictionSummariser> summariser_;
  std::map<std::uint64_t, Pending> pending_;
  std::map<std::uint64_t, std::set<int>> emitted_;  // members of the last emitted round per step
  int alive_ = 0;
  std::vector<double> full_sigma_;
};

/// The summary's `teacher` backend: the mean and σ of PredictionSummary::summarise.
class PredictionSummaryTeacher final : public PredictionSummariser {
 public:
  /// horizon: q >= 1 (throws std::invalid_argument otherwise).
  explicit PredictionSummaryTeacher(int horizon);
  SummaryOut summarise(std::uint64_t k,
                       const std::vector<std::vector<Eigen::Vector3d>>& predictions) override {
    return PredictionSummary::summarise(k, predictions, horizon_);
  }
  int horizon() const override { return horizon_; }

 private:
  int horizon_;
};

}  // namespace neuroservo::regions
