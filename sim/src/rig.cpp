#include "neuroservo/sim/rig.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace neuroservo::sim {

namespace {
const char* kAxisNames[10] = {"a translation x", "a translation y", "a translation z",
                              "b translation x", "b translation y", "b translation z",
                              "a yaw",           "a pitch",         "b yaw",
                              "b pitch"};
}  // namespace

Rig::Rig(const RigConfig& cfg)
    : cfg_((validate(cfg), cfg)), cams_{Camera(cfg.cameras[0]), Camera(cfg.cameras[1])} {
  for (int o = 0; o < 2; ++o) set_pose(o, cfg_.objects[o].initial);
}

const Camera& Rig::camera(int i) const {
  if (i < 0 || i > 1) {
    throw std::out_of_range("camera index must be 0 or 1, got " + std::to_string(i));
  }
  return cams_[i];
}

int Rig::check_object(int o) const {
  if (o < 0 || o > 1) {
    throw std::out_of_range("object index must be 0 (a) or 1 (b), got " + std::to_string(o));
  }
  return o;
}

const ObjectConfig& Rig::object(int o) const { return cfg_.objects[check_object(o)]; }

double Rig::axis_min(int i) const {
  if (i < 6) return cfg_.axes.translation_min_um[i % 3];
  return (i % 2 == 0) ? cfg_.axes.yaw_min_rad : cfg_.axes.pitch_min_rad;
}
double Rig::axis_max(int i) const {
  if (i < 6) return cfg_.axes.translation_max_um[i % 3];
  return (i % 2 == 0) ? cfg_.axes.yaw_max_rad : cfg_.axes.pitch_max_rad;
}

void Rig::set_pose(int o, const Pose& p) {
  check_object(o);
  const double q[5] = {p.position_um.x(), p.position_um.y(), p.position_um.z(), p.yaw_rad,
                       p.pitch_rad};
  for (int a = 0; a < 5; ++a) {
    const int i = drive_index(o, a);
    if (!(q[a] >= axis_min(i) && q[a] <= axis_max(i))) {
      std::ostringstream s;
      s << "Rig::set_pose: " << kAxisNames[i] << " must be in [" << axis_min(i) << ", "
        << axis_max(i) << "], got " << q[a];
      throw std::invalid_argument(s.str());
    }
  }
  for (int a = 0; a < 5; ++a) axes_[drive_index(o, a)] = control::AxisState{q[a], 0.0};
}

void Rig::reset(const std::array<Pose, 2>& poses) {
  // Check both before changing anything.
  Rig probe = *this;
  probe.set_pose(0, poses[0]);
  probe.set_pose(1, poses[1]);
  axes_ = probe.axes_;
  time_ = 0.0;
  steps_ = 0;
}

void Rig::reset() { reset({cfg_.objects[0].initial, cfg_.objects[1].initial}); }

Pose Rig::pose(int o) const {
  check_object(o);
  Pose p;
  p.position_um = {axes_[drive_index(o, 0)].q, axes_[drive_index(o, 1)].q,
                   axes_[drive_index(o, 2)].q};
  p.yaw_rad = axes_[drive_index(o, 3)].q;
  p.pitch_rad = axes_[drive_index(o, 4)].q;
  return p;
}

geometry::Cylinder Rig::cylinder(int o) const {
  const Pose p = pose(o);
  geometry::Cylinder c;
  c.p = p.position_um;
  c.d = p.direction();
  c.radius = cfg_.objects[o].radius_um;
  c.length = cfg_.objects[o].length_um;
  return c;
}

void Rig::step(const Drive& tau, double dt) {
  for (int i = 0; i < 10; ++i) {
    if (!std::isfinite(tau[i])) {
      std::ostringstream s;
      s << "Rig::step: tau[" << i << "] (" << kAxisNames[i] << ") must be finite, got " << tau[i];
      throw std::invalid_argument(s.str());
    }
  }
  if (!(dt >= 0.0) || !std::isfinite(dt)) {
    throw std::invalid_argument("Rig::step: dt must be finite and >= 0, got " +
                                std::to_string(dt));
  }
  const control::AxisParams trans{cfg_.axes.translation_time_constant_s};
  const control::AxisParams rot{cfg_.axes.rotation_time_constant_s};
  for (int i = 0; i < 10; ++i) {
    control::AxisState s = control::step_axis(i < 6 ? trans : rot, axes_[i], tau[i], dt);
    if (s.q < axis_min(i)) {
      s.q = axis_min(i);
      s.v = 0.0;
    } else if (s.q > axis_max(i)) {
      s.q = axis_max(i);
      s.v = 0.0;
    }
    axes_[i] = s;
  }
  time_ += dt;
  ++steps_;
}

void Rig::halt() {
  for (auto& a : axes_) a.v = 0.0;
}

StateX Rig::state_x() const {
  StateX x;
  for (int o = 0; o < 2; ++o) {
    const Pose p = pose(o);
    const Eigen::Vector3d d = p.direction();
    for (int c = 0; c < 2; ++c) {
      x.uv(o, c) = cams_[c].project(p.position_um);
      x.alpha(o, c) = cams_[c].alpha(d).value_or(std::numeric_limits<double>::quiet_NaN());
    }
  }
  return x;
}

Truth Rig::truth() const {
  Truth t;
  t.time_s = time_;
  t.step = steps_;
  t.x = state_x();
  t.J_u.topRows<2>() = cams_[0].jacobian();
  t.J_u.bottomRows<2>() = cams_[1].jacobian();
  for (int o = 0; o < 2; ++o) {
    t.pose[o] = pose(o);
    t.cylinder[o] = cylinder(o);
    const double yaw = t.pose[o].yaw_rad, pitch = t.pose[o].pitch_rad;
    const Eigen::Vector3d d = t.pose[o].direction();
    // ∂d/∂yaw and ∂d/∂pitch of d = [cp cy, cp sy, sp].
    const Eigen::Vector3d d_yaw(-std::cos(pitch) * std::sin(yaw), std::cos(pitch) * std::cos(yaw),
                                0.0);
    const Eigen::Vector3d d_pitch(-std::sin(pitch) * std::cos(yaw),
                                  -std::sin(pitch) * std::sin(yaw), std::cos(pitch));
    for (int c = 0; c < 2; ++c) {
      t.radius_px(o, c) = cfg_.objects[o].radius_um * cams_[c].px_per_um();
      t.alpha_defined[o][c] = cams_[c].alpha(d).has_value();
      if (t.alpha_defined[o][c]) {
        const Eigen::RowVector3d g = cams_[c].alpha_gradient(d);
        t.J_alpha[o](c, 0) = g.dot(d_yaw);
        t.J_alpha[o](c, 1) = g.dot(d_pitch);
      }
    }
  }
  for (int i = 0; i < 10; ++i) t.axis_rate[i] = axes_[i].v;
  if (closest_) t.closest = closest_(t.cylinder[0], t.cylinder[1]);
  return t;
}

}  // namespace neuroservo::sim
