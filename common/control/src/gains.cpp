#include "neuroservo/control/gains.hpp"

#include <yaml-cpp/yaml.h>

#include "checks.hpp"

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace neuroservo::control {

RepulsionParams ControlGains::repulsion_params(const Eigen::Matrix3d& R_m) const {
  RepulsionParams p;
  p.K_rs = K_rs;
  p.K_rd = K_rd;
  p.R_m = R_m;
  p.s_T = s_T;
  p.epsilon = epsilon;
  p.dt = dt;
  return p;
}

AttractionParams ControlGains::attraction_params(const ImageJacobians& J) const {
  AttractionParams p;
  p.K_ap = AttractionParams::block_diagonal(K_ap);
  p.K_ai = AttractionParams::block_diagonal(K_ai);
  p.jacobians = J;
  return p;
}

PredictiveParams ControlGains::predictive_params(const Eigen::Matrix3d& R_m) const {
  PredictiveParams p;
  p.K_ar = K_ar;
  p.R_m = R_m;
  p.s_T = s_T;
  p.sigma0 = sigma0;
  return p;
}

BaselineParams ControlGains::baseline_params(const Eigen::Matrix3d& R_m) const {
  BaselineParams p;
  p.k_s = baseline_k_s;
  p.k_d = baseline_k_d;
  p.R_m = R_m;
  p.s_T = s_T;
  p.dt = dt;
  return p;
}

namespace {

struct Reader {
  std::string source;

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw std::invalid_argument(source + ": " + key + ": " + what);
  }
  YAML::Node child(const YAML::Node& parent, const std::string& section,
                   const std::string& key) const {
    const std::string full = section.empty() ? key : section + "." + key;
    if (!parent.IsMap()) fail(section.empty() ? "<root>" : section, "must be a map");
    YAML::Node n = parent[key];
    if (!n) fail(full, "missing");
    return n;
  }
  double number(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) fail(key, "must be a number");
    try {
      return n.as<double>();
    } catch (const YAML::Exception&) {
      fail(key, "must be a number, got '" + n.Scalar() + "'");
    }
  }
  double scalar(const YAML::Node& parent, const std::string& section, const std::string& key) const {
    return number(child(parent, section, key), section.empty() ? key : section + "." + key);
  }
  /// 3×3 as a list of 3 rows of 3 numbers, or a list of 3 numbers for a diagonal.
  Eigen::Matrix3d matrix3(const YAML::Node& parent, const std::string& section,
                          const std::string& key) const {
    const std::string full = section + "." + key;
    const YAML::Node n = child(parent, section, key);
    const std::string shape = "must be 3 numbers (diagonal) or 3 rows of 3 numbers";
    if (!n.IsSequence() || n.size() != 3) fail(full, shape);
    Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
    if (n[0].IsScalar()) {
      for (int i = 0; i < 3; ++i) m(i, i) = number(n[i], full + "[" + std::to_string(i) + "]");
      return m;
    }
    for (int i = 0; i < 3; ++i) {
      if (!n[i].IsSequence() || n[i].size() != 3) fail(full, shape);
      for (int j = 0; j < 3; ++j) {
        m(i, j) = number(n[i][j], full + "[" + std::to_string(i) + "][" + std::to_string(j) + "]");
      }
    }
    return m;
  }
  std::array<double, 4> blocks(const YAML::Node& parent, const std::string& section,
                               const std::string& key) const {
    const std::string full = section + "." + key;
    const YAML::Node n = child(parent, section, key);
    if (!n.IsSequence() || n.size() != 4) {
      fail(full, "must be 4 numbers, one per block [u_a, u_b, alpha_a, alpha_b]");
    }
    std::array<double, 4> a{};
    for (int i = 0; i < 4; ++i) a[i] = number(n[i], full + "[" + std::to_string(i) + "]");
    return a;
  }
};

/// Runs a Params check and re-throws its message prefixed with the file and YAML key.
template <typename F>
void check_as(const Reader& rd, const std::string& key, F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    rd.fail(key, e.what());
  }
}

}  // namespace

