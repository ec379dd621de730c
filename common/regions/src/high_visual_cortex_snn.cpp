#include "neuroservo/regions/high_visual_cortex_snn.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include <neuroservo/geometry/features.hpp>
#include <neuroservo/geometry/spherical.hpp>

namespace neuroservo::regions {

namespace {

bool is_calibrated_input(const std::string& n) {
  return n.rfind("p_", 0) == 0 || n.rfind("da_", 0) == 0 || n.rfind("db_", 0) == 0 ||
         n.rfind("pa_", 0) == 0 || n.rfind("pb_", 0) == 0 || n == "d_dot";
}

/// The teacher's axis (HighVisualCortexTeacher, direction: exact): the exact axis, eq. 10 where
/// the angles do not determine it.
Eigen::Vector3d axis(const Calibration& cal, const Eigen::Vector2d& al) {
  try {
    return geometry::axis_direction_exact(cal.J_u, al);
  } catch (const std::invalid_argument&) {
    return geometry::axis_direction(cal.J_u, al);
  }
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

}  // namespace

bool VhCoding::calibrated(const snn::NetworkDesc& d) {
  for (const snn::CodingDesc& c : d.input_coding)
    if (is_calibrated_input(c.name)) return true;
  return false;
}

std::vector<double> VhCoding::inputs(const snn::NetworkDesc& d, const Calibration& cal,
                                     const task::StateX& x) {
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), da = p, db = p;
  if (calibrated(d)) {
    p = geometry::relative_position(cal.J_u, x.segment<4>(0), x.segment<4>(4));
    da = axis(cal, x.segment<2>(8));
    db = axis(cal, x.segment<2>(10));
  }
  std::vector<double> v;
  v.reserve(d.input_coding.size());
  for (const snn::CodingDesc& c : d.input_coding) {
    const auto at = std::find(kInputs.begin(), kInputs.end(), c.name);
    if (at == kInputs.end()) throw std::invalid_argument("vh network: unknown input '" + c.name + "'");
    const long i = at - kInputs.begin();
    if (i < 12) v.push_back(x(i));
    else if (i < 15) v.push_back(p(i - 12));
    else if (i == 15) v.push_back(p.norm());
    else if (i < 19) v.push_back(da(i - 16));
    else if (i < 22) v.push_back(db(i - 19));
    else if (i == 22) v.push_back(p.dot(da));
    else if (i == 23) v.push_back((p - p.dot(da) * da).norm());
    else if (i == 24) v.push_back(-p.dot(db));
    else if (i == 25) v.push_back((p - p.dot(db) * db).norm());
    else v.push_back(da.dot(db));
  }
  return v;
}

std::vector<double> VhCoding::targets(const Eigen::Vector3d& sph) {
  return {sph(0), sph(1), sph(2)};
}

bool VhCoding::cartesian_outputs(const snn::NetworkDesc& d) {
  return !d.output_coding.empty() && d.output_coding[0].name == kCartesianOutputs[0];
}

std::vector<double> VhCoding::targets(const snn::NetworkDesc& d, const Eigen::Vector3d& s,
                                      const Eigen::Vector3d& sph) {
  if (!cartesian_outputs(d)) return targets(sph);
  std::vector<double> t;
  for (int a = 0; a < 3; ++a) {
    t.push_back(std::max(s(a), 0.0));
    t.push_back(std::max(-s(a), 0.0));
  }
  return t;
}

Eigen::Vector3d VhCoding::spherical(const snn::NetworkDesc& d, const std::vector<double>& o) {
  constexpr double pi = std::numbers::pi;
  if (cartesian_outputs(d)) {
    const Eigen::Vector3d s(o.at(0) - o.at(1), o.at(2) - o.at(3), o.at(4) - o.at(5));
    const geometry::Spherical sp = geometry::to_spherical(s);
    return {sp.r, sp.theta, sp.phi};
  }
  const double r = std::max(0.0, o.at(0));
  return {r, o.at(1) <= -pi ? pi : std::min(o.at(1), pi), std::clamp(o.at(2), 0.0, pi)};
}

nlohmann::json VhCoding::calibration_facts(const Calibration& cal) {
  nlohmann::json J = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) J.push_back({cal.J_u(r, 0), cal.J_u(r, 1), cal.J_u(r, 2)});
  return {{"J_u", J},
          {"radius_um", {cal.radius_um[0], cal.radius_um[1]}},
          {"length_um", {cal.length_um[0], cal.length_um[1]}}};
}

Calibration VhCoding::calibration_of(const nlohmann::json& facts, const std::string& where) {
  if (!facts.is_object() || !facts.contains("J_u") || !facts.contains("radius_um") ||
      !facts.contains("length_um"))
    throw std::runtime_error(where + ": provenance has no calibration (J_u, radius_um, length_um)");
  Calibration cal;
  try {
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 3; ++c) cal.J_u(r, c) = facts["J_u"].at(r).at(c).get<double>();
    for (int o = 0; o < 2; ++o) {
      cal.radius_um[o] = facts["radius_um"].at(o).get<double>();
      cal.length_um[o] = facts["length_um"].at(o).get<double>();
    }
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(where + ": provenance's calibration is malformed: " + e.what());
  }
  cal.source = where + " (the calibration the model was trained with)";
  return cal;
}

