#pragma once
// Private parameter checks shared by the controllers: each throws std::invalid_argument whose
// message names the parameter and the allowed values (docs/ARCHITECTURE.md).
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <cmath>
#include <stdexcept>
#include <string>

#include <neuroservo/io/param.hpp>

namespace neuroservo::control::detail {

inline void check_positive(const std::string& name, double v) {
  if (!(std::isfinite(v) && v > 0.0)) {
    throw std::invalid_argument(name + " must be finite and > 0, got " + std::to_string(v));
  }
}

inline void check_non_negative(const std::string& name, double v) {
  if (!(std::isfinite(v) && v >= 0.0)) {
    throw std::invalid_argument(name + " must be finite and >= 0, got " + std::to_string(v));
  }
}

inline double min_sym_eigenvalue(const Eigen::MatrixXd& m) {
  const Eigen::MatrixXd sym = 0.5 * (m + m.transpose());
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(sym, Eigen::EigenvaluesOnly)
      .eigenvalues()
      .minCoeff();
}

/// Gain whose symmetric part must be positive definite: then (K v)·v > 0 for every v ≠ 0, which
/// is what makes a repulsion along d_s increase r (SPEC §1).
inline void check_positive_definite(const std::string& name, const Eigen::MatrixXd& m) {
  if (!m.allFinite() || !(min_sym_eigenvalue(m) > 0.0)) {
    throw std::invalid_argument(name +
                                " must be finite with a positive definite symmetric part");
  }
}

inline void check_positive_semidefinite(const std::string& name, const Eigen::MatrixXd& m) {
  if (!m.allFinite() || !(min_sym_eigenvalue(m) >= -1e-12 * (1.0 + m.norm()))) {
    throw std::invalid_argument(name +
                                " must be finite with a positive semidefinite symmetric part");
  }
}

/// The same two conditions as declaration rules (io::Spec::rule) of 3×3 gains.
inline bool is_positive_definite(const Eigen::Matrix3d& m) {
  return m.allFinite() && min_sym_eigenvalue(m) > 0.0;
}
inline bool is_positive_semidefinite(const Eigen::Matrix3d& m) {
  return m.allFinite() && min_sym_eigenvalue(m) >= -1e-12 * (1.0 + m.norm());
}
inline io::Rule<Eigen::Matrix3d> positive_definite_rule() {
  return {"be finite with a positive definite symmetric part", &is_positive_definite};
}
inline io::Rule<Eigen::Matrix3d> positive_semidefinite_rule() {
  return {"be finite with a positive semidefinite symmetric part", &is_positive_semidefinite};
}

inline void check_invertible(const std::string& name, const Eigen::MatrixXd& m) {
  if (!m.allFinite()) throw std::invalid_argument(name + " must be finite");
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(m);
  if (cod.rank() < m.cols()) {
    throw std::invalid_argument(name + " must be invertible (full rank " +
                                std::to_string(m.cols()) + "), got rank " +
                                std::to_string(cod.rank()));
  }
}

inline Eigen::Matrix3d pinv3(const Eigen::Matrix3d& m) {
  return Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd>(Eigen::MatrixXd(m))
      .pseudoInverse();
}

}  // namespace neuroservo::control::detail
