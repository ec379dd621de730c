#pragma once
/// @file attraction.hpp
/// Attraction planner, the PFC planning network's teacher for the visual-servo channel (SPEC §3,
/// eq. 16): an incremental (velocity-form) PI controller in camera coordinates,
///   τ_p1 = ᶜJ_w† (K_ap (x_{t−1} − x_t) + K_ai (x_d − x_t)).
/// The drive is a rate command (µm/s, rad/s) and the stages integrate it, so τ_p1 Δt is the
/// increment of a positional PI controller: K_ap = K_p/Δt, K_ai = K_p/T_i (see tuning.hpp).
#include <Eigen/Core>
#include <array>
#include <optional>

#include <neuroservo/io/param.hpp>

#include "neuroservo/control/drive.hpp"

namespace neuroservo::control {

struct AttractionParams {
  /// K_ap [1/s], 12×12 on (x_{t−1} − x_t); positive semidefinite symmetric part.
  Eigen::MatrixXd K_ap = Eigen::MatrixXd::Identity(kStateSize, kStateSize) * 4.0;
  /// K_ai [1/s], 12×12 on (x_d − x_t); positive semidefinite symmetric part.
  Eigen::MatrixXd K_ai = Eigen::MatrixXd::Identity(kStateSize, kStateSize) * 2.0;
  ImageJacobians jacobians;  ///< ᶜᵘJ_w (rank 3) and ᶜᵅJ_w (rank 2)

  /// Diagonal gains with one scalar per block [u_a, u_b, α_a, α_b] (the default layout: the
  /// blocks are decoupled by ᶜJ_w†, so one scalar per block is what tuning produces).
  static Eigen::MatrixXd block_diagonal(const std::array<double, 4>& per_block);
  /// What block_diagonal takes, declared once: each block gain finite and >= 0 [1/s]. Its check
  /// and the gains file's attraction.K_ap and K_ai (gains.hpp) use it.
  static const io::Spec<std::array<double, 4>>& block_gains_spec();
};

struct AttractionState {
  std::optional<Eigen::VectorXd> x_prev;  ///< x_{t−1}; empty before the first step
};

class AttractionPlanner {
 public:
  /// Throws std::invalid_argument naming the bad field.
  explicit AttractionPlanner(const AttractionParams& params);

  void set_params(const AttractionParams& params);
  const AttractionParams& params() const { return params_; }
  const AttractionState& state() const { return state_; }
  void reset() { state_ = {}; }

  /// One step from the current state x_t and goal x_d (12-D each). On the first step
  /// x_{t−1} = x_t (no proportional kick from an unknown past). Returns the 10-D τ_p1.
  Eigen::VectorXd step(const Eigen::VectorXd& x, const Eigen::VectorXd& x_d);

  /// Eq. 16 without touching the state, for explicit x_{t−1} (tables, training labels).
  Eigen::VectorXd evaluate(const Eigen::VectorXd& x_prev, const Eigen::VectorXd& x,
                           const Eigen::VectorXd& x_d) const;

 private:
  AttractionParams params_;
  Eigen::MatrixXd J_pinv_;  // 10×12
  AttractionState state_;
};

}  // namespace neuroservo::control
