#pragma once
/// @file exact_calibration.hpp
/// The calibration a perfect `neuroservo calibrate` run would give on the simulated rig: the
/// simulator's exact image Jacobians at the rig's current pose, the objects' true radii and
/// lengths, each camera's principal-point row. It reads the truth, so it is for what may
/// (training labels, evaluation, benches), never for a region.
#include <string>

#include <neuroservo/regions/calibration.hpp>
#include <neuroservo/sim/rig.hpp>

namespace neuroservo::evaluation {

/// `source` is stored in Calibration::source.
regions::Calibration exact_calibration(const sim::Rig& rig,
                                       std::string source = "simulator model (exact)");

}  // namespace neuroservo::evaluation
