#pragma once
/// @file vectors.hpp
/// The paper's vectors as types (SPEC §1), so that no code outside this file does index
/// arithmetic on them:
///   x_t (StateX, 12-D, camera coordinates): [u_a; u_b; α_a; α_b], u_o = [u_o1, v_o1, u_o2, v_o2]
///       (px), α_o = [α_o1, α_o2] (rad): the image features of object o in camera c;
///   τ (Drive, 10-D, manipulator coordinates): [a translation (3); b translation (3);
///       a rotation (2); b rotation (2)] (µm/s, rad/s).
/// a comes first in both (SPEC §1 fixes the paper's ordering). Both are Eigen vectors (they
/// derive from Eigen::Matrix, the pattern Eigen documents for extending a matrix type), so the
/// arithmetic of the equations stays as written; the accessors name the entries. The distance s
/// is an Eigen::Vector3d with its spherical form geometry::Spherical {r, θ, φ}.
///
/// Objects and cameras are indices: object 0 = a, 1 = b; camera 0 = camera 1, 1 = camera 2; a
/// view (object, camera) has the index view(o, c) in the per-view arrays a1, a2, b1, b2.
#include <Eigen/Core>

#include <array>
#include <cmath>

namespace neuroservo::task {

inline constexpr int kObjects = 2;  ///< a, b
inline constexpr int kCameras = 2;  ///< camera 1, camera 2
inline constexpr int kViews = kObjects * kCameras;
inline constexpr int kObjectA = 0, kObjectB = 1;
inline constexpr int kCamera1 = 0, kCamera2 = 1;

/// Index of view (object o, camera c) in per-view arrays ordered a1, a2, b1, b2.
constexpr int view(int o, int c) { return kCameras * o + c; }
/// Per-view flags (V1's valid, ...), ordered a1, a2, b1, b2.
using ViewFlags = std::array<bool, kViews>;

/// x_t: image features of both objects in both cameras.
class StateX : public Eigen::Matrix<double, 12, 1> {
 public:
  using Base = Eigen::Matrix<double, 12, 1>;
  static constexpr int kSize = 12;
  static constexpr int u_index(int o, int c) { return 4 * o + 2 * c; }
  static constexpr int v_index(int o, int c) { return 4 * o + 2 * c + 1; }
  static constexpr int alpha_index(int o, int c) { return 8 + 2 * o + c; }

  StateX() : Base() {}
  template <typename Other>
  StateX(const Eigen::MatrixBase<Other>& other) : Base(other) {}  // NOLINT: Eigen expressions
  template <typename Other>
  StateX& operator=(const Eigen::MatrixBase<Other>& other) {
    Base::operator=(other);
    return *this;
  }
  /// Every feature unknown (NaN), what V1 gives before it has seen anything.
  static StateX unknown() { return Base::Constant(NAN); }

  double& u(int o, int c) { return (*this)[u_index(o, c)]; }
  double u(int o, int c) const { return (*this)[u_index(o, c)]; }
  double& v(int o, int c) { return (*this)[v_index(o, c)]; }
  double v(int o, int c) const { return (*this)[v_index(o, c)]; }
  double& alpha(int o, int c) { return (*this)[alpha_index(o, c)]; }
  double alpha(int o, int c) const { return (*this)[alpha_index(o, c)]; }
  /// (u, v) of object o's end face in camera c.
  auto uv(int o, int c) { return this->template segment<2>(u_index(o, c)); }
  auto uv(int o, int c) const { return this->template segment<2>(u_index(o, c)); }
  /// u_o = [u_o1, v_o1, u_o2, v_o2].
  auto positions(int o) { return this->template segment<4>(4 * o); }
  auto positions(int o) const { return this->template segment<4>(4 * o); }
  /// α_o = [α_o1, α_o2].
  auto angles(int o) { return this->template segment<2>(8 + 2 * o); }
  auto angles(int o) const { return this->template segment<2>(8 + 2 * o); }
  /// [u_a; u_b] (8 positions) and [α_a; α_b] (4 angles).
  auto all_positions() { return this->template head<8>(); }
  auto all_positions() const { return this->template head<8>(); }
  auto all_angles() { return this->template tail<4>(); }
  auto all_angles() const { return this->template tail<4>(); }
  /// Whether view (o, c) has finite (u, v, α).
  bool view_finite(int o, int c) const {
    return std::isfinite(u(o, c)) && std::isfinite(v(o, c)) && std::isfinite(alpha(o, c));
  }
};

/// τ: the 10-axis drive of both manipulators.
class Drive : public Eigen::Matrix<double, 10, 1> {
 public:
  using Base = Eigen::Matrix<double, 10, 1>;
  static constexpr int kSize = 10;

  Drive() : Base() {}
  template <typename Other>
  Drive(const Eigen::MatrixBase<Other>& other) : Base(other) {}  // NOLINT: Eigen expressions
  template <typename Other>
  Drive& operator=(const Eigen::MatrixBase<Other>& other) {
    Base::operator=(other);
    return *this;
  }
  static Drive zero() { return Base::Zero(); }
  /// [−τ̃; +τ̃; 0₄]: a Cartesian repulsion τ̃ along s = p_b* − p_a* pushes a along −τ̃ and b along
  /// +τ̃, so r grows (eqs. 13, 17).
  static Drive repulsion(const Eigen::Vector3d& tau_tilde);
  /// Translation rates of object o's manipulator (x, y, z) [µm/s].
  auto translation(int o) { return this->template segment<3>(3 * o); }
  auto translation(int o) const { return this->template segment<3>(3 * o); }
  /// Rotation rates of object o's manipulator (yaw, pitch) [rad/s].
  auto rotation(int o) { return this->template segment<2>(6 + 2 * o); }
  auto rotation(int o) const { return this->template segment<2>(6 + 2 * o); }
};

inline Drive Drive::repulsion(const Eigen::Vector3d& tau_tilde) {
  Drive d = zero();
  d.translation(kObjectA) = -tau_tilde;
  d.translation(kObjectB) = tau_tilde;
  return d;
}

}  // namespace neuroservo::task
