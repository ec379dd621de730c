#pragma once
/// @file cerebellum.hpp
/// Cerebellum teacher (SPEC §3, eqs. 13–15): control::RepulsionController on the distance s_t,
/// gated like the network's comparison neuron: outside the region (r > s_T) it outputs zero with
/// active = false.
#include <Eigen/Core>
#include <cstdint>
#include <optional>

#include <neuroservo/control/repulsion.hpp>

namespace neuroservo::regions {

struct CerebellumOut {
  Eigen::Matrix<double, 10, 1> tau = Eigen::Matrix<double, 10, 1>::Zero();  ///< [−τ̃; τ̃; 0₄]
  Eigen::Vector3d tau_tilde = Eigen::Vector3d::Zero();
  bool active = false;  ///< r ≤ s_T and the distance was valid
};

class CerebellumTeacher {
 public:
  struct Params {
    control::RepulsionParams repulsion;  ///< gains, s_T, ε, Δt (validated by the controller)
  };
  /// Throws std::invalid_argument naming the bad field.
  CerebellumTeacher();  ///< default Params
  explicit CerebellumTeacher(const Params& params);
  void set_params(const Params& params);
  const Params& params() const { return params_; }
  void reset();

  /// Step k from s_t = p_b* − p_a* [µm] (valid = false: zero, inactive, state kept). The same k
  /// again (re-published step) is answered from the state before its first answer, so the
  /// damper's difference quotient is not taken twice.
  CerebellumOut step(std::uint64_t k, const Eigen::Vector3d& s, bool valid = true);

 private:
  Params params_;
  control::RepulsionController controller_;
  std::optional<std::uint64_t> last_step_;
  control::RepulsionState state_before_last_;
};

}  // namespace neuroservo::regions