ControlGains parse_gains(const std::string& yaml_text, const std::string& source) {
  Reader rd{source};
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(source + ": not valid YAML: " + e.what());
  }
  ControlGains g;
  g.dt = rd.scalar(root, "", "dt");
  g.s_T = rd.scalar(root, "", "s_T");
  g.tau_max = rd.scalar(root, "", "tau_max");
  const YAML::Node rep = rd.child(root, "", "repulsion");
  g.K_rs = rd.matrix3(rep, "repulsion", "K_rs");
  g.K_rd = rd.matrix3(rep, "repulsion", "K_rd");
  g.epsilon = rd.scalar(rep, "repulsion", "epsilon");
  const YAML::Node att = rd.child(root, "", "attraction");
  g.K_ap = rd.blocks(att, "attraction", "K_ap");
  g.K_ai = rd.blocks(att, "attraction", "K_ai");
  const YAML::Node pre = rd.child(root, "", "predictive");
  g.K_ar = rd.matrix3(pre, "predictive", "K_ar");
  g.sigma0 = rd.scalar(pre, "predictive", "sigma0");
  const YAML::Node base = rd.child(root, "", "baseline");
  g.baseline_k_s = rd.scalar(base, "baseline", "k_s");
  g.baseline_k_d = rd.scalar(base, "baseline", "k_d");

  // Validate through the controllers' own checks, naming the YAML key.
  check_as(rd, "dt", [&] { detail::check_positive("dt", g.dt); });
  check_as(rd, "s_T", [&] { detail::check_positive("s_T", g.s_T); });
  check_as(rd, "tau_max", [&] { detail::check_positive("tau_max", g.tau_max); });
  check_as(rd, "repulsion", [&] { RepulsionController c(g.repulsion_params()); });
  check_as(rd, "predictive", [&] { PredictiveRepulsion c(g.predictive_params()); });
  check_as(rd, "baseline", [&] { BaselineSpringDamper c(g.baseline_params()); });
  check_as(rd, "attraction.K_ap", [&] { AttractionParams::block_diagonal(g.K_ap); });
  check_as(rd, "attraction.K_ai", [&] { AttractionParams::block_diagonal(g.K_ai); });
  return g;
}

ControlGains load_gains(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read gains file '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_gains(ss.str(), path);
}

namespace {
void emit_matrix(YAML::Emitter& e, const Eigen::Matrix3d& m) {
  e << YAML::BeginSeq;
  for (int i = 0; i < 3; ++i) {
    e << YAML::Flow << YAML::BeginSeq;
    for (int j = 0; j < 3; ++j) e << m(i, j);
    e << YAML::EndSeq;
  }
  e << YAML::EndSeq;
}
void emit_blocks(YAML::Emitter& e, const std::array<double, 4>& a) {
  e << YAML::Flow << YAML::BeginSeq << a[0] << a[1] << a[2] << a[3] << YAML::EndSeq;
}
}  // namespace

void write_gains_yaml(std::ostream& out, const ControlGains& g, const std::string& header) {
  std::istringstream hs(header);
  for (std::string line; std::getline(hs, line);) out << "# " << line << "\n";
  YAML::Emitter e;
  e.SetDoublePrecision(10);
  e << YAML::BeginMap;
  e << YAML::Key << "dt" << YAML::Value << g.dt << YAML::Comment("control period [s]");
  e << YAML::Key << "s_T" << YAML::Value << g.s_T << YAML::Comment("region thickness [um]");
  e << YAML::Key << "tau_max" << YAML::Value << g.tau_max << YAML::Comment("drive norm bound");
  e << YAML::Key << "repulsion" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "K_rs" << YAML::Value;
  emit_matrix(e, g.K_rs);
  e << YAML::Key << "K_rd" << YAML::Value;
  emit_matrix(e, g.K_rd);
  e << YAML::Key << "epsilon" << YAML::Value << g.epsilon << YAML::EndMap;
  e << YAML::Key << "attraction" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "K_ap" << YAML::Value;
  emit_blocks(e, g.K_ap);
  e << YAML::Key << "K_ai" << YAML::Value;
  emit_blocks(e, g.K_ai);
  e << YAML::EndMap;
  e << YAML::Key << "predictive" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "K_ar" << YAML::Value;
  emit_matrix(e, g.K_ar);
  e << YAML::Key << "sigma0" << YAML::Value << g.sigma0 << YAML::EndMap;
  e << YAML::Key << "baseline" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "k_s" << YAML::Value << g.baseline_k_s;
  e << YAML::Key << "k_d" << YAML::Value << g.baseline_k_d << YAML::EndMap;
  e << YAML::EndMap;
  out << e.c_str() << "\n";
}

void save_gains(const std::string& path, const ControlGains& g, const std::string& header) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write gains file '" + path + "'");
  write_gains_yaml(out, g, header);
  if (!out) throw std::runtime_error("failed writing gains file '" + path + "'");
}

}  // namespace neuroservo::control
