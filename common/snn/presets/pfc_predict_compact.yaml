# PFC prediction member: the last 5 distance vectors -> LSM (random, fixed, 20 % inhibitory) -> FC stack -> predicted distance vector(s).
# Generated sizes follow SPEC §4 (compact preset); see docs/snn.md for the format.
# Compact: q = 3 predicted steps.
name: pfc_predict_compact
module: pfc_predict
preset: compact
T: 50
seed: 1
defaults: {k_r: 0.2, v_th: 0.5, surrogate: rectangular, surrogate_width: 1.0}
input:
  size: 200
  coding:
    - {name: s0_r, lo: 0, hi: 2000, neurons: 20}
    - {name: s0_theta, lo: -3.141592653589793, hi: 3.141592653589793, neurons: 10}
    - {name: s0_phi, lo: 0, hi: 3.141592653589793, neurons: 10}
    - {name: s1_r, lo: 0, hi: 2000, neurons: 20}
    - {name: s1_theta, lo: -3.141592653589793, hi: 3.141592653589793, neurons: 10}
    - {name: s1_phi, lo: 0, hi: 3.141592653589793, neurons: 10}
    - {name: s2_r, lo: 0, hi: 2000, neurons: 20}
    - {name: s2_theta, lo: -3.141592653589793, hi: 3.141592653589793, neurons: 10}
    - {name: s2_phi, lo: 0, hi: 3.141592653589793, neurons: 10}
    - {name: s3_r, lo: 0, hi: 2000, neurons: 20}
    - {name: s3_theta, lo: -3.141592653589793, hi: 3.141592653589793, neurons: 10}
    - {name: s3_phi, lo: 0, hi: 3.141592653589793, neurons: 10}
    - {name: s4_r, lo: 0, hi: 2000, neurons: 20}
    - {name: s4_theta, lo: -3.141592653589793, hi: 3.141592653589793, neurons: 10}
    - {name: s4_phi, lo: 0, hi: 3.141592653589793, neurons: 10}
layers:
  - {name: lsm, type: lsm, grid: [5, 5, 5], from: input, lambda: 2.0, inhibitory_fraction: 0.2, input_gain: 3.0, recurrent_gain: 1.0, seed: 1}
  - {name: fc1, type: dense, size: 256, from: lsm}
  - {name: fc2, type: dense, size: 128, from: fc1}
  - {name: out, type: dense, size: 120, from: fc2}
output:
  layer: out
  coding:
    - {name: p1_r, lo: 0, hi: 2000, neurons: 20}
    - {name: p1_theta, lo: -3.141592653589793, hi: 3.141592653589793, neurons: 10}
    - {name: p1_phi, lo: 0, hi: 3.141592653589793, neurons: 10}
    - {name: p2_r, lo: 0, hi: 2000, neurons: 20}
    - {name: p2_theta, lo: -3.141592653589793, hi: 3.141592653589793, neurons: 10}
    - {name: p2_phi, lo: 0, hi: 3.141592653589793, neurons: 10}
    - {name: p3_r, lo: 0, hi: 2000, neurons: 20}
    - {name: p3_theta, lo: -3.141592653589793, hi: 3.141592653589793, neurons: 10}
    - {name: p3_phi, lo: 0, hi: 3.141592653589793, neurons: 10}
