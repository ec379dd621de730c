#pragma once
/// @file tiny_nets.hpp
/// Tiny network descriptions shared by the tests that train or fine-tune through the CLI: small
/// layers and T = 10, a few seconds an epoch at most on a loaded machine.

namespace neuroservo::testing {

/// The cerebellum's layout (s_t as [r, θ, φ], s_T, the memory s̃_{t−1}; gate, two dense layers;
/// τ̃ and s̃ as push-pull pairs), tiny.
inline constexpr const char* kTinyCerebellum = R"(
name: cerebellum_cli_tiny
module: cerebellum
preset: custom
T: 10
seed: 5
input:
  size: 120
  coding:
    - {name: s_r, lo: 0, hi: 500, neurons: 50}
    - {name: s_theta, lo: -3.141592653589793, hi: 3.141592653589793, neurons: 10}
    - {name: s_phi, lo: 0, hi: 3.141592653589793, neurons: 10}
    - {name: s_T, lo: 0, hi: 1000, neurons: 20}
    - {name: s_prev_x, lo: -500, hi: 500, neurons: 10}
    - {name: s_prev_y, lo: -500, hi: 500, neurons: 10}
    - {name: s_prev_z, lo: -500, hi: 500, neurons: 10}
layers:
  - {name: gate, type: gate, size: 1, k_r: 0.0, bias: false, from: [{layer: input, slice: [0, 50], constant: 0.0125, trainable: false}], inhibits: [mf, dcn], strength: 10.0}
  - {name: mf, type: dense, size: 32, from: input}
  - {name: dcn, type: dense, size: 24, from: mf}
output:
  layer: dcn
  coding:
    - {name: tau_x_plus, lo: 0, hi: 2500, neurons: 2}
    - {name: tau_x_minus, lo: 0, hi: 2500, neurons: 2}
    - {name: tau_y_plus, lo: 0, hi: 2500, neurons: 2}
    - {name: tau_y_minus, lo: 0, hi: 2500, neurons: 2}
    - {name: tau_z_plus, lo: 0, hi: 2500, neurons: 2}
    - {name: tau_z_minus, lo: 0, hi: 2500, neurons: 2}
    - {name: s_tilde_x_plus, lo: 0, hi: 500, neurons: 2}
    - {name: s_tilde_x_minus, lo: 0, hi: 500, neurons: 2}
    - {name: s_tilde_y_plus, lo: 0, hi: 500, neurons: 2}
    - {name: s_tilde_y_minus, lo: 0, hi: 500, neurons: 2}
    - {name: s_tilde_z_plus, lo: 0, hi: 500, neurons: 2}
    - {name: s_tilde_z_minus, lo: 0, hi: 500, neurons: 2}
)";

}  // namespace neuroservo::testing
