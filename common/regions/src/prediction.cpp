#include "neuroservo/regions/prediction.hpp"

#include <Eigen/QR>
#include <algorithm>
#include <utility>
#include <cmath>
#include <stdexcept>

namespace neuroservo::regions {

std::pair<int, int> PredictionMemberTeacher::variant_of(int member) {
  static const std::pair<int, int> kVariants[] = {{1, 5}, {2, 5}, {1, 3}, {0, 5}, {2, 4}};
  if (member < 0)
    throw std::invalid_argument("PredictionMemberTeacher::Params.member must be >= 0, got " +
                                std::to_string(member));
  return kVariants[member % 5];
}

const io::Table<PredictionMemberTeacher::Params>& PredictionMemberTeacher::Params::table() {
  static const io::Table<Params> t{
      "PredictionMemberTeacher::Params",
      {{&Params::member, {"member", io::in(0, 1000), "",
                          "member index (the service's --member option overrides it)"}},
       {&Params::horizon, {"horizon", io::in(1, 100), "", "q, the steps predicted"}},
       {&Params::order, {"order", io::in(-1, 2), "",
                         "0 constant, 1 constant velocity, 2 constant acceleration; -1 from member"}},
       {&Params::history, {"history", io::in(0, 5), "", "steps used; 0 from member"}}}};
  return t;
}

PredictionMemberTeacher::PredictionMemberTeacher() : PredictionMemberTeacher(Params{}) {}
PredictionMemberTeacher::PredictionMemberTeacher(const Params& params) { set_params(params); }

void PredictionMemberTeacher::set_params(const Params& params) {
  Params::table().check(params);
  const auto [o, h] = variant_of(params.member);
  params_ = params;
  order_ = params.order >= 0 ? params.order : o;
  history_ = params.history > 0 ? params.history : h;
}

std::vector<Eigen::Vector3d> PredictionMemberTeacher::step(std::uint64_t k, const Eigen::Vector3d& s,
                                                    bool valid) {
  past_.erase(past_.lower_bound(k), past_.end());
  if (valid && s.allFinite()) past_[k] = s;
  // Keep only steps within the history window ending at k.
  while (!past_.empty() && past_.begin()->first + static_cast<std::uint64_t>(history_) <= k)
    past_.erase(past_.begin());
  std::vector<Eigen::Vector3d> out;
  if (past_.empty()) return out;
  const int n = static_cast<int>(past_.size());
  const int deg = std::min(order_, n - 1);
  Eigen::MatrixXd V(n, deg + 1);
  Eigen::MatrixXd Y(n, 3);
  int i = 0;
  for (const auto& [step, v] : past_) {
    const double t = static_cast<double>(step) - static_cast<double>(k);  // ≤ 0
    double p = 1.0;
    for (int j = 0; j <= deg; ++j, p *= t) V(i, j) = p;
    Y.row(i) = v.transpose();
    ++i;
  }
  const Eigen::MatrixXd C = V.colPivHouseholderQr().solve(Y);  // (deg+1) × 3
  out.reserve(static_cast<std::size_t>(params_.horizon));
  for (int j = 1; j <= params_.horizon; ++j) {
    Eigen::RowVectorXd basis(deg + 1);
    double p = 1.0;
    for (int c = 0; c <= deg; ++c, p *= j) basis[c] = p;
    out.emplace_back((basis * C).transpose());
  }
  return out;
}

PredictionSummary::PredictionSummary() : PredictionSummary(Params{}) {}
PredictionSummary::PredictionSummary(const Params& params,
                                     std::shared_ptr<PredictionSummariser> summariser)
    : summariser_(std::move(summariser)) {
  set_params(params);
}

const io::Table<PredictionSummary::Params>& PredictionSummary::Params::table() {
  static const io::Table<Params> t{
      "PredictionSummary::Params",
      {{&Params::expected_members, {"members", io::in(1, 1000), "", "expected ensemble size"},
        io::FieldName{"expected_members"}},
       {&Params::horizon, {"horizon", io::in(1, 100), "", "q (members with another are rejected)"}},
       {&Params::deadline_s, {"deadline_s", io::positive(), "s",
                              "from the first member of a step; keep it below pfc_plan's"}}}};
  return t;
}

void PredictionSummary::set_params(const Params& params) {
  Params::table().check(params);
  params_ = params;
}

SummaryOut PredictionSummary::summarise(std::uint64_t k,
                                        const std::vector<std::vector<Eigen::Vector3d>>& preds,
                                        int horizon) {
  SummaryOut out;
  out.step = k;
  out.horizon = horizon;
  std::vector<const std::vector<Eigen::Vector3d>*> used;
  for (const auto& p : preds)
    if (static_cast<int>(p.size()) == horizon) used.push_back(&p);
  out.members = static_cast<int>(used.size());
  if (used.empty()) return out;
  out.mean.assign(static_cast<std::size_t>(horizon), Eigen::Vector3d::Zero());
  out.sigma.assign(static_cast<std::size_t>(horizon), 0.0);
  for (int j = 0; j < horizon; ++j) {
    for (const auto* p : used) out.mean[j] += (*p)[j];
    out.mean[j] /= static_cast<double>(used.size());
    double ss = 0.0;
    for (const auto* p : used) ss += ((*p)[j] - out.mean[j]).squaredNorm();
    out.sigma[j] = std::sqrt(ss / static_cast<double>(used.size()));
  }
  return out;
}

PredictionSummaryTeacher::PredictionSummaryTeacher(int horizon) : horizon_(horizon) {
  if (horizon < 1)
    throw std::invalid_argument("PredictionSummaryTeacher: horizon must be >= 1, got " +
                                std::to_string(horizon));
}

SummaryOut PredictionSummary::finish(std::uint64_t k, Pending& p, bool complete) {
  std::vector<std::vector<Eigen::Vector3d>> preds;
  std::vector<int> who;
  std::set<int> members;
  for (auto& [m, v] : p.by_member) {
    preds.push_back(v);
    who.push_back(m);
    members.insert(m);
  }
  SummaryOut out = summariser_ ? summariser_->summarise_members(k, who, preds)
                               : summarise(k, preds, params_.horizon);
  out.complete = complete;
  const int heard = static_cast<int>(p.by_member.size()), n_full = params_.expected_members;
  if (out.members > 0 && static_cast<int>(out.sigma.size()) == params_.horizon) {
    if (heard >= n_full) {
      constexpr double kWeight = 0.1;  // running mean over ~10 full rounds
      if (full_sigma_.empty()) full_sigma_ = out.sigma;
      for (std::size_t j = 0; j < out.sigma.size(); ++j)
        full_sigma_[j] += kWeight * (out.sigma[j] - full_sigma_[j]);
    } else if (!(summariser_ && summariser_->sigma_covers_missing_members())) {
      const double widen = std::sqrt(static_cast<double>(n_full) / static_cast<double>(heard));
      for (std::size_t j = 0; j < out.sigma.size(); ++j) {
        const double floor = full_sigma_.empty() ? 0.0 : full_sigma_[j];
        out.sigma[j] = std::max(out.sigma[j], floor) * widen;
      }
    }
  }
  emitted_[k] = std::move(members);
  while (emitted_.size() > 64) emitted_.erase(emitted_.begin());
  return out;
}

std::optional<SummaryOut> PredictionSummary::add(std::uint64_t k, int member,
                                                 const std::vector<Eigen::Vector3d>& prediction,
                                                 Clock::time_point now) {
  if (member < 0)
    throw std::invalid_argument("PredictionSummary: member index must be >= 0, got " +
                                std::to_string(member));
  if (!prediction.empty() && static_cast<int>(prediction.size()) != params_.horizon)
    throw std::invalid_argument("PredictionSummary: member " + std::to_string(member) +
                                " predicts " + std::to_string(prediction.size()) +
                                " steps, horizon is " + std::to_string(params_.horizon));
  auto it = pending_.find(k);
  if (it == pending_.end()) {
    auto em = emitted_.find(k);
    // Late member of a round already answered (deadline passed): drop it. A member heard again
    // after its round was answered means the step was re-published: a new round.
    if (em != emitted_.end() && !em->second.count(member)) return std::nullopt;
    Pending p;
    p.deadline = now + std::chrono::duration_cast<Clock::duration>(
                           std::chrono::duration<double>(params_.deadline_s));
    it = pending_.emplace(k, std::move(p)).first;
  }
  it->second.by_member[member] = prediction;
  if (static_cast<int>(it->second.by_member.size()) >= round_size()) {
    SummaryOut out = finish(k, it->second, true);
    pending_.erase(it);
    return out;
  }
  return std::nullopt;
}

void PredictionSummary::set_alive_members(int n) {
  if (n < 0)
    throw std::invalid_argument("PredictionSummary: alive members must be >= 0, got " +
                                std::to_string(n));
  alive_ = n;
}

std::vector<SummaryOut> PredictionSummary::poll(Clock::time_point now) {
  std::vector<SummaryOut> out;
  for (auto it = pending_.begin(); it != pending_.end();) {
    const bool full = static_cast<int>(it->second.by_member.size()) >= round_size();
    if (full || (now >= it->second.deadline && !it->second.by_member.empty())) {
      out.push_back(finish(it->first, it->second, full));
      it = pending_.erase(it);
    } else {
      ++it;
    }
  }
  return out;
}

}  // namespace neuroservo::regions
