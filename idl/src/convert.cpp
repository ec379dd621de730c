#include "neuroservo/msgs/convert.hpp"

#include <algorithm>

namespace neuroservo::msg {

task::StateX to_state(const std::array<double, 12>& x) {
  task::StateX out;
  for (int i = 0; i < task::StateX::kSize; ++i) out[i] = x[static_cast<std::size_t>(i)];
  return out;
}

void put_state(const task::StateX& x, std::array<double, 12>& out) {
  for (int i = 0; i < task::StateX::kSize; ++i) out[static_cast<std::size_t>(i)] = x[i];
}

task::Drive to_drive(const std::array<double, 10>& tau) {
  task::Drive out;
  for (int i = 0; i < task::Drive::kSize; ++i) out[i] = tau[static_cast<std::size_t>(i)];
  return out;
}

void put_drive(const task::Drive& tau, std::array<double, 10>& out) {
  for (int i = 0; i < task::Drive::kSize; ++i) out[static_cast<std::size_t>(i)] = tau[i];
}

ObjectState to_message(const regions::VisualState& v, const MessageHeader& header) {
  ObjectState m;
  m.header(header);
  put_state(v.x, m.x());
  for (int i = 0; i < task::kViews; ++i) {
    m.radius_px()[static_cast<std::size_t>(i)] = v.radius_px[static_cast<std::size_t>(i)];
    m.valid()[static_cast<std::size_t>(i)] = v.valid[static_cast<std::size_t>(i)];
  }
  return m;
}

regions::VisualState from_message(const ObjectState& m) {
  regions::VisualState v;
  v.x = to_state(m.x());
  for (int i = 0; i < task::kViews; ++i) {
    v.radius_px[static_cast<std::size_t>(i)] = m.radius_px()[static_cast<std::size_t>(i)];
    v.valid[static_cast<std::size_t>(i)] = m.valid()[static_cast<std::size_t>(i)];
  }
  return v;
}

Distance to_message(const regions::DistanceEstimate& d, const MessageHeader& header) {
  Distance m;
  m.header(header);
  for (int i = 0; i < 3; ++i) m.s()[static_cast<std::size_t>(i)] = d.s[i];
  m.r(d.sph.r);
  m.theta(d.sph.theta);
  m.phi(d.sph.phi);
  m.overlap(d.overlap);
  m.valid(d.valid);
  return m;
}

regions::DistanceEstimate from_message(const Distance& m) {
  regions::DistanceEstimate d;
  d.s = Eigen::Vector3d(m.s()[0], m.s()[1], m.s()[2]);
  d.sph.r = m.r();
  d.sph.theta = m.theta();
  d.sph.phi = m.phi();
  d.overlap = m.overlap();
  d.valid = m.valid();
  return d;
}

namespace {
void put_vectors(const std::vector<Eigen::Vector3d>& v, std::vector<double>& out) {
  out.clear();
  out.reserve(3 * v.size());
  for (const auto& p : v)
    for (int i = 0; i < 3; ++i) out.push_back(p[i]);
}
std::vector<Eigen::Vector3d> vectors_of(const std::vector<double>& flat) {
  std::vector<Eigen::Vector3d> out;
  for (std::size_t j = 0; j + 2 < flat.size(); j += 3)
    out.emplace_back(flat[j], flat[j + 1], flat[j + 2]);
  return out;
}
}  // namespace

MemberPrediction to_message(const std::vector<Eigen::Vector3d>& prediction, int member,
                            int horizon, const MessageHeader& header) {
  MemberPrediction m;
  m.header(header);
  m.member(static_cast<std::uint32_t>(member));
  m.horizon(static_cast<std::uint32_t>(horizon));
  put_vectors(prediction, m.s());
  return m;
}

std::vector<Eigen::Vector3d> prediction_of(const MemberPrediction& m) { return vectors_of(m.s()); }

PredictionSummary to_message(const regions::SummaryOut& s, const MessageHeader& header) {
  PredictionSummary m;
  m.header(header);
  m.members(static_cast<std::uint32_t>(s.members));
  m.horizon(static_cast<std::uint32_t>(s.horizon));
  put_vectors(s.mean, m.mean());
  m.sigma().assign(s.sigma.begin(), s.sigma.end());
  return m;
}

regions::SummaryOut from_message(const PredictionSummary& m) {
  regions::SummaryOut s;
  s.step = m.header().step();
  s.members = static_cast<int>(m.members());
  s.horizon = static_cast<int>(m.horizon());
  s.mean = vectors_of(m.mean());
  s.sigma.assign(m.sigma().begin(), m.sigma().end());
  return s;
}

Torque to_torque(const task::Drive& tau, bool active, const MessageHeader& header) {
  Torque m;
  m.header(header);
  put_drive(tau, m.tau());
  m.active(active);
  return m;
}

Goal to_goal(const task::StateX& x_d, const task::TaskParams& task, const MessageHeader& header) {
  Goal g;
  g.header(header);
  put_state(x_d, g.x_d());
  g.s_T(task.s_T);
  g.tau_max(task.tau_max);
  return g;
}

task::TaskParams task_of(const Goal& g) { return {g.s_T(), g.tau_max()}; }

Shadow to_message(const regions::ShadowRecord& r, const std::string& region,
                  const MessageHeader& header) {
  Shadow m;
  m.header(header);
  m.region(region.substr(0, 32));
  const std::size_t n = r.features.size();
  m.features().resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const regions::ShadowFeature& f = r.features[i];
    ShadowFeature& o = m.features()[i];
    o.name(f.name.substr(0, 32));
    o.snn(f.snn);
    o.teacher(f.teacher);
    o.difference(f.difference());
  }
  return m;
}

}  // namespace neuroservo::msg
