# PFC prediction member: the last 5 distance vectors -> LSM (random, fixed, 20 % inhibitory) -> FC stack -> predicted distance vector(s).
# Generated sizes follow SPEC §4 (paper preset); see docs/snn.md for the format.
# Paper: FC 2000, 2000, 1000 and an output group of 650 (one predicted step: 400 r + 125 theta + 125 phi).
name: pfc_predict_paper
module: pfc_predict
preset: paper
T: 50
seed: 1
defaults: {k_r: 0.2, v_th: 0.5, surrogate: rectangular, surrogate_width: 1.0}
input:
  size: 3250
  coding:
    - {name: s0_r, lo: 0, hi: 10000, neurons: 400}
    - {name: s0_theta, lo: -3.141592653589793, hi: 3.141592653589793, neurons: 125}
    - {name: s0_phi, lo: 0, hi: 3.141592653589793, neurons: 125}
    - {name: s1_r, lo: 0, hi: 10000, neurons: 400}
    - {name: s1_theta, lo: -3.141592653589793, hi: 3.141592653589793, neurons: 125}
    - {name: s1_phi, lo: 0, hi: 3.141592653589793, neurons: 125}
    - {name: s2_r, lo: 0, hi: 10000, neurons: 400}
    - {name: s2_theta, lo: -3.141592653589793, hi: 3.141592653589793, neurons: 125}
    - {name: s2_phi, lo: 0, hi: 3.141592653589793, neurons: 125}
    - {name: s3_r, lo: 0, hi: 10000, neurons: 400}
    - {name: s3_theta, lo: -3.141592653589793, hi: 3.141592653589793, neurons: 125}
    - {name: s3_phi, lo: 0, hi: 3.141592653589793, neurons: 125}
    - {name: s4_r, lo: 0, hi: 10000, neurons: 400}
    - {name: s4_theta, lo: -3.141592653589793, hi: 3.141592653589793, neurons: 125}
    - {name: s4_phi, lo: 0, hi: 3.141592653589793, neurons: 125}
layers:
  - {name: lsm, type: lsm, grid: [7, 7, 7], from: input, lambda: 2.0, inhibitory_fraction: 0.2, input_gain: 3.0, recurrent_gain: 1.0, seed: 1}
  - {name: fc1, type: dense, size: 2000, from: lsm}
  - {name: fc2, type: dense, size: 2000, from: fc1}
  - {name: fc3, type: dense, size: 1000, from: fc2}
  - {name: out, type: dense, size: 650, from: fc3}
output:
  layer: out
  coding:
    - {name: p1_r, lo: 0, hi: 10000, neurons: 400}
    - {name: p1_theta, lo: -3.141592653589793, hi: 3.141592653589793, neurons: 125}
    - {name: p1_phi, lo: 0, hi: 3.141592653589793, neurons: 125}
