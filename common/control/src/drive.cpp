#include "neuroservo/control/drive.hpp"

#include <Eigen/QR>
#include <cmath>
#include <stdexcept>

namespace neuroservo::control {

Eigen::VectorXd repulsion_drive(const Eigen::Vector3d& tau_tilde) {
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(kDriveSize);
  tau.segment<3>(0) = -tau_tilde;
  tau.segment<3>(3) = tau_tilde;
  return tau;
}

Eigen::Vector3d direction_from_angles(double theta, double phi) {
  if (!std::isfinite(theta) || !std::isfinite(phi)) {
    throw std::invalid_argument("direction_from_angles: theta and phi must be finite");
  }
  return {std::sin(phi) * std::cos(theta), std::sin(phi) * std::sin(theta), std::cos(phi)};
}

namespace {
template <typename M>
Eigen::MatrixXd checked_pinv(const M& m, Eigen::Index rank, const char* name) {
  if (!m.allFinite()) {
    throw std::invalid_argument(std::string("ImageJacobians.") + name + " must be finite");
  }
  const Eigen::MatrixXd mm = m;
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(mm);
  if (cod.rank() < rank) {
    throw std::invalid_argument(std::string("ImageJacobians.") + name + " must have rank " +
                                std::to_string(rank) + ", got " + std::to_string(cod.rank()));
  }
  return cod.pseudoInverse();
}
}  // namespace

Eigen::MatrixXd stacked_pseudo_inverse(const ImageJacobians& J) {
  const Eigen::MatrixXd ju = checked_pinv(J.Ju, 3, "Ju");
  const Eigen::MatrixXd ja = checked_pinv(J.Jalpha, 2, "Jalpha");
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(kDriveSize, kStateSize);
  P.block<3, 4>(0, 0) = ju;
  P.block<3, 4>(3, 4) = ju;
  P.block<2, 2>(6, 8) = ja;
  P.block<2, 2>(8, 10) = ja;
  return P;
}

Eigen::MatrixXd stacked_jacobian(const ImageJacobians& J) {
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(kStateSize, kDriveSize);
  F.block<4, 3>(0, 0) = J.Ju;
  F.block<4, 3>(4, 3) = J.Ju;
  F.block<2, 2>(8, 6) = J.Jalpha;
  F.block<2, 2>(10, 8) = J.Jalpha;
  return F;
}

}  // namespace neuroservo::control
