#include "neuroservo/regions/calibration.hpp"

#include <yaml-cpp/yaml.h>

#include <Eigen/QR>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace neuroservo::regions {

namespace {

std::string fmt(double v) {
  std::ostringstream os;
  os << std::setprecision(12) << v;
  return os.str();
}

template <class M>
int rank_of(const M& m) {
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr{Eigen::MatrixXd(m)};
  qr.setThreshold(1e-9);
  return static_cast<int>(qr.rank());
}

struct Reader {
  YAML::Node root;
  std::string origin;
  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw std::invalid_argument(origin + ": " + key + ": " + what);
  }
  YAML::Node need(const std::string& key) const {
    if (!root[key]) fail(key, "is required");
    return root[key];
  }
  double number(const YAML::Node& n, const std::string& key) const {
    try {
      return n.as<double>();
    } catch (const YAML::Exception&) {
      fail(key, "must be a number, got '" + YAML::Dump(n) + "'");
    }
  }
  Eigen::MatrixXd matrix(const std::string& key, int rows, int cols) const {
    const YAML::Node n = need(key);
    const std::string shape = std::to_string(rows) + " rows of " + std::to_string(cols) + " numbers";
    if (!n.IsSequence() || static_cast<int>(n.size()) != rows) fail(key, "must be " + shape);
    Eigen::MatrixXd m(rows, cols);
    for (int r = 0; r < rows; ++r) {
      if (!n[r].IsSequence() || static_cast<int>(n[r].size()) != cols) fail(key, "must be " + shape);
      for (int c = 0; c < cols; ++c)
        m(r, c) = number(n[r][c], key + "[" + std::to_string(r) + "][" + std::to_string(c) + "]");
    }
    return m;
  }
  std::array<double, 2> pair(const std::string& key) const {
    const YAML::Node n = need(key);
    if (!n.IsSequence() || n.size() != 2) fail(key, "must be a list of 2 numbers");
    return {number(n[0], key + "[0]"), number(n[1], key + "[1]")};
  }
};

}  // namespace

void Calibration::validate() const {
  if (!J_u.allFinite()) throw std::invalid_argument("Calibration.J_u must be finite");
  if (rank_of(J_u) < 3)
    throw std::invalid_argument("Calibration.J_u must have rank 3 (two cameras resolving x, y, z)");
  for (int o = 0; o < 2; ++o) {
    const std::string name = std::string("Calibration.J_alpha_") + "ab"[o];
    // Finite only: at pitch 0 a horizontal axis seen by horizontal cameras makes yaw invisible in
    // α, so a calibration taken there is honestly rank 1 (PlanningTeacher handles that).
    if (!J_alpha[o].allFinite()) throw std::invalid_argument(name + " must be finite");
    if (!(radius_um[o] > 0) || !std::isfinite(radius_um[o]))
      throw std::invalid_argument("Calibration.radius_um[" + std::to_string(o) +
                                  "] must be finite and > 0, got " + fmt(radius_um[o]));
    if (!(length_um[o] > 0))
      throw std::invalid_argument("Calibration.length_um[" + std::to_string(o) +
                                  "] must be > 0 (.inf: semi-infinite), got " + fmt(length_um[o]));
    if (!std::isfinite(v0_px[o]))
      throw std::invalid_argument("Calibration.v0_px[" + std::to_string(o) + "] must be finite");
  }
  for (int c = 0; c < 2; ++c)
    if (!(std::abs(J_u(2 * c + 1, 2)) > 0))
      throw std::invalid_argument("Calibration.J_u: row v" + std::to_string(c + 1) +
                                  " must depend on z (cameras look horizontally)");
}

double Calibration::px_per_um(int camera) const {
  if (camera != 0 && camera != 1)
    throw std::invalid_argument("Calibration::px_per_um: camera must be 0 or 1, got " +
                                std::to_string(camera));
  return std::abs(J_u(2 * camera + 1, 2));
}

control::ImageJacobians Calibration::jacobians(int object) const {
  control::ImageJacobians j;
  j.Ju = J_u;
  j.Jalpha = J_alpha.at(static_cast<std::size_t>(object));
  return j;
}

Calibration parse_calibration(const std::string& yaml_text, const std::string& origin) {
  Reader rd;
  rd.origin = origin;
  try {
    rd.root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(origin + ": not valid YAML: " + e.what());
  }
  if (!rd.root.IsMap()) throw std::invalid_argument(origin + ": must be a YAML map");
  static const char* kKeys[] = {"J_u", "J_alpha_a", "J_alpha_b", "radius_um", "length_um",
                                "v0_px", "source"};
  for (const auto& kv : rd.root) {
    const auto k = kv.first.as<std::string>();
    bool known = false;
    for (const char* kk : kKeys) known = known || k == kk;
    if (!known)
      rd.fail(k, "unknown key (allowed: J_u, J_alpha_a, J_alpha_b, radius_um, length_um, v0_px, "
                 "source)");
  }
  Calibration c;
  c.J_u = rd.matrix("J_u", 4, 3);
  c.J_alpha[0] = rd.matrix("J_alpha_a", 2, 2);
  c.J_alpha[1] = rd.matrix("J_alpha_b", 2, 2);
  c.radius_um = rd.pair("radius_um");
  c.length_um = rd.pair("length_um");
  c.v0_px = rd.pair("v0_px");
  if (rd.root["source"]) c.source = rd.root["source"].as<std::string>();
  try {
    c.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(origin + ": " + e.what());
  }
  return c;
}

Calibration load_calibration(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read calibration file '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_calibration(ss.str(), path);
}

void write_calibration(std::ostream& out, const Calibration& c, const std::string& header) {
  c.validate();
  std::istringstream h(header);
  for (std::string line; std::getline(h, line);) out << "# " << line << "\n";
  auto row = [&](auto r) {
    out << "  - [";
    for (int i = 0; i < r.size(); ++i) out << (i ? ", " : "") << fmt(r[i]);
    out << "]\n";
  };
  auto pair = [&](const std::array<double, 2>& p) {
    auto v = [](double x) { return std::isinf(x) ? std::string(".inf") : fmt(x); };
    out << "[" << v(p[0]) << ", " << v(p[1]) << "]\n";
  };
  out << "source: \"" << c.source << "\"\n";
  out << "J_u:  # px/um: rows u1, v1, u2, v2; columns x, y, z\n";
  for (int r = 0; r < 4; ++r) row(Eigen::RowVector3d(c.J_u.row(r)));
  for (int o = 0; o < 2; ++o) {
    out << "J_alpha_" << "ab"[o] << ":  # rad/rad: rows alpha1, alpha2; columns yaw, pitch\n";
    for (int r = 0; r < 2; ++r) row(Eigen::RowVector2d(c.J_alpha[o].row(r)));
  }
  out << "radius_um: ";
  pair(c.radius_um);
  out << "length_um: ";
  pair(c.length_um);
  out << "v0_px: ";
  pair(c.v0_px);
}

void save_calibration(const std::string& path, const Calibration& c, const std::string& header) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write calibration file '" + path + "'");
  write_calibration(out, c, header);
}

}  // namespace neuroservo::regions
