#include "neuroservo/regions/prediction_snn.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace neuroservo::regions {

std::string PfcPredictCoding::output_name(int j, int axis) {
  return "p" + std::to_string(j + 1) + "_" + std::string(1, "xyz"[axis]);
}

std::vector<double> PfcPredictCoding::inputs(const snn::NetworkDesc& d,
                                             const std::array<Eigen::Vector3d, kHistory>& h) {
  const Eigen::Vector3d& s = h[kHistory - 1];
  std::vector<double> v;
  v.reserve(d.input_coding.size());
  for (const snn::CodingDesc& c : d.input_coding) {
    const std::string& n = c.name;
    if (n.size() >= 4 && n[0] == 'd' && n[1] >= '1' && n[1] <= '4' && n[2] == '_') {
      const int k = n[1] - '0';
      const int a = n[3] == 'x' ? 0 : n[3] == 'y' ? 1 : n[3] == 'z' ? 2 : -1;
      const std::string tail = n.substr(4);
      if (a >= 0 && (tail.empty() || tail == "_plus" || tail == "_minus")) {
        const double d = s(a) - h[kHistory - 1 - k](a);
        v.push_back(tail.empty() ? d : std::max(tail == "_plus" ? d : -d, 0.0));
        continue;
      }
    }
    if (n == "s_x") v.push_back(s.x());
    else if (n == "s_y") v.push_back(s.y());
    else if (n == "s_z") v.push_back(s.z());
    else if (n == "s_r") v.push_back(s.norm());
    else throw std::invalid_argument("pfc_predict network: unknown input '" + n + "'");
  }
  return v;
}

bool PfcPredictCoding::push_pull_outputs(const snn::NetworkDesc& d) {
  return !d.output_coding.empty() && d.output_coding[0].name == output_name(0, 0) + "_plus";
}

std::vector<double> PfcPredictCoding::targets(const snn::NetworkDesc& d, const Eigen::Vector3d& s_t,
                                              const std::vector<Eigen::Vector3d>& next) {
  const bool pp = push_pull_outputs(d);
  std::vector<double> t;
  t.reserve((pp ? 6 : 3) * next.size());
  for (const Eigen::Vector3d& n : next)
    for (int a = 0; a < 3; ++a) {
      const double v = n(a) - s_t(a);
      if (pp) {
        t.push_back(std::max(v, 0.0));
        t.push_back(std::max(-v, 0.0));
      } else {
        t.push_back(v);
      }
    }
  return t;
}

std::vector<double> PfcPredictCoding::changes(const snn::NetworkDesc& d,
                                              const std::vector<double>& o) {
  if (!push_pull_outputs(d)) return o;
  std::vector<double> v(o.size() / 2);
  for (size_t i = 0; i < v.size(); ++i) v[i] = o[2 * i] - o[2 * i + 1];
  return v;
}

std::vector<Eigen::Vector3d> PfcPredictCoding::decode(const snn::NetworkDesc& d,
                                                      const std::vector<double>& outputs,
                                                      const Eigen::Vector3d& s_t) {
  const std::vector<double> o = changes(d, outputs);
  if (o.empty() || o.size() % 3 != 0)
    throw std::invalid_argument("PfcPredictCoding::decode: " + std::to_string(o.size()) +
                                " changes, expected 3 a predicted step");
  std::vector<Eigen::Vector3d> p;
  for (size_t j = 0; j < o.size() / 3; ++j)
    p.emplace_back(s_t + Eigen::Vector3d(o[3 * j], o[3 * j + 1], o[3 * j + 2]));
  return p;
}

int PfcPredictCoding::horizon(const snn::NetworkDesc& d) {
  return static_cast<int>(d.output_coding.size() / (push_pull_outputs(d) ? 6 : 3));
}

namespace {
/// d1_x_plus → d1_x (a push-pull half: the positive or negative part of the change).
std::string plain(const std::string& n) {
  for (const std::string suffix : {"_plus", "_minus"})
    if (n.size() > suffix.size() && n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0)
      return n.substr(0, n.size() - suffix.size());
  return n;
}
}  // namespace

void PfcPredictCoding::check(const snn::NetworkDesc& d, const std::string& where) {
  if (d.module != "pfc_predict")
    throw std::runtime_error(where + ": module '" + d.module + "', expected 'pfc_predict'");
  for (const snn::CodingDesc& c : d.input_coding)
    if (std::find(kInputs.begin(), kInputs.end(), c.name) == kInputs.end() &&
        std::find(kInputs.begin(), kInputs.end(), plain(c.name)) == kInputs.end()) {
      std::string w;
      for (auto n : kInputs) w += (w.empty() ? "" : ", ") + std::string(n);
      throw std::runtime_error(where + ": input '" + c.name + "' is not one of " + w +
                               " (a prediction member codes the changes s_t - s_{t-k})");
    }
  if (d.input_coding.empty()) throw std::runtime_error(where + ": has no input coding");
  const auto& out = d.output_coding;
  const bool pp = push_pull_outputs(d);
  const size_t per = pp ? 6 : 3;
  bool ok = !out.empty() && out.size() % per == 0;
  for (size_t i = 0; ok && i < out.size(); ++i) {
    const std::string base = output_name(int(i / per), int((i % per) / (pp ? 2 : 1)));
    ok = out[i].name == (pp ? base + (i % 2 == 0 ? "_plus" : "_minus") : base);
  }
  if (!ok) {
    std::string got;
    for (const auto& c : out) got += (got.empty() ? "" : ", ") + c.name;
    throw std::runtime_error(where + ": not a pfc_predict network of this build: its output "
                             "coding is [" + got + "], expected p1_x, p1_y, p1_z, ..., pq_z "
                             "(the changes s_{t+j} - s_t), or each as a pair p1_x_plus, "
                             "p1_x_minus, ...");
  }
  bool lsm = false;
  for (const auto& l : d.layers) lsm = lsm || l.type == snn::LayerType::lsm;
  if (!lsm) throw std::runtime_error(where + ": has no LSM layer (a member is LSM + readout)");
}

