#pragma once
/// @file features.hpp
/// From image features to Cartesian quantities (SPEC §3, eqs. 9–10), given the stacked image
/// Jacobian ᶜᵘJ_w ∈ R^{4×3} (rows: u1, v1, u2, v2 per µm of motion along x, y, z).
/// The pseudo-inverse is applied as a least-squares solve with Eigen's complete orthogonal
/// decomposition (a rank-revealing QR; no explicit inverse of JᵀJ, which would square the
/// condition number).
#include <Eigen/Core>

namespace neuroservo::geometry {

using ImageJacobian = Eigen::Matrix<double, 4, 3>;

/// Eq. 9: p_s = (ᶜᵘJ_w)† (u_b − u_a), u_o = [u_o1, v_o1, u_o2, v_o2] in px; result in µm.
/// Throws std::invalid_argument if the Jacobian is not finite or has rank < 3 (the two cameras
/// then cannot resolve 3-D motion and a pseudo-inverse would silently drop a component).
Eigen::Vector3d relative_position(const ImageJacobian& J, const Eigen::Vector4d& u_a,
                                  const Eigen::Vector4d& u_b);

/// Camera `camera`'s (0 or 1) view axis as the Jacobian has it: the unit vector normal to both of
/// its rows (u and v), J_u × J_v normalised: the one direction of motion that camera cannot see.
/// Throws std::invalid_argument for another camera index or rows that are parallel or zero.
Eigen::Vector3d view_axis(const ImageJacobian& J, int camera);

/// Eq. 10: d = J† c / |J† c| with c = [cos α1, sin α1, cos α2, sin α2]; α in rad.
/// Exact only when the axis is equally foreshortened in both cameras (|J1 d| = |J2 d|): c
/// discards each camera's foreshortening. Throws std::invalid_argument on a rank-deficient J or
/// when J† c vanishes.
Eigen::Vector3d axis_direction(const ImageJacobian& J, const Eigen::Vector2d& alpha);

/// Exact alternative to eq. 10 (not in the paper): the axis d must satisfy J_i d ∥ (cos α_i,
/// sin α_i) in both cameras, i.e. two linear equations n_iᵀ J_i d = 0 with n_i = (−sin α_i,
/// cos α_i); d is their cross product, signed so that d points along the seen directions.
/// Throws std::invalid_argument when the two constraints are parallel: the axis is then not
/// determined by the angles, e.g. a horizontal axis with two horizontal cameras (a horizontal
/// line in both images), or an axis along one camera's optical axis. Ill-conditioned near those.
Eigen::Vector3d axis_direction_exact(const ImageJacobian& J, const Eigen::Vector2d& alpha);

}  // namespace neuroservo::geometry
