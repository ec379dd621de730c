#pragma once
/// @file drive.hpp
/// Shared layout of the state and drive vectors (SPEC §1) and the image-Jacobian inverse used by
/// the controllers.
///   state x (12-D, camera coords): [u_a(4) px; u_b(4) px; α_a(2) rad; α_b(2) rad]
///   drive τ (10-D, manipulator):   [a translation(3); b translation(3); a rotation(2); b rotation(2)]
/// a comes first in both (SPEC §1 fixes the paper's ordering), so a repulsion τ̃ along s = p_b* − p_a*
/// becomes τ = [−τ̃; +τ̃; 0₄] and moves the objects apart.
#include <Eigen/Core>

namespace neuroservo::control {

inline constexpr int kStateSize = 12;
inline constexpr int kDriveSize = 10;

/// 10-D drive of a Cartesian repulsion τ̃ (manipulator coords): [−τ̃; +τ̃; 0₄] (eqs. 13, 17).
Eigen::VectorXd repulsion_drive(const Eigen::Vector3d& tau_tilde);

/// Eq. 12: unit direction of a distance vector from azimuth θ (in the xy plane from +x) and polar
/// angle φ (from +z). Throws std::invalid_argument for non-finite angles.
Eigen::Vector3d direction_from_angles(double theta, double phi);

/// Image Jacobians of SPEC §3: ᶜᵘJ_w (4×3, px/µm) stacks both cameras' 2×3 position Jacobians,
/// ᶜᵅJ_w (2×2, rad/rad) relates manipulator tilts to image angles.
struct ImageJacobians {
  Eigen::Matrix<double, 4, 3> Ju = Eigen::Matrix<double, 4, 3>::Zero();
  Eigen::Matrix2d Jalpha = Eigen::Matrix2d::Identity();
};

/// ᶜJ_w† = diag(ᶜᵘJ†, ᶜᵘJ†, ᶜᵅJ†, ᶜᵅJ†), 10×12: maps a 12-D state error to a 10-D drive
/// (3+3+2+2 rows, 4+4+2+2 columns). Pseudo-inverses by Eigen's complete orthogonal decomposition.
/// Throws std::invalid_argument naming the Jacobian when it is not finite or rank deficient
/// (ᶜᵘJ_w needs rank 3, ᶜᵅJ_w rank 2: otherwise some axis cannot be observed and its gain is
/// undefined).
Eigen::MatrixXd stacked_pseudo_inverse(const ImageJacobians& J);

/// The forward map ᶜJ_w = diag(ᶜᵘJ, ᶜᵘJ, ᶜᵅJ, ᶜᵅJ), 12×10 (image motion of a drive); used by tests
/// and the tuning simulation.
Eigen::MatrixXd stacked_jacobian(const ImageJacobians& J);

}  // namespace neuroservo::control
