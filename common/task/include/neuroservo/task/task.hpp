#pragma once
/// @file task.hpp
/// The task's parameters (SPEC §1): the too-close threshold s_T and the drive bound τ_max. One
/// source: the rig's config (`task:`), published with the goal on task/goal; every region and the
/// gateway take them from there (no other file carries them).
#include <string>

namespace neuroservo::task {

struct TaskParams {
  /// Too-close threshold [µm], finite and > 0: the pair is too close when r <= s_T.
  double s_T = 400.0;
  /// Bound of the drive norm (eq. 19), finite and > 0.
  double tau_max = 2000.0;
  /// Throws std::invalid_argument naming the field (prefixed by `where`) and its allowed range.
  void validate(const std::string& where = "task") const;
};

}  // namespace neuroservo::task
