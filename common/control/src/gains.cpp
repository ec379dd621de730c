#include "neuroservo/control/gains.hpp"

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace neuroservo::control {

RepulsionParams ControlGains::repulsion_params(const task::TaskParams& task,
                                               const Eigen::Matrix3d& R_m) const {
  RepulsionParams p;
  p.K_rs = K_rs;
  p.K_rd = K_rd;
  p.R_m = R_m;
  p.s_T = task.s_T;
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

PredictiveParams ControlGains::predictive_params(const task::TaskParams& task,
                                                 const Eigen::Matrix3d& R_m) const {
  PredictiveParams p;
  p.K_ar = K_ar;
  p.R_m = R_m;
  p.s_T = task.s_T;
  p.sigma0 = sigma0;
  return p;
}

BaselineParams ControlGains::baseline_params(const task::TaskParams& task,
                                             const Eigen::Matrix3d& R_m) const {
  BaselineParams p;
  p.k_s = baseline_k_s;
  p.k_d = baseline_k_d;
  p.R_m = R_m;
  p.s_T = task.s_T;
  p.dt = dt;
  return p;
}

const io::Table<ControlGains>& ControlGains::table() {
  using G = ControlGains;
  const auto& rep = RepulsionParams::table();
  const auto& pre = PredictiveParams::table();
  const auto& base = BaselineParams::table();
  const auto& blocks = AttractionParams::block_gains_spec();
  static const io::Table<G> t{
      "ControlGains",
      {{&G::dt, rep.spec<double>("dt")},
       {&G::K_rs, rep.spec<Eigen::Matrix3d>("K_rs"), "repulsion"},
       {&G::K_rd, rep.spec<Eigen::Matrix3d>("K_rd"), "repulsion"},
       {&G::epsilon, rep.spec<double>("epsilon"), "repulsion"},
       {&G::K_ap, blocks.renamed("K_ap", "proportional gain per block [u_a, u_b, alpha_a, alpha_b] "
                                         "on x_{t-1} - x_t (eq. 16)"),
        "attraction"},
       {&G::K_ai, blocks.renamed("K_ai", "integral gain per block [u_a, u_b, alpha_a, alpha_b] "
                                         "on x_d - x_t (eq. 16)"),
        "attraction"},
       {&G::K_ar, pre.spec<Eigen::Matrix3d>("K_ar"), "predictive"},
       {&G::sigma0, pre.spec<double>("sigma0"), "predictive"},
       {&G::baseline_k_s, base.spec<double>("k_s"), "baseline"},
       {&G::baseline_k_d, base.spec<double>("k_d"), "baseline"}}};
  return t;
}

ControlGains parse_gains(io::ConfigReader& cfg) {
  // One source per task parameter: a stale copy here would silently disagree with the task.
  for (const char* key : {"s_T", "tau_max"}) {
    if (cfg.has(key))
      cfg.fail(key, std::string("is the task's, not the gains file's: set task.") + key +
                        " in the rig's config (rig.yaml `task:`; every loop takes it from "
                        "task/goal)");
  }
  ControlGains g;
  ControlGains::table().read(cfg, g, /*required=*/true);
  cfg.finish();
  return g;
}

ControlGains parse_gains(const std::string& yaml_text, const std::string& source) {
  auto cfg = io::ConfigReader::from_string(yaml_text, source);
  return parse_gains(cfg);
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
