#pragma once
// Shared helpers of the control tests: seeded random geometry and "apply the drive" checks.
#include <Eigen/Core>
#include <Eigen/LU>
#include <random>

#include "neuroservo/control/drive.hpp"

namespace neuroservo::control::test {

struct Random {
  std::mt19937_64 rng;
  explicit Random(std::uint64_t seed) : rng(seed) {}
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }
  Eigen::Vector3d vec(double scale) {
    return {uniform(-scale, scale), uniform(-scale, scale), uniform(-scale, scale)};
  }
  Eigen::Vector3d unit() {
    Eigen::Vector3d v;
    do v = vec(1.0);
    while (v.norm() < 1e-3 || v.norm() > 1.0);
    return v.normalized();
  }
  /// Symmetric positive definite, eigenvalues roughly in [lo, lo + scale²].
  Eigen::Matrix3d spd(double lo, double scale) {
    Eigen::Matrix3d A;
    for (int i = 0; i < 9; ++i) A(i) = uniform(-scale, scale);
    return A.transpose() * A + lo * Eigen::Matrix3d::Identity();
  }
  /// Invertible, well conditioned manipulator-to-Cartesian map.
  Eigen::Matrix3d mount() {
    Eigen::Matrix3d M;
    do {
      for (int i = 0; i < 9; ++i) M(i) = uniform(-1.0, 1.0);
    } while (std::abs(M.determinant()) < 0.2);
    return M;
  }
};

/// Distance of two points after moving a and b by the drive's translations for h seconds
/// (Cartesian motion = R_m × manipulator rate).
inline double r_after(const Eigen::Vector3d& p_a, const Eigen::Vector3d& p_b,
                      const Eigen::VectorXd& tau, const Eigen::Matrix3d& R_m, double h) {
  const Eigen::Vector3d a = p_a + R_m * tau.segment<3>(0) * h;
  const Eigen::Vector3d b = p_b + R_m * tau.segment<3>(3) * h;
  return (b - a).norm();
}

}  // namespace neuroservo::control::test
