#include "neuroservo/regions/cerebellum_snn.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <neuroservo/geometry/spherical.hpp>

namespace neuroservo::regions {

std::vector<double> CerebellumCoding::inputs(const snn::NetworkDesc& d, const Eigen::Vector3d& s,
                                             double s_T, const Eigen::Vector3d& s_tilde_prev,
                                             const Eigen::Vector3d& d_overlap) {
  geometry::Spherical sp = geometry::to_spherical(s);
  if (sp.r == 0.0) {  // no direction in s: the angles of the last known one (eq. 15)
    const geometry::Spherical dir = geometry::to_spherical(d_overlap);
    sp.theta = dir.theta;
    sp.phi = dir.phi;
  }
  std::vector<double> v;
  v.reserve(d.input_coding.size());
  for (const snn::CodingDesc& c : d.input_coding) {
    const std::string& n = c.name;
    if (n == "s_r") v.push_back(sp.r);
    else if (n == "s_theta") v.push_back(sp.theta);
    else if (n == "s_phi") v.push_back(sp.phi);
    else if (n == "s_x") v.push_back(s.x());
    else if (n == "s_y") v.push_back(s.y());
    else if (n == "s_z") v.push_back(s.z());
    else if (n == "s_T") v.push_back(s_T);
    else if (n == "s_prev_x") v.push_back(s_tilde_prev.x());
    else if (n == "s_prev_y") v.push_back(s_tilde_prev.y());
    else if (n == "s_prev_z") v.push_back(s_tilde_prev.z());
    else throw std::invalid_argument("cerebellum network: unknown input '" + n + "'");
  }
  return v;
}

std::vector<double> CerebellumCoding::targets(const Eigen::Vector3d& tau_tilde,
                                              const Eigen::Vector3d& s_tilde) {
  std::vector<double> t;
  t.reserve(kOutputs.size());
  for (const Eigen::Vector3d* v : {&tau_tilde, &s_tilde})
    for (int i = 0; i < 3; ++i) {
      t.push_back(std::max((*v)(i), 0.0));
      t.push_back(std::max(-(*v)(i), 0.0));
    }
  return t;
}

CerebellumCoding::Decoded CerebellumCoding::decode(const std::vector<double>& o) {
  if (o.size() != kOutputs.size())
    throw std::invalid_argument("CerebellumCoding::decode: " + std::to_string(o.size()) +
                                " outputs, expected " + std::to_string(kOutputs.size()));
  Decoded d;
  for (int i = 0; i < 3; ++i) {
    d.tau_tilde(i) = o[2 * i] - o[2 * i + 1];
    d.s_tilde(i) = o[6 + 2 * i] - o[6 + 2 * i + 1];
  }
  return d;
}

Eigen::Vector3d CerebellumCoding::memory_input(bool inside_prev, const Eigen::Vector3d& s_prev,
                                               const Eigen::Vector3d& s, double s_T,
                                               const Eigen::Vector3d& d_overlap) {
  if (inside_prev) return s_prev;
  const double r = s.norm();
  return s_T * (r > 0.0 ? Eigen::Vector3d(s / r) : d_overlap);
}

void CerebellumCoding::check(const snn::NetworkDesc& d, const std::string& where) {
  auto names = [](const std::vector<snn::CodingDesc>& c) {
    std::string s;
    for (const auto& e : c) s += (s.empty() ? "" : ", ") + e.name;
    return s;
  };
  auto expect = [&](const std::vector<snn::CodingDesc>& got, auto want, const char* side) {
    bool ok = got.size() == want.size();
    for (size_t i = 0; ok && i < got.size(); ++i) ok = got[i].name == want[i];
    if (ok) return;
    std::string w;
    for (auto n : want) w += (w.empty() ? "" : ", ") + std::string(n);
    throw std::runtime_error(where + ": not a cerebellum network of this build: its " + side +
                             " coding is [" + names(got) + "], expected [" + w + "]");
  };
  if (d.module != "cerebellum")
    throw std::runtime_error(where + ": module '" + d.module + "', expected 'cerebellum'");
  bool has_r = false;
  for (const snn::CodingDesc& c : d.input_coding) {
    has_r = has_r || c.name == "s_r";
    if (std::find(kInputs.begin(), kInputs.end(), c.name) == kInputs.end()) {
      std::string w;
      for (auto n : kInputs) w += (w.empty() ? "" : ", ") + std::string(n);
      throw std::runtime_error(where + ": input '" + c.name + "' is not one of " + w);
    }
  }
  if (!has_r) throw std::runtime_error(where + ": has no input s_r (the gate compares r with s_T)");
  expect(d.output_coding, CerebellumCoding::kOutputs, "output");
  bool gate = false;
  for (const auto& l : d.layers) gate = gate || (l.name == "gate" && l.type == snn::LayerType::gate);
  if (!gate) throw std::runtime_error(where + ": has no comparison neuron (a gate layer 'gate')");
}

CerebellumSnn::CerebellumSnn(const std::string& model_path) : path_(model_path) {
  snn::Model m = snn::load_model(model_path, "cerebellum");
  CerebellumCoding::check(m.network.description(), "model file '" + model_path + "'");
  provenance_ = m.provenance;
  if (!provenance_.metrics.contains("s_T_um") || !provenance_.metrics["s_T_um"].is_number())
    throw std::runtime_error("model file '" + model_path +
                             "': provenance has no s_T_um (the s_T its gate was trained for)");
  s_T_ = provenance_.metrics["s_T_um"].get<double>();
  rule_ = CerebellumRule(s_T_);
  net_ = std::make_unique<snn::Network>(std::move(m.network));
  session_ = std::make_unique<snn::InferenceSession>(*net_);
  gate_layer_ = net_->description().index_of("gate");
}

CerebellumSnn::~CerebellumSnn() = default;

void CerebellumSnn::set_task(const task::TaskParams& task) {
  task.validate("task/goal");
  if (std::abs(task.s_T - s_T_) > 1e-9)
    throw std::invalid_argument("cerebellum snn model '" + path_ + "' was trained for s_T = " +
                                std::to_string(s_T_) + " um (its gate neuron's weights encode it), "
                                "the task asks s_T = " + std::to_string(task.s_T) +
                                " um: train a model for this s_T (neuroservo train cerebellum)");
}

void CerebellumSnn::reset() {
  rule_.reset();
  last_step_.reset();
}

const std::vector<snn::LayerStats>& CerebellumSnn::last_stats() const { return session_->stats(); }

std::vector<double> CerebellumRule::inputs(const snn::NetworkDesc& d, const Eigen::Vector3d& s) {
  const Eigen::Vector3d d_prev = m_.d_prev;
  const double r = s.norm();
  if (r > 0.0) m_.d_prev = s / r;
  const Eigen::Vector3d s_prev =
      CerebellumCoding::memory_input(m_.inside, m_.s_tilde, s, s_T_, d_prev);
  return CerebellumCoding::inputs(d, s, s_T_, s_prev, d_prev);
}

void CerebellumRule::update(bool active, const Eigen::Vector3d& s_tilde) {
  m_.inside = active;
  m_.s_tilde = active ? s_tilde : Eigen::Vector3d::Zero();
}

CerebellumOut CerebellumSnn::step(std::uint64_t k, const Eigen::Vector3d& s, bool valid) {
  CerebellumOut out;
  if (!valid || !s.allFinite()) return out;
  if (last_step_ && *last_step_ == k) {
    rule_ = rule_before_last_;
  } else {
    rule_before_last_ = rule_;
  }
  last_step_ = k;
  begin_spikes();
  session_->run(net_->encode_input(rule_.inputs(net_->description(), s)));
  keep_spikes("cerebellum", *session_);
  const auto d = CerebellumCoding::decode(session_->decoded());
  const long gate_spikes = session_->stats()[gate_layer_].spikes;  // layers[0] is the input
  out.active = gate_spikes < net_->steps();  // the comparison neuron did not silence every step
  rule_.update(out.active, d.s_tilde);
  if (out.active) {
    out.tau_tilde = d.tau_tilde;
    out.tau = task::Drive::repulsion(d.tau_tilde);
  }
  return out;
}

}  // namespace neuroservo::regions
