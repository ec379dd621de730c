#pragma once
/// @file config.hpp
/// The gateway service's config file, read by neuroservo-gateway and by the in-process loop of
/// `neuroservo eval` (evaluation::load_deployment). The norm bound τ_max (eq. 19) is not here:
/// it is the task's (the rig config's task.tau_max), taken from task/goal. Keys (all optional):
///   axis_max: [10 numbers] per-axis bound (µm/s x6, rad/s x4)
///   deadline_s: 0.5        input deadline; a silent required input triggers a safe stop
///   inputs: [{name: pfc, topic: pfc/torque, required: true}, ...]
#include <neuroservo/gateway/gateway.hpp>
#include <neuroservo/io/config.hpp>

namespace neuroservo::gateway {

/// Reads and validates every key with GatewayParams' and InputSpec's declarations (unknown keys,
/// bad and inconsistent values throw io::ConfigError naming the file and the key).
GatewayParams load_params(io::ConfigReader& cfg);

}  // namespace neuroservo::gateway
