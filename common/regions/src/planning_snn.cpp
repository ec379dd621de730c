#include "neuroservo/regions/planning_snn.hpp"

#include <neuroservo/control/drive.hpp>
#include <neuroservo/control/saturation.hpp>
#include <neuroservo/geometry/features.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

namespace neuroservo::regions {

namespace {

/// name → (base, push-pull half: +1 plus, −1 minus, 0 signed); "_fine" dropped from the base.
struct Parsed {
  std::string base;
  int half = 0;
  bool fine = false;
};
Parsed parse_name(std::string n) {
  Parsed p;
  auto ends = [&](const std::string& s) {
    return n.size() > s.size() && n.compare(n.size() - s.size(), s.size(), s) == 0;
  };
  if (ends("_plus")) {
    p.half = 1;
    n.resize(n.size() - 5);
  } else if (ends("_minus")) {
    p.half = -1;
    n.resize(n.size() - 6);
  }
  if (ends("_fine")) {
    n.resize(n.size() - 5);
    p.fine = true;
  }
  p.base = n;
  return p;
}

double half_of(double v, int half) { return half == 0 ? v : std::max(half * v, 0.0); }

bool is_angle(int i) { return i >= 8; }  // x = [u, v of a1, a2, b1, b2; α a1, a2, b1, b2]

double wrap(double a) { return std::remainder(a, 2 * M_PI); }

/// i of "<prefix><i>" with i in [0, n), else −1.
int index_of(const std::string& s, const std::string& prefix, int n) {
  if (s.size() <= prefix.size() || s.compare(0, prefix.size(), prefix) != 0) return -1;
  const std::string t = s.substr(prefix.size());
  if (t.empty() || t.size() > 2 || !std::all_of(t.begin(), t.end(), ::isdigit)) return -1;
  const int i = std::stoi(t);
  return i < n ? i : -1;
}

int axis_of(char c) { return c == 'x' ? 0 : c == 'y' ? 1 : c == 'z' ? 2 : -1; }

}  // namespace

PfcPlanCoding::Subnet PfcPlanCoding::parse(const std::string& name) {
  for (int i = 0; i < 3; ++i)
    if (name == kSubnets[i]) return Subnet(i);
  throw std::invalid_argument("pfc_plan subnet '" + name +
                              "' is not one of attraction, intrusion, saturation");
}

Eigen::VectorXd PfcPlanCoding::bounded(const Eigen::VectorXd& tau, double tau_max) {
  return control::saturate_norm(tau, tau_max);
}

Eigen::Vector3d PfcPlanCoding::bounded_tilde(const Eigen::Vector3d& t, double tau_max) {
  const double n = std::sqrt(2.0) * t.norm();  // |[−τ̃; τ̃; 0]|
  return n > tau_max ? Eigen::Vector3d(t * (tau_max / n)) : t;
}

std::vector<double> PfcPlanCoding::attraction_inputs(const snn::NetworkDesc& d,
                                                     const task::StateX& x,
                                                     const task::StateX& x_prev,
                                                     const task::StateX& x_d) {
  std::vector<double> v;
  v.reserve(d.input_coding.size());
  for (const snn::CodingDesc& c : d.input_coding) {
    const Parsed p = parse_name(c.name);
    const int i = index_of(p.base, p.base.empty() ? "" : p.base.substr(0, 1), 12);
    double val = 0;
    if (i >= 0 && p.base[0] == 'e') {
      val = x_d[i] - x[i];
    } else if (i >= 0 && p.base[0] == 'd') {
      val = x_prev[i] - x[i];
    } else if (i >= 0 && p.base[0] == 'x' && p.half == 0) {
      val = x[i];
    } else if (i >= 0 && is_angle(i) && (p.base[0] == 'c' || p.base[0] == 's') && p.half == 0) {
      val = p.base[0] == 'c' ? std::cos(x[i]) : std::sin(x[i]);  // no jump where α wraps at ±π
    } else {
      throw std::invalid_argument("pfc_plan attraction network: unknown input '" + c.name + "'");
    }
    if (is_angle(i) && (p.base[0] == 'e' || p.base[0] == 'd')) val = wrap(val);
    v.push_back(half_of(val, p.half));
  }
  return v;
}

std::vector<double> PfcPlanCoding::intrusion_inputs(const snn::NetworkDesc& d,
                                                    const SummaryOut& s, double s_T) {
  const int q = int(std::min(s.mean.size(), s.sigma.size()));
  std::vector<double> r(q);
  double r_min = std::numeric_limits<double>::infinity();
  for (int j = 0; j < q; ++j) {
    r[j] = s.mean[j].allFinite() ? s.mean[j].norm() : std::numeric_limits<double>::infinity();
    r_min = std::min(r_min, r[j]);
  }
  std::vector<double> v;
  v.reserve(d.input_coding.size());
  for (const snn::CodingDesc& c : d.input_coding) {
    const std::string& n = c.name;
    if (n == "r_min") {
      v.push_back(r_min);
      continue;
    }
    if (n == "s_T") {
      v.push_back(s_T);
      continue;
    }
    int j = -1;
    double val = 0;
    if ((j = index_of(n, "r", 10)) >= 1 && j <= q) {
      val = r[j - 1];
    } else if ((j = index_of(n, "sigma", 10)) >= 1 && j <= q) {
      val = s.sigma[j - 1];
    } else if (n.size() == 4 && n[0] == 'd' && n[2] == '_' && (j = n[1] - '0') >= 1 && j <= q &&
               axis_of(n[3]) >= 0) {
      const Eigen::Vector3d m = s.mean[j - 1];
      val = m.allFinite() && m.norm() > 0 ? m(axis_of(n[3])) / m.norm() : 0.0;
    } else {
      throw std::invalid_argument("pfc_plan intrusion network: unknown input '" + n +
                                  "' (or a step beyond the summary's " + std::to_string(q) + ")");
    }
    v.push_back(val);
  }
  return v;
}

std::vector<double> PfcPlanCoding::saturation_inputs(const snn::NetworkDesc& d,
                                                     const Eigen::VectorXd& tau_p1,
                                                     const Eigen::Vector3d& tau_tilde) {
  std::vector<double> v;
  v.reserve(d.input_coding.size());
  for (const snn::CodingDesc& c : d.input_coding) {
    const Parsed p = parse_name(c.name);
    const int i = index_of(p.base, "tau_p1_", 10);
    double val = 0;
    if (i >= 0 && i < tau_p1.size()) {
      val = tau_p1[i];
    } else if (p.base.size() == 8 && p.base.compare(0, 7, "tau_p2_") == 0 &&
               axis_of(p.base[7]) >= 0) {
      val = tau_tilde(axis_of(p.base[7]));
    } else {
      throw std::invalid_argument("pfc_plan saturation network: unknown input '" + c.name + "'");
    }
    v.push_back(half_of(val, p.half));
  }
  return v;
}

std::vector<PfcPlanCoding::OutputSlot> PfcPlanCoding::output_slots(const snn::NetworkDesc& d) {
  const auto& out = d.output_coding;
  std::vector<OutputSlot> slots;
  std::map<std::string, long> value_of;
  std::vector<bool> has_fine;
  bool seen_fine = false;
  for (std::size_t k = 0; k < out.size(); ++k) {
    const Parsed p = parse_name(out[k].name);
    const int half = k % 2 == 0 ? 1 : -1;
    if (p.half != half)
      throw std::runtime_error("pfc_plan output '" + out[k].name + "': expected a push-pull " +
                               (half > 0 ? "_plus" : "_minus") + " population here");
    if (half < 0 && parse_name(out[k - 1].name).base != p.base)
      throw std::runtime_error("pfc_plan output '" + out[k].name + "' does not pair with '" +
                               out[k - 1].name + "'");
    OutputSlot s;
    s.half = half;
    s.fine = p.fine;
    if (!p.fine) {
      if (seen_fine)
        throw std::runtime_error("pfc_plan output '" + out[k].name +
                                 "': coarse pairs come before the fine ones");
      if (half > 0) {
        value_of[p.base] = long(value_of.size());
        has_fine.push_back(false);
      }
      s.value = value_of.at(p.base);
    } else {
      seen_fine = true;
      const auto it = value_of.find(p.base);
      if (it == value_of.end())
        throw std::runtime_error("pfc_plan output '" + out[k].name + "': no coarse pair " +
                                 p.base + "_plus/_minus before it");
      if (half > 0 && has_fine[it->second])
        throw std::runtime_error("pfc_plan output '" + out[k].name + "': a second fine pair");
      if (half > 0) has_fine[it->second] = true;
      if (out[k].lo != 0 || !(out[k].hi > 0))
        throw std::runtime_error("pfc_plan output '" + out[k].name + "': a fine pair's range is [0, F]");
      s.value = it->second;
      s.fine_range = out[k].hi;
    }
    slots.push_back(s);
  }
  return slots;
}

std::vector<double> PfcPlanCoding::targets(const std::vector<OutputSlot>& slots,
                                           const Eigen::VectorXd& v) {
  // The fine part of each value that has a fine pair; the coarse pair codes the rest.
  Eigen::VectorXd fine = Eigen::VectorXd::Zero(v.size());
  for (const OutputSlot& s : slots) {
    if (s.value >= v.size())
      throw std::invalid_argument("pfc_plan targets: " + std::to_string(v.size()) +
                                  " values for an output coding of more");
    if (s.fine) fine[s.value] = std::clamp(v[s.value], -s.fine_range, s.fine_range);
  }
  std::vector<double> t;
  t.reserve(slots.size());
  for (const OutputSlot& s : slots) {
    const double x = s.fine ? fine[s.value] : v[s.value] - fine[s.value];
    t.push_back(std::max(s.half * x, 0.0));
  }
  return t;
}

Eigen::VectorXd PfcPlanCoding::decode(const std::vector<OutputSlot>& slots,
                                      const std::vector<double>& o) {
  if (o.size() != slots.size())
    throw std::invalid_argument("pfc_plan decode: " + std::to_string(o.size()) + " outputs for " +
                                std::to_string(slots.size()) + " populations");
  long n = 0;
  for (const OutputSlot& s : slots) n = std::max(n, s.value + 1);
  Eigen::VectorXd v = Eigen::VectorXd::Zero(n);
  for (std::size_t k = 0; k < slots.size(); ++k) v[slots[k].value] += slots[k].half * o[k];
  return v;
}

PfcPlanCoding::Subnet PfcPlanCoding::check(const snn::NetworkDesc& d, const std::string& where) {
  if (d.module != "pfc_plan")
    throw std::runtime_error(where + ": module '" + d.module + "', expected 'pfc_plan'");
  const auto& out = d.output_coding;
  std::string got;
  for (const auto& c : out) got += (got.empty() ? "" : ", ") + c.name;
  // Coarse pairs first (checked here by name), then any fine pairs (output_slots checks them).
  auto outputs_are = [&](const std::string& prefix, int n, bool axes) {
    if (out.size() < std::size_t(2 * n)) return false;
    if (out.size() > std::size_t(2 * n) && !parse_name(out[2 * n].name).fine) return false;
    for (int i = 0; i < n; ++i) {
      const std::string b = prefix + (axes ? std::string(1, "xyz"[i]) : std::to_string(i));
      if (out[2 * i].name != b + "_plus" || out[2 * i + 1].name != b + "_minus") return false;
    }
    return true;
  };
  Subnet s;
  if (outputs_are("tau_p1_", 10, false)) s = Subnet::attraction;
  else if (outputs_are("tau_p2_", 3, true)) s = Subnet::intrusion;
  else if (outputs_are("tau_p_", 10, false)) s = Subnet::saturation;
  else
    throw std::runtime_error(where + ": not a pfc_plan subnetwork of this build: its output coding "
                             "is [" + got + "], expected push-pull pairs tau_p1_0_plus, "
                             "tau_p1_0_minus, ... tau_p1_9_minus (attraction), tau_p2_x_plus ... "
                             "tau_p2_z_minus (intrusion: tau~) or tau_p_0_plus ... tau_p_9_minus "
                             "(saturation)");
  try {
    output_slots(d);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(where + ": " + e.what());
  }
  if (d.input_coding.empty()) throw std::runtime_error(where + ": has no input coding");
  // The input names are checked by computing them once on zeros.
  try {
    task::StateX z = task::StateX::Zero();
    SummaryOut su;
    su.members = 1;
    su.horizon = 9;
    su.mean.assign(9, Eigen::Vector3d::UnitZ());
    su.sigma.assign(9, 0.0);
    if (s == Subnet::attraction) attraction_inputs(d, z, z, z);
    if (s == Subnet::intrusion) intrusion_inputs(d, su, 400.0);
    if (s == Subnet::saturation) saturation_inputs(d, Eigen::VectorXd::Zero(10), Eigen::Vector3d::Zero());
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(where + ": " + e.what());
  }
  if (s == Subnet::intrusion) {
    bool gate = false, r_min = false;
    for (const auto& l : d.layers) gate = gate || (l.name == "gate" && l.type == snn::LayerType::gate);
    for (const auto& c : d.input_coding) r_min = r_min || c.name == "r_min";
    if (!gate || !r_min)
      throw std::runtime_error(where + ": an intrusion subnetwork needs the input r_min and a "
                               "comparison neuron (a gate layer 'gate') on it");
  }
  return s;
}

// ---- PlanSubnet -------------------------------------------------------------------------------

PlanSubnet::PlanSubnet(const std::string& path, PfcPlanCoding::Subnet expected) : path_(path) {
  snn::Model m = snn::load_model(path, "pfc_plan");
  const std::string where = "model file '" + path + "'";
  const auto s = PfcPlanCoding::check(m.network.description(), where);
  if (s != expected)
    throw std::runtime_error(where + ": is the " + PfcPlanCoding::name(s) +
                             " subnetwork, expected the " + PfcPlanCoding::name(expected) +
                             " one (neuroservo train pfc_plan --subnet " +
                             PfcPlanCoding::name(expected) + ")");
  provenance_ = m.provenance;
  for (const char* k : {"s_T_um", "tau_max"})
    if (!provenance_.metrics.contains(k) || !provenance_.metrics[k].is_number())
      throw std::runtime_error(where + ": provenance has no " + k +
                               " (the task its targets were made for)");
  net_ = std::make_unique<snn::Network>(std::move(m.network));
  session_ = std::make_unique<snn::InferenceSession>(*net_);
  if (s == PfcPlanCoding::Subnet::intrusion) gate_layer_ = net_->description().index_of("gate");
  slots_ = PfcPlanCoding::output_slots(net_->description());
}

PlanSubnet::~PlanSubnet() = default;

Eigen::VectorXd PlanSubnet::run(const std::vector<double>& inputs) {
  session_->run(net_->encode_input(inputs));
  return PfcPlanCoding::decode(slots_, session_->decoded());
}

const snn::NetworkDesc& PlanSubnet::description() const { return net_->description(); }
const std::vector<snn::LayerStats>& PlanSubnet::last_stats() const { return session_->stats(); }
long PlanSubnet::gate_spikes() const {
  return gate_layer_ < 0 ? -1 : session_->stats()[gate_layer_].spikes;  // stats[0]: the input
}
int PlanSubnet::steps() const { return net_->steps(); }

// ---- PlanningSnn ------------------------------------------------------------------------------

std::array<std::string, 3> PlanningSnn::model_paths(const std::string& pattern) {
  std::array<std::string, 3> out;
  for (int i = 0; i < 3; ++i) {
    std::string path = pattern;
    const std::string tag = "{subnet}";
    for (auto at = path.find(tag); at != std::string::npos; at = path.find(tag, at))
      path.replace(at, tag.size(), std::string(PfcPlanCoding::kSubnets[i]));
    out[i] = path;
  }
  return out;
}

PlanningSnn::PlanningSnn(const Calibration& calibration, const PlanningTeacher::Params& params,
                         const std::string& model_pattern)
    : PlanningSnn(calibration, params, model_paths(model_pattern)) {}

PlanningSnn::PlanningSnn(const Calibration& calibration, const PlanningTeacher::Params& params,
                         const std::array<std::string, 3>& paths)
    : cal_(calibration), params_(params) {
  cal_.validate();
  PlanningTeacher::Params::table().check(params);
  if (params.saturation != "priority")
    throw std::invalid_argument(
        "pfc_plan snn: saturation '" + params.saturation +
        "' needs the unbounded tau_p1, tau_p2; the snn backend's subnetworks output them bounded "
        "to tau_max, which leaves eq. 19 unchanged only with saturation: priority");
  for (int i = 0; i < 3; ++i)
    nets_[i] = std::make_unique<PlanSubnet>(paths[i], PfcPlanCoding::Subnet(i));
  const auto& m0 = nets_[0]->provenance().metrics;
  s_T_ = nets_[1]->provenance().metrics["s_T_um"].get<double>();
  tau_max_ = m0["tau_max"].get<double>();
  for (int i = 0; i < 3; ++i)
    if (std::abs(nets_[i]->provenance().metrics["tau_max"].get<double>() - tau_max_) > 1e-9)
      throw std::runtime_error("model file '" + nets_[i]->path() + "': trained for tau_max = " +
                               std::to_string(nets_[i]->provenance().metrics["tau_max"].get<double>()) +
                               ", the attraction subnetwork for " + std::to_string(tau_max_));
  params_.s_T = s_T_;
  params_.tau_max = tau_max_;
}

PlanningSnn::~PlanningSnn() = default;

void PlanningSnn::set_task(const task::TaskParams& task) {
  task.validate("task/goal");
  if (std::abs(task.s_T - s_T_) > 1e-9 || std::abs(task.tau_max - tau_max_) > 1e-9)
    throw std::invalid_argument(
        "pfc_plan snn models ('" + nets_[0]->path() + "', ...) were trained for s_T = " +
        std::to_string(s_T_) + " um, tau_max = " + std::to_string(tau_max_) +
        " (the intrusion gate's weights and the bounded targets encode them), the task asks s_T "
        "= " + std::to_string(task.s_T) + " um, tau_max = " + std::to_string(task.tau_max) +
        ": train models for this task (neuroservo train pfc_plan on a dataset of this task)");
}

void PlanningSnn::reset() { rules_.reset(); }

Eigen::VectorXd PlanningSnn::attraction(const task::StateX& x, const task::StateX& x_prev,
                                        const task::StateX& x_d) {
  auto& n = *nets_[0];
  Eigen::VectorXd out = n.run(PfcPlanCoding::attraction_inputs(n.description(), x, x_prev, x_d));
  keep_spikes("pfc_plan/attraction", n.session());
  return out;
}

Eigen::Vector3d PlanningSnn::intrusion(const SummaryOut& summary) {
  if (summary.members < 1 || summary.mean.empty()) return Eigen::Vector3d::Zero();
  auto& n = *nets_[1];
  Eigen::VectorXd out = n.run(PfcPlanCoding::intrusion_inputs(n.description(), summary, s_T_));
  keep_spikes("pfc_plan/intrusion", n.session());
  return out;
}

Eigen::VectorXd PlanningSnn::saturation(const Eigen::VectorXd& tau_p1,
                                        const Eigen::Vector3d& tau_tilde) {
  auto& n = *nets_[2];
  Eigen::VectorXd out = n.run(PfcPlanCoding::saturation_inputs(n.description(), tau_p1, tau_tilde));
  keep_spikes("pfc_plan/saturation", n.session());
  return out;
}

control::PlannerOutput PlanningSnn::step(std::uint64_t k, const task::StateX& x,
                                         const task::StateX& x_d,
                                         const std::optional<SummaryOut>& summary,
                                         const task::ViewFlags& valid) {
  if (!x.allFinite()) throw std::invalid_argument("PlanningSnn::step: x_t is not finite");
  if (!x_d.allFinite()) throw std::invalid_argument("PlanningSnn::step: x_d is not finite");
  begin_spikes();
  // Rule: x_{t−1} per step, as PlanningTeacher (a re-published step answers the same).
  const task::StateX x_prev = rules_.begin(k, x, valid);

  control::PlannerOutput out;
  out.tau_p1 = attraction(x, x_prev, x_d);  // network: eq. 16, bounded to τ_max
  // Rules: the blind policy, the hidden partner, the stall retreat and the tangential boundary
  // attraction, as PlanningTeacher (AttractionRules).
  rules_.apply(k, out.tau_p1, x, summary, valid, params_,
               [&](int, int c, const Eigen::Vector3d& t) -> Eigen::Vector3d {
                 // Only camera c sees the object: keep the motion that camera sees (the
                 // minimum-norm part in its image plane), so the held estimate of the hidden
                 // coordinate stays true.
                 const Eigen::Matrix<double, 2, 3> Jc = cal_.J_u.block<2, 3>(2 * c, 0);
                 return Jc.transpose() * (Jc * Jc.transpose()).ldlt().solve(Jc * t);
               });
  if (rules_.retreating()) out.tau_p1 = PfcPlanCoding::bounded(out.tau_p1, tau_max_);
  // Network: eq. 17 with its gate (rule: no summary, no input, no repulsion).
  const Eigen::Vector3d tilde = summary ? intrusion(*summary) : Eigen::Vector3d::Zero();
  out.tau_p2 = control::repulsion_drive(tilde);
  // Network: eq. 19; rule: never beyond the task's τ_max.
  out.tau_p = PfcPlanCoding::bounded(saturation(out.tau_p1, tilde), tau_max_);
  return out;
}

}  // namespace neuroservo::regions