void VhCoding::check_calibration(const nlohmann::json& facts, const Calibration& cal,
                                 const std::string& where) {
  const std::string retrain =
      " (more than " + num(100 * kCalibrationTolerance) +
      " %): the network holds the geometry it was trained on; train a model on a dataset of this "
      "rig (neuroservo dataset --module vh, neuroservo train vh)";
  const Eigen::Matrix<double, 4, 3> J = calibration_of(facts, where).J_u;
  const double dj = (J - cal.J_u).norm() / J.norm();
  if (!(dj <= kCalibrationTolerance))
    throw std::runtime_error(where + ": was trained for another camera calibration: J_u differs by " +
                             num(100 * dj) + " %" + retrain);
  for (const char* key : {"radius_um", "length_um"})
    for (int o = 0; o < 2; ++o) {
      const double m = facts[key][o].get<double>();
      const double c = std::string(key) == "radius_um" ? cal.radius_um[o] : cal.length_um[o];
      const double rel = std::isinf(m) && std::isinf(c) ? 0.0 : std::abs(c - m) / std::abs(m);
      if (!(rel <= kCalibrationTolerance))
        throw std::runtime_error(where + ": was trained for " + key + "[" + "ab"[o] + "] = " +
                                 num(m) + ", the calibration has " + num(c) + retrain);
    }
}

void VhCoding::check(const snn::NetworkDesc& d, const std::string& where) {
  if (d.module != "vh")
    throw std::runtime_error(where + ": module '" + d.module + "', expected 'vh'");
  for (const snn::CodingDesc& c : d.input_coding)
    if (std::find(kInputs.begin(), kInputs.end(), c.name) == kInputs.end()) {
      std::string w;
      for (auto n : kInputs) w += (w.empty() ? "" : ", ") + std::string(n);
      throw std::runtime_error(where + ": input '" + c.name + "' is not one of " + w);
    }
  if (d.input_coding.empty())
    throw std::runtime_error(where + ": has no input coding (the values VH reads from x)");
  auto is = [&](const auto& want) {
    bool ok = d.output_coding.size() == want.size();
    for (size_t i = 0; ok && i < want.size(); ++i) ok = d.output_coding[i].name == want[i];
    return ok;
  };
  if (!is(kOutputs) && !is(kCartesianOutputs)) {
    std::string got;
    for (const auto& e : d.output_coding) got += (got.empty() ? "" : ", ") + e.name;
    throw std::runtime_error(where + ": not a vh network of this build: its output coding is [" +
                             got + "], expected [r, theta, phi] or [s_x_plus, s_x_minus, ..., "
                             "s_z_minus]");
  }
  if (is(kCartesianOutputs)) {
    for (const snn::CodingDesc& c : d.output_coding)
      if (c.lo != 0.0)
        throw std::runtime_error(where + ": push-pull output '" + c.name +
                                 "' must be coded from 0, its range starts at " + num(c.lo));
    return;
  }
  if (d.output_coding[0].lo != 0.0)
    throw std::runtime_error(where + ": r must be coded from 0 (a silent population is contact), "
                             "its range starts at " + num(d.output_coding[0].lo));
}

HighVisualCortexSnn::HighVisualCortexSnn(const std::string& model_path,
                                         const Calibration& calibration)
    : path_(model_path), cal_(calibration) {
  cal_.validate();
  snn::Model m = snn::load_model(model_path, "vh");
  const std::string where = "model file '" + model_path + "'";
  VhCoding::check(m.network.description(), where);
  provenance_ = m.provenance;
  VhCoding::check_calibration(provenance_.metrics.value("calibration", nlohmann::json()), cal_,
                              where);
  net_ = std::make_unique<snn::Network>(std::move(m.network));
  session_ = std::make_unique<snn::InferenceSession>(*net_);
  calibrated_ = VhCoding::calibrated(net_->description());
}

HighVisualCortexSnn::~HighVisualCortexSnn() = default;

const std::vector<snn::LayerStats>& HighVisualCortexSnn::last_stats() const {
  return session_->stats();
}

Eigen::Vector3d HighVisualCortexSnn::decode(const task::StateX& x) {
  session_->run(net_->encode_input(VhCoding::inputs(net_->description(), cal_, x)));
  keep_spikes("vh", *session_);
  return VhCoding::spherical(net_->description(), session_->decoded());
}

DistanceEstimate HighVisualCortexSnn::step(std::uint64_t, const task::StateX& x) {
  begin_spikes();
  DistanceEstimate out;
  if (!x.allFinite()) {
    out.reason = "state has missing features";
    return out;
  }
  try {
    const Eigen::Vector3d v = decode(x);
    out.sph = {v(0), v(1), v(2)};
    out.overlap = out.sph.r == 0.0;
    if (out.overlap) out.sph = {};  // no direction at contact (as to_spherical of 0)
    out.s = geometry::to_cartesian(out.sph);
    if (calibrated_) {  // the cylinders of the rule stage (eqs. 9–10), as the teacher reports
      out.a.p = Eigen::Vector3d::Zero();
      out.a.d = axis(cal_, x.segment<2>(8));
      out.b.p = geometry::relative_position(cal_.J_u, x.segment<4>(0), x.segment<4>(4));
      out.b.d = axis(cal_, x.segment<2>(10));
      out.a.radius = cal_.radius_um[0];
      out.a.length = cal_.length_um[0];
      out.b.radius = cal_.radius_um[1];
      out.b.length = cal_.length_um[1];
    }
    out.valid = true;
  } catch (const std::exception& e) {
    out.reason = e.what();
  }
  return out;
}

}  // namespace neuroservo::regions
