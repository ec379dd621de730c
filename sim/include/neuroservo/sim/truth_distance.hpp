#pragma once
/// @file truth_distance.hpp
/// The exact closest distance for the rig's ground truth and the scenario sampler: the geometry
/// library's certified Ceres solver (SPEC §3) wrapped as a ClosestDistanceFn.
#include "neuroservo/sim/rig.hpp"

namespace neuroservo::sim {

/// A hook for Rig::set_closest_distance / ScenarioSampler::set_closest_distance. Every answer is
/// certified (gap ≤ 1e-3 µm); one that cannot be certified yields nullopt (truth says so instead
/// of carrying a wrong distance).
ClosestDistanceFn certified_closest_distance();

}  // namespace neuroservo::sim
