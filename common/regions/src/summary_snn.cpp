#include "neuroservo/regions/summary_snn.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <optional>
#include <stdexcept>

#include <neuroservo/snn/network.hpp>

namespace neuroservo::regions {

namespace {

/// One coded value of the summary's network, from its name.
struct Name {
  enum Kind { present, member, motion, correction, sigma } kind;
  int slot = 0, step = 0, axis = 0;  ///< step j is 1-based
  int part = 0;                      ///< 0 plain, +1 _plus, −1 _minus
};

/// Reads a non-negative integer at s[pos..], advancing pos; nullopt when there is none.
std::optional<int> number(const std::string& s, std::size_t& pos) {
  std::size_t end = pos;
  while (end < s.size() && std::isdigit(static_cast<unsigned char>(s[end]))) ++end;
  if (end == pos || end - pos > 6) return std::nullopt;
  const int v = std::stoi(s.substr(pos, end - pos));
  pos = end;
  return v;
}

/// "<step>_<axis>[_plus|_minus]" from s[pos..] into n; false when it is not that.
bool step_axis(const std::string& s, std::size_t pos, Name& n) {
  const auto j = number(s, pos);
  if (!j || *j < 1 || pos + 2 > s.size() || s[pos] != '_') return false;
  const char a = s[pos + 1];
  if (a != 'x' && a != 'y' && a != 'z') return false;
  n.step = *j;
  n.axis = a - 'x';
  const std::string tail = s.substr(pos + 2);
  if (tail.empty()) n.part = 0;
  else if (tail == "_plus") n.part = 1;
  else if (tail == "_minus") n.part = -1;
  else return false;
  return true;
}

std::optional<Name> parse_input(const std::string& s) {
  Name n{};
  std::size_t pos = 0;
  if (s.rfind("present_m", 0) == 0) {
    pos = 9;
    const auto i = number(s, pos);
    if (!i || pos != s.size()) return std::nullopt;
    n.kind = Name::present;
    n.slot = *i;
    return n;
  }
  if (s.size() > 1 && s[0] == 'm') {
    pos = 1;
    const auto i = number(s, pos);
    if (!i || s.compare(pos, 2, "_p") != 0) return std::nullopt;
    n.kind = Name::member;
    n.slot = *i;
    if (!step_axis(s, pos + 2, n)) return std::nullopt;
    return n;
  }
  if (s.size() > 1 && s[0] == 'c') {
    n.kind = Name::motion;
    if (!step_axis(s, 1, n) || n.step < 2) return std::nullopt;
    return n;
  }
  return std::nullopt;
}

std::optional<Name> parse_output(const std::string& s) {
  Name n{};
  if (s.rfind("sigma", 0) == 0) {
    std::size_t pos = 5;
    const auto j = number(s, pos);
    if (!j || *j < 1 || pos != s.size()) return std::nullopt;
    n.kind = Name::sigma;
    n.step = *j;
    return n;
  }
  if (s.size() > 1 && s[0] == 'p') {
    n.kind = Name::correction;
    if (!step_axis(s, 1, n)) return std::nullopt;
    return n;
  }
  return std::nullopt;
}

double part_of(double v, int part) { return part == 0 ? v : std::max(part * v, 0.0); }

}  // namespace

int PfcSummaryCoding::slots(const snn::NetworkDesc& d) {
  int n = 0;
  for (const snn::CodingDesc& c : d.input_coding)
    if (const auto p = parse_input(c.name); p && p->kind == Name::present) ++n;
  return n;
}

int PfcSummaryCoding::horizon(const snn::NetworkDesc& d) {
  int q = 0;
  for (const snn::CodingDesc& c : d.output_coding)
    if (const auto p = parse_output(c.name); p && p->kind == Name::sigma) ++q;
  return q;
}

void PfcSummaryCoding::check(const snn::NetworkDesc& d, const std::string& where) {
  if (d.module != "pfc_summary")
    throw std::runtime_error(where + ": module '" + d.module + "', expected 'pfc_summary'");
  const int n = slots(d), q = horizon(d);
  if (n < 1)
    throw std::runtime_error(where + ": has no member slot (inputs present_m0, present_m1, ...)");
  if (q < 1) throw std::runtime_error(where + ": has no sigma<j> output");
  std::vector<int> seen(std::size_t(n), 0);
  for (const snn::CodingDesc& c : d.input_coding) {
    const auto p = parse_input(c.name);
    if (!p)
      throw std::runtime_error(where + ": input '" + c.name + "' is not one of present_m<i>, "
                               "m<i>_p<j>_<x|y|z>, c<j>_<x|y|z> (j >= 2), the last two optionally "
                               "with _plus / _minus");
    if (p->slot >= n)
      throw std::runtime_error(where + ": input '" + c.name + "' names member " +
                               std::to_string(p->slot) + ", the network has " +
                               std::to_string(n) + " present_m<i> slots (0 .. n-1)");
    if (p->step > q)
      throw std::runtime_error(where + ": input '" + c.name + "' is beyond the horizon q = " +
                               std::to_string(q));
    if (p->kind == Name::present) ++seen[std::size_t(p->slot)];
  }
  for (int i = 0; i < n; ++i)
    if (seen[std::size_t(i)] != 1)
      throw std::runtime_error(where + ": present_m" + std::to_string(i) +
                               " is missing or repeated (slots must be present_m0 .. present_m" +
                               std::to_string(n - 1) + ")");
  std::vector<int> corr(std::size_t(3 * q), 0);
  bool sigma_seen = false;
  for (const snn::CodingDesc& c : d.output_coding) {
    const auto p = parse_output(c.name);
    if (!p)
      throw std::runtime_error(where + ": output '" + c.name +
                               "' is not one of p<j>_<x|y|z> (optionally _plus / _minus), "
                               "sigma<j>");
    if (p->kind == Name::sigma) {
      sigma_seen = true;
      continue;
    }
    if (sigma_seen || p->step > q)
      throw std::runtime_error(where + ": output '" + c.name +
                               "': the corrections p<j>_<a> (j <= q) come before sigma1..sigmaq");
    ++corr[std::size_t(3 * (p->step - 1) + p->axis)];
  }
  for (int j = 1; j <= q; ++j) {
    bool found = false;
    for (const snn::CodingDesc& c : d.output_coding)
      if (const auto p = parse_output(c.name); p && p->kind == Name::sigma && p->step == j)
        found = true;
    if (!found) throw std::runtime_error(where + ": output sigma" + std::to_string(j) + " is missing");
  }
  for (std::size_t i = 0; i < corr.size(); ++i)
    if (corr[i] == 0)
      throw std::runtime_error(where + ": no output codes p" + std::to_string(i / 3 + 1) + "_" +
                               std::string(1, "xyz"[i % 3]) + " (s^_j - c_j)");
}

std::vector<Eigen::Vector3d> PfcSummaryCoding::reference(
    const std::vector<std::vector<Eigen::Vector3d>>& by_slot, int horizon) {
  std::vector<Eigen::Vector3d> c(std::size_t(horizon), Eigen::Vector3d::Zero());
  int n = 0;
  for (const auto& p : by_slot) {
    if (static_cast<int>(p.size()) != horizon) continue;
    for (int j = 0; j < horizon; ++j) c[std::size_t(j)] += p[std::size_t(j)];
    ++n;
  }
  if (n == 0) return {};
  for (auto& v : c) v /= double(n);
  return c;
}

std::vector<double> PfcSummaryCoding::inputs(
    const snn::NetworkDesc& d, const std::vector<std::vector<Eigen::Vector3d>>& by_slot) {
  const int q = horizon(d);
  const std::vector<Eigen::Vector3d> c = reference(by_slot, q);
  std::vector<double> v;
  v.reserve(d.input_coding.size());
  for (const snn::CodingDesc& cd : d.input_coding) {
    const auto p = parse_input(cd.name);
    if (!p) throw std::invalid_argument("pfc_summary network: unknown input '" + cd.name + "'");
    const bool here = std::size_t(p->slot) < by_slot.size() &&
                      static_cast<int>(by_slot[std::size_t(p->slot)].size()) == q;
    switch (p->kind) {
      case Name::present: v.push_back(here ? 1.0 : 0.0); break;
      case Name::member:
        v.push_back(here ? part_of(by_slot[std::size_t(p->slot)][std::size_t(p->step - 1)](p->axis) -
                                       c[std::size_t(p->step - 1)](p->axis),
                                   p->part)
                         : 0.0);
        break;
      case Name::motion:
        v.push_back(c.empty() ? 0.0
                              : part_of(c[std::size_t(p->step - 1)](p->axis) -
                                            c[std::size_t(p->step - 2)](p->axis),
                                        p->part));
        break;
      default: break;
    }
  }
  return v;
}

std::vector<double> PfcSummaryCoding::targets(const snn::NetworkDesc& d,
                                              const std::vector<Eigen::Vector3d>& c,
                                              const std::vector<Eigen::Vector3d>& truth,
                                              const std::vector<double>& sigma) {
  std::vector<double> t;
  t.reserve(d.output_coding.size());
  for (const snn::CodingDesc& cd : d.output_coding) {
    const auto p = parse_output(cd.name);
    if (!p) throw std::invalid_argument("pfc_summary network: unknown output '" + cd.name + "'");
    const std::size_t j = std::size_t(p->step - 1);
    if (p->kind == Name::sigma)
      t.push_back(sigma.empty() ? kSigmaTarget * (truth[j] - c[j]).norm() : sigma[j]);
    else t.push_back(part_of(truth[j](p->axis) - c[j](p->axis), p->part));
  }
  return t;
}

void PfcSummaryCoding::split(const snn::NetworkDesc& d, const std::vector<double>& o,
                             std::vector<Eigen::Vector3d>& correction, std::vector<double>& sigma) {
  const int q = horizon(d);
  correction.assign(std::size_t(q), Eigen::Vector3d::Zero());
  sigma.assign(std::size_t(q), 0.0);
  for (std::size_t i = 0; i < d.output_coding.size() && i < o.size(); ++i) {
    const auto p = parse_output(d.output_coding[i].name);
    if (!p) continue;
    const std::size_t j = std::size_t(p->step - 1);
    if (p->kind == Name::sigma) sigma[j] = std::max(o[i], 0.0);
    else correction[j](p->axis) += (p->part == 0 ? 1.0 : double(p->part)) * o[i];
  }
}

PredictionSummarySnn::PredictionSummarySnn(const std::string& model_path, int horizon,
                                           int expected_members)
    : path_(model_path), horizon_(horizon) {
  snn::Model m = snn::load_model(model_path, "pfc_summary");
  const std::string where = "model file '" + model_path + "'";
  PfcSummaryCoding::check(m.network.description(), where);
  provenance_ = m.provenance;
  const int q = PfcSummaryCoding::horizon(m.network.description());
  if (q != horizon)
    throw std::runtime_error(where + ": summarises q = " + std::to_string(q) +
                             " steps, the config's horizon is " + std::to_string(horizon));
  slots_ = PfcSummaryCoding::slots(m.network.description());
  if (expected_members > slots_)
    throw std::runtime_error(where + ": has " + std::to_string(slots_) +
                             " member slots, the config expects " +
                             std::to_string(expected_members) +
                             " members (train a summary with that many: neuroservo train "
                             "pfc_summary --members ...)");
  sigma_scale_.assign(std::size_t(q), 1.0);
  const auto& mt = provenance_.metrics;
  if (mt.contains("sigma_scale") && mt["sigma_scale"].is_array() &&
      mt["sigma_scale"].size() == std::size_t(q))
    for (int j = 0; j < q; ++j) sigma_scale_[std::size_t(j)] = mt["sigma_scale"][std::size_t(j)].get<double>();
  net_ = std::make_unique<snn::Network>(std::move(m.network));
  session_ = std::make_unique<snn::InferenceSession>(*net_);
}

PredictionSummarySnn::~PredictionSummarySnn() = default;

const std::vector<snn::LayerStats>& PredictionSummarySnn::last_stats() const {
  return session_->stats();
}

SummaryOut PredictionSummarySnn::summarise_slots(
    std::uint64_t k, const std::vector<std::vector<Eigen::Vector3d>>& by_slot, bool calibrated) {
  SummaryOut out;
  begin_spikes();
  out.step = k;
  out.horizon = horizon_;
  for (const auto& p : by_slot) out.members += static_cast<int>(p.size()) == horizon_;
  if (out.members == 0) return out;  // as the teacher: nothing heard, nothing to summarise
  const std::vector<Eigen::Vector3d> c = PfcSummaryCoding::reference(by_slot, horizon_);
  session_->run(net_->encode_input(PfcSummaryCoding::inputs(net_->description(), by_slot)));
  keep_spikes("pfc_summary", *session_);
  std::vector<Eigen::Vector3d> corr;
  PfcSummaryCoding::split(net_->description(), session_->decoded(), corr, out.sigma);
  out.mean.resize(std::size_t(horizon_));
  for (int j = 0; j < horizon_; ++j) {
    out.mean[std::size_t(j)] = c[std::size_t(j)] + corr[std::size_t(j)];
    if (calibrated) out.sigma[std::size_t(j)] *= sigma_scale_[std::size_t(j)];
  }
  return out;
}

SummaryOut PredictionSummarySnn::summarise_members(
    std::uint64_t k, const std::vector<int>& members,
    const std::vector<std::vector<Eigen::Vector3d>>& predictions) {
  std::vector<std::vector<Eigen::Vector3d>> by_slot(static_cast<std::size_t>(slots_));
  for (std::size_t i = 0; i < predictions.size() && i < members.size(); ++i)
    if (members[i] >= 0 && members[i] < slots_ &&
        static_cast<int>(predictions[i].size()) == horizon_)
      by_slot[std::size_t(members[i])] = predictions[i];
  return summarise_slots(k, by_slot);
}

SummaryOut PredictionSummarySnn::summarise(
    std::uint64_t k, const std::vector<std::vector<Eigen::Vector3d>>& predictions) {
  std::vector<int> members(predictions.size());
  for (std::size_t i = 0; i < members.size(); ++i) members[i] = int(i);
  return summarise_members(k, members, predictions);
}

}  // namespace neuroservo::regions
