#pragma once
/// @file rig.hpp
/// The simulated world: two cylinders on two 5-axis manipulators under two cameras.
///
/// Manipulators. Each object has 3 translations (the end-face centre p in world µm) and 2
/// rotations, yaw (about +z) and pitch (elevation of d), both about the end-face centre p:
/// eucentric stages. Rotating about p leaves p, hence the image features (u, v), unchanged, so the
/// drive → feature Jacobian is exactly block-diagonal (translations move only u, rotations only
/// α), as the paper's diag(ᶜᵘJ_w†, ᶜᵘJ_w†, ᶜᵅJ_w†, ᶜᵅJ_w†) assumes.
///
/// Drive. τ is 10-D in SPEC order [a trans xyz; b trans xyz; a yaw, pitch; b yaw, pitch], a
/// commanded rate per axis (µm/s, rad/s). Every axis follows its command through the first-order
/// lag + integrator of dynamics.hpp, stepped exactly (zero-order hold). Travel limits are hard
/// stops: an axis that reaches one is clamped there and its rate set to zero (the clamp is applied
/// at the end of each step, so a step that crosses a limit is not split at the contact instant).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <optional>

#include "neuroservo/geometry/cylinder.hpp"
#include "neuroservo/sim/camera.hpp"
#include "neuroservo/sim/config.hpp"
#include <neuroservo/control/axis.hpp>
#include <neuroservo/task/vectors.hpp>

namespace neuroservo::sim {

using Drive = task::Drive;    ///< τ, SPEC order (task/vectors.hpp)
using StateX = task::StateX;  ///< x, SPEC order (task/vectors.hpp)

/// Index of an axis in τ (SPEC order). object 0 = a, 1 = b; axis 0..2 = x, y, z, 3 = yaw, 4 = pitch.
constexpr int drive_index(int object, int axis) {
  return axis < 3 ? 3 * object + axis : 6 + 2 * object + (axis - 3);
}

/// Closest points of two cylinders: s = pb − pa, r = |s| (0 with overlap = true when they
/// intersect). Filled by the geometry library through Rig::set_closest_distance.
struct ClosestDistance {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  Eigen::Vector3d pa = Eigen::Vector3d::Zero();
  Eigen::Vector3d pb = Eigen::Vector3d::Zero();
  double r = 0.0;
  bool overlap = false;
};

using ClosestDistanceFn = std::function<std::optional<ClosestDistance>(
    const geometry::Cylinder&, const geometry::Cylinder&)>;

/// Ground truth of one step, for evaluation and training.
struct Truth {
  double time_s = 0.0;
  std::uint64_t step = 0;
  std::array<Pose, 2> pose;                  ///< [object]
  std::array<geometry::Cylinder, 2> cylinder;  ///< [object]
  StateX x = StateX::Zero();  ///< exact features; α entries NaN where undefined
  std::array<std::array<bool, 2>, 2> alpha_defined{};  ///< [object][camera]
  Eigen::Matrix2d radius_px = Eigen::Matrix2d::Zero();  ///< (object, camera): R · k
  Eigen::Matrix<double, 4, 3> J_u = Eigen::Matrix<double, 4, 3>::Zero();  ///< ᶜᵘJ_w = [¹J_w; ²J_w]
  /// ᶜᵅJ_w per object: d(α_1, α_2)/d(yaw, pitch) at the current pose (analytic; zero rows where
  /// α is undefined).
  std::array<Eigen::Matrix2d, 2> J_alpha{Eigen::Matrix2d::Zero(), Eigen::Matrix2d::Zero()};
  Drive axis_rate = Drive::Zero();  ///< current rate of every axis, τ order
  std::optional<ClosestDistance> closest;  ///< from the hook; nullopt when no hook is set
};

class Rig {
 public:
  /// Validates cfg; objects start at cfg.objects[i].initial, at rest.
  explicit Rig(const RigConfig& cfg = {});

  const RigConfig& config() const { return cfg_; }
  /// camera 0 = camera "1", 1 = camera "2"; throws std::out_of_range otherwise.
  const Camera& camera(int i) const;

  /// Places object 0 (a) or 1 (b) at pose (checked against the travel limits), at rest.
  void set_pose(int object, const Pose& pose);
  /// New episode: both objects at the given poses (default: the configured initial ones), at
  /// rest, time and step count zero. The closest-distance hook is kept.
  void reset(const std::array<Pose, 2>& poses);
  void reset();
  Pose pose(int object) const;
  /// The object's shape at its current pose.
  geometry::Cylinder cylinder(int object) const;
  const ObjectConfig& object(int object) const;

  /// Advances all 10 axes by dt [s] under constant drive tau (rates). Throws
  /// std::invalid_argument for a non-finite entry of tau (naming it) or dt not finite and >= 0.
  void step(const Drive& tau, double dt);
  /// Brakes every axis: its velocity becomes zero at once, its position stays. A safe stop
  /// applies this before its (zero-drive) step: under a zero drive alone the first-order stages
  /// coast on for about a time constant (seen: 37 µm after a pfc_plan SIGKILL, docs/faults.md).
  void halt();

  /// Exact SPEC state x = [u_a1, v_a1, u_a2, v_a2, u_b1, v_b1, u_b2, v_b2, α_a1, α_a2, α_b1, α_b2];
  /// α entries are NaN where undefined (axis along a view axis).
  StateX state_x() const;
  Truth truth() const;

  /// Hook that fills Truth::closest (e.g. the geometry library's certified solver).
  void set_closest_distance(ClosestDistanceFn fn) { closest_ = std::move(fn); }

  double time_s() const { return time_; }
  std::uint64_t step_count() const { return steps_; }
  const std::array<control::AxisState, 10>& axes() const { return axes_; }

 private:
  int check_object(int object) const;
  double axis_min(int i) const;
  double axis_max(int i) const;

  RigConfig cfg_;
  std::array<Camera, 2> cams_;
  std::array<control::AxisState, 10> axes_{};
  double time_ = 0.0;
  std::uint64_t steps_ = 0;
  ClosestDistanceFn closest_;
};

}  // namespace neuroservo::sim
