#include "neuroservo/regions/calibration.hpp"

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

bool has_rank_3(const Eigen::Matrix<double, 4, 3>& m) { return m.allFinite() && rank_of(m) >= 3; }

}  // namespace

const io::Table<Calibration>& Calibration::table() {
  using C = Calibration;
  static const io::Table<C> t{
      "Calibration",
      {{&C::J_u, {"J_u", io::finite(), "px/µm",
                  "image Jacobian: rows u1, v1, u2, v2; columns x, y, z",
                  {"have rank 3 (two cameras resolving x, y, z)", &has_rank_3}}},
       // Finite only: at pitch 0 a horizontal axis seen by horizontal cameras makes yaw invisible
       // in α, so a calibration taken there is honestly rank 1 (PlanningTeacher handles that).
       {[](C& c) -> Eigen::Matrix2d& { return c.J_alpha[0]; },
        {"J_alpha_a", io::finite(), "rad/rad",
         "object a's angle Jacobian: rows alpha1, alpha2; columns yaw, pitch"}},
       {[](C& c) -> Eigen::Matrix2d& { return c.J_alpha[1]; },
        {"J_alpha_b", io::finite(), "rad/rad",
         "object b's angle Jacobian: rows alpha1, alpha2; columns yaw, pitch"}},
       {&C::radius_um, {"radius_um", io::positive(), "µm", "radius R of a, b"}},
       {&C::length_um, {"length_um", io::positive().or_infinite(), "µm",
                        "length L of a, b (.inf: semi-infinite)"}},
       {&C::v0_px, {"v0_px", io::finite(), "px", "principal-point row per camera [cam1, cam2]"}}}};
  return t;
}

void Calibration::validate(const std::string& owner) const {
  table().check(*this, owner);
  for (int c = 0; c < 2; ++c)
    if (!(std::abs(J_u(2 * c + 1, 2)) > 0))
      throw io::ParamError(io::join_key(owner, "J_u"),
                           "row v" + std::to_string(c + 1) +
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

Calibration parse_calibration(io::ConfigReader& cfg) {
  Calibration c;
  Calibration::table().read(cfg, c, /*required=*/true);
  static const io::Spec<std::string> kSource{"source", "provenance (free text)"};
  c.source = io::read(cfg, kSource, c.source);
  cfg.finish();
  cfg.check([&](const std::string& owner) { c.validate(owner); });
  return c;
}

Calibration parse_calibration(const std::string& yaml_text, const std::string& origin) {
  auto cfg = io::ConfigReader::from_string(yaml_text, origin);
  return parse_calibration(cfg);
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
