#pragma once
/// @file gains_update.hpp
/// One gains file, written by several tuning stages (`neuroservo tune`), none undoing another:
/// each stage owns some keys of the file and its own provenance comment lines
/// ('# <stage>: ...'), and rewrites only those; every other line (keys no stage owns, other
/// stages' keys and lines, hand-written comments) is kept byte for byte. Why text and not a
/// YAML round trip: re-emitting the file would rewrite every key and drop the comments that say
/// where each part came from.
#include <string>
#include <vector>

#include "neuroservo/control/gains.hpp"

namespace neuroservo::control {

enum class TuningStage { repulsion, baseline, attraction, predictive };

/// The stages in the order `neuroservo tune all` runs them (predictive last: its closed loop
/// runs the gains the others wrote), by name.
inline const std::vector<std::string> kTuningStageValues{"repulsion", "baseline", "attraction",
                                                         "predictive"};
std::string to_string(TuningStage stage);
/// Throws std::invalid_argument listing kTuningStageValues.
TuningStage tuning_stage_from_string(const std::string& name);

/// The keys a stage owns, as "section.key": repulsion K_rs, K_rd; baseline k_s, k_d; attraction
/// K_ap, K_ai; predictive K_ar.
std::vector<std::string> owned_keys(TuningStage stage);

/// `text` (a gains file) with the stage's keys set to `tuned`'s values, formatted as
/// write_gains_yaml writes them, and its provenance lines replaced by `provenance` (one comment
/// line "# <stage>: <line>" each; they take the place of the old ones, or end the file's leading
/// comment block when there were none). Every other line is kept byte for byte. Throws
/// std::invalid_argument prefixed with `source` when `text` is not a valid gains file
/// (parse_gains), or a key the stage owns is not a block line of its section ("  K_rs:" under
/// "repulsion:", as write_gains_yaml lays it out).
std::string update_gains_text(const std::string& text, TuningStage stage,
                              const ControlGains& tuned,
                              const std::vector<std::string>& provenance,
                              const std::string& source = "<string>");

/// update_gains_text on the file at `path`, written back through `path`.part (renamed when
/// complete, so a failed stage leaves the file as it was). Throws std::runtime_error when the
/// file cannot be read or written.
void update_gains_file(const std::string& path, TuningStage stage, const ControlGains& tuned,
                       const std::vector<std::string>& provenance);

}  // namespace neuroservo::control
