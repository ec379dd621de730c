#pragma once
/// @file cerebellum.hpp
/// Cerebellum teacher (SPEC §3, eqs. 13–15): control::RepulsionController on the distance s_t,
/// gated like the network's comparison neuron: outside the region (r > s_T) it outputs zero with
/// active = false.
#include <Eigen/Core>
#include <cstdint>
#include <optional>

#include <neuroservo/control/repulsion.hpp>

#include <neuroservo/regions/interfaces.hpp>

namespace neuroservo::regions {

/// The cerebellum's `teacher` backend.
class CerebellumTeacher final : public Cerebellum {
 public:
  struct Params {
    control::RepulsionParams repulsion;  ///< gains, s_T, ε, Δt (validated by the controller)
  };
  /// Throws std::invalid_argument naming the bad field.
  CerebellumTeacher();  ///< default Params
  explicit CerebellumTeacher(const Params& params);
  void set_params(const Params& params);
  const Params& params() const { return params_; }
  void reset() override;
  void set_task(const task::TaskParams& task) override;

  /// Step k from s_t = p_b* − p_a* [µm] (valid = false: zero, inactive, state kept). The same k
  /// again (re-published step) is answered from the state before its first answer, so the
  /// damper's difference quotient is not taken twice.
  CerebellumOut step(std::uint64_t k, const Eigen::Vector3d& s, bool valid = true) override;

 private:
  Params params_;
  control::RepulsionController controller_;
  std::optional<std::uint64_t> last_step_;
  control::RepulsionState state_before_last_;
};

}  // namespace neuroservo::regions