PfcPredictCoding::Variant PfcPredictCoding::variant(const snn::NetworkDesc& preset, int member) {
  if (member < 0)
    throw std::invalid_argument("pfc_predict member index must be >= 0, got " +
                                std::to_string(member));
  // λ factors: member 0 is the preset; the others make the reservoir sparser or denser
  // (connection probability C exp(−(D/λ)²)).
  static constexpr double kLambda[] = {1.0, 0.75, 1.25, 0.875, 1.125};
  Variant v;
  for (const auto& l : preset.layers)
    if (l.type == snn::LayerType::lsm) {
      v.lsm_seed = l.seed + 1000003ull * std::uint64_t(member);
      v.lambda = l.lambda * kLambda[member % 5];
    }
  v.init_seed = preset.seed + std::uint64_t(member);
  return v;
}

snn::NetworkDesc PfcPredictCoding::member_description(const snn::NetworkDesc& preset, int member) {
  const Variant v = variant(preset, member);
  nlohmann::json j = preset.source;
  j["seed"] = v.init_seed;
  if (member > 0) j["name"] = j.value("name", std::string("pfc_predict")) + "_m" + std::to_string(member);
  for (auto& l : j["layers"])
    if (l.value("type", std::string()) == "lsm") {
      l["seed"] = v.lsm_seed;
      l["lambda"] = v.lambda;
    }
  return snn::parse_description(j);
}

std::array<Eigen::Vector3d, PfcPredictCoding::kHistory> PredictionMemberSnn::fill_history(
    const std::map<std::uint64_t, Eigen::Vector3d>& known, std::uint64_t k) {
  constexpr int H = PfcPredictCoding::kHistory;
  if (known.empty()) throw std::invalid_argument("fill_history: no known distance");
  // Least-squares line s(τ) = a + b τ over the known steps, τ = step − k.
  double n = 0, st = 0, stt = 0;
  Eigen::Vector3d sy = Eigen::Vector3d::Zero(), sty = Eigen::Vector3d::Zero();
  for (const auto& [step, v] : known) {
    const double t = double(step) - double(k);
    n += 1;
    st += t;
    stt += t * t;
    sy += v;
    sty += t * v;
  }
  const double det = n * stt - st * st;
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  if (known.size() >= 2 && det > 1e-12) b = (n * sty - st * sy) / det;
  const Eigen::Vector3d a = (sy - b * st) / n;
  std::array<Eigen::Vector3d, H> h;
  for (int i = 0; i < H; ++i) {
    const std::int64_t step = std::int64_t(k) - (H - 1 - i);
    const auto it = step >= 0 ? known.find(std::uint64_t(step)) : known.end();
    h[i] = it != known.end() ? it->second : Eigen::Vector3d(a + b * double(step - std::int64_t(k)));
  }
  return h;
}

PredictionMemberSnn::PredictionMemberSnn(const std::string& model_path, int member, int horizon)
    : path_(model_path), member_(member), horizon_(horizon) {
  snn::Model m = snn::load_model(model_path, "pfc_predict");
  const std::string where = "model file '" + model_path + "'";
  PfcPredictCoding::check(m.network.description(), where);
  provenance_ = m.provenance;
  const int q = PfcPredictCoding::horizon(m.network.description());
  if (q != horizon)
    throw std::runtime_error(where + ": predicts q = " + std::to_string(q) +
                             " steps, the config's horizon is " + std::to_string(horizon));
  if (provenance_.metrics.contains("member") && provenance_.metrics["member"].is_number_integer() &&
      provenance_.metrics["member"].get<int>() != member)
    throw std::runtime_error(where + ": was trained as member " +
                             std::to_string(provenance_.metrics["member"].get<int>()) +
                             ", this is member " + std::to_string(member) +
                             " (members differ in their LSM: train one a member with "
                             "neuroservo train pfc_predict --member i)");
  net_ = std::make_unique<snn::Network>(std::move(m.network));
  session_ = std::make_unique<snn::InferenceSession>(*net_);
}

PredictionMemberSnn::~PredictionMemberSnn() = default;

const std::vector<snn::LayerStats>& PredictionMemberSnn::last_stats() const {
  return session_->stats();
}

std::vector<Eigen::Vector3d> PredictionMemberSnn::step(std::uint64_t k, const Eigen::Vector3d& s,
                                                       bool valid) {
  constexpr int H = PfcPredictCoding::kHistory;
  begin_spikes();
  past_.erase(past_.lower_bound(k), past_.end());
  if (valid && s.allFinite()) past_[k] = s;
  while (!past_.empty() && past_.begin()->first + std::uint64_t(H) <= k) past_.erase(past_.begin());
  if (past_.empty()) return {};
  const auto h = fill_history(past_, k);
  session_->run(net_->encode_input(PfcPredictCoding::inputs(net_->description(), h)));
  if (recording_spikes()) keep_spikes("pfc_predict/m" + std::to_string(member_), *session_);
  return PfcPredictCoding::decode(net_->description(), session_->decoded(), h[H - 1]);
}

}  // namespace neuroservo::regions
