#pragma once
/// @file task.hpp
/// The task's parameters (SPEC §1): the too-close threshold s_T and the drive bound τ_max. One
/// source: the rig's config (`task:`), published with the goal on task/goal; every region and the
/// gateway take them from there (no other file carries them).
#include <string>

#include <neuroservo/io/param.hpp>

namespace neuroservo::task {

struct TaskParams {
  /// Too-close threshold [µm]: the pair is too close when r <= s_T.
  double s_T = 400.0;
  /// Bound of the drive norm (eq. 19).
  double tau_max = 2000.0;
  /// Throws std::invalid_argument (io::ParamError) naming the field, prefixed by `where`, and its
  /// allowed range (table()).
  void validate(const std::string& where = "task") const;

  /// s_T and tau_max with their ranges, declared once: for validate, the rig's `task:` reader and
  /// the key documentation.
  static const io::Table<TaskParams>& table();
};

}  // namespace neuroservo::task
