#pragma once
/// @file tiny_nets.hpp
/// Tiny network descriptions shared by the tests that train or fine-tune: small layers and
/// T = 10, a few seconds an epoch at most on a loaded machine.
#include <string>

namespace neuroservo::testing {

/// The cerebellum's layout (s_t as [r, θ, φ], s_T, the memory s̃_{t−1}; gate, two dense layers;
/// τ̃ and s̃ as push-pull pairs), tiny: `per_pair` neurons in each of the 12 output populations
/// (the dcn layer is 12 × that), named `name`.
inline std::string tiny_cerebellum(const std::string& name, int per_pair) {
  std::string s = "name: " + name + R"(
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
)";
  s += "  - {name: dcn, type: dense, size: " + std::to_string(12 * per_pair) + ", from: mf}\n";
  s += "output:\n  layer: dcn\n  coding:\n";
  for (const char* q : {"tau", "s_tilde"})
    for (const char* a : {"x", "y", "z"})
      for (const char* sign : {"plus", "minus"})
        s += std::string("    - {name: ") + q + "_" + a + "_" + sign + ", lo: 0, hi: " +
             (std::string(q) == "tau" ? "2500" : "500") + ", neurons: " +
             std::to_string(per_pair) + "}\n";
  return s;
}

/// The CLI tests' tiny cerebellum: two neurons a push-pull population.
inline const std::string kTinyCerebellum = tiny_cerebellum("cerebellum_cli_tiny", 2);

}  // namespace neuroservo::testing
