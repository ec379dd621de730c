# pfc_plan attraction subnetwork: x_d, x_t, x_{t-1} -> tau_p1 of eq. 16, bounded to tau_max = 2000
# (regions/planning_snn.hpp). Inputs are differences, push-pull: e<i> = x_d - x_t, d<i> = x_{t-1} - x_t
# (i in x's layout: u, v of a1, a2, b1, b2 in px, then the 4 angles, wrapped), and the current angles
# x8..x11 (the angle Jacobian depends on the pose).
# Paper sizes (SPEC §4): 36 values (x_d - x_t, x_{t-1} - x_t as push-pull pairs, x_t) in 1440 inputs,
# FC 1000, output 800 (10 values, push-pull, 40 neurons a half). Not trained here.
name: pfc_plan_attraction_paper
module: pfc_plan
preset: paper
T: 50
seed: 1
defaults: {k_r: 0.2, v_th: 0.5, surrogate: rectangular, surrogate_width: 1.0}
input:
  size: 1440
  coding:
    - {name: e0_plus, lo: 0, hi: 300, neurons: 24}
    - {name: e0_minus, lo: 0, hi: 300, neurons: 24}
    - {name: e1_plus, lo: 0, hi: 300, neurons: 24}
    - {name: e1_minus, lo: 0, hi: 300, neurons: 24}
    - {name: e2_plus, lo: 0, hi: 300, neurons: 24}
    - {name: e2_minus, lo: 0, hi: 300, neurons: 24}
    - {name: e3_plus, lo: 0, hi: 300, neurons: 24}
    - {name: e3_minus, lo: 0, hi: 300, neurons: 24}
    - {name: e4_plus, lo: 0, hi: 300, neurons: 24}
    - {name: e4_minus, lo: 0, hi: 300, neurons: 24}
    - {name: e5_plus, lo: 0, hi: 300, neurons: 24}
    - {name: e5_minus, lo: 0, hi: 300, neurons: 24}
    - {name: e6_plus, lo: 0, hi: 300, neurons: 24}
    - {name: e6_minus, lo: 0, hi: 300, neurons: 24}
    - {name: e7_plus, lo: 0, hi: 300, neurons: 24}
    - {name: e7_minus, lo: 0, hi: 300, neurons: 24}
    - {name: e8_plus, lo: 0, hi: 3.14159265358979, neurons: 24}
    - {name: e8_minus, lo: 0, hi: 3.14159265358979, neurons: 24}
    - {name: e9_plus, lo: 0, hi: 3.14159265358979, neurons: 24}
    - {name: e9_minus, lo: 0, hi: 3.14159265358979, neurons: 24}
    - {name: e10_plus, lo: 0, hi: 3.14159265358979, neurons: 24}
    - {name: e10_minus, lo: 0, hi: 3.14159265358979, neurons: 24}
    - {name: e11_plus, lo: 0, hi: 3.14159265358979, neurons: 24}
    - {name: e11_minus, lo: 0, hi: 3.14159265358979, neurons: 24}
    - {name: d0_plus, lo: 0, hi: 5, neurons: 24}
    - {name: d0_minus, lo: 0, hi: 5, neurons: 24}
    - {name: d1_plus, lo: 0, hi: 5, neurons: 24}
    - {name: d1_minus, lo: 0, hi: 5, neurons: 24}
    - {name: d2_plus, lo: 0, hi: 5, neurons: 24}
    - {name: d2_minus, lo: 0, hi: 5, neurons: 24}
    - {name: d3_plus, lo: 0, hi: 5, neurons: 24}
    - {name: d3_minus, lo: 0, hi: 5, neurons: 24}
    - {name: d4_plus, lo: 0, hi: 5, neurons: 24}
    - {name: d4_minus, lo: 0, hi: 5, neurons: 24}
    - {name: d5_plus, lo: 0, hi: 5, neurons: 24}
    - {name: d5_minus, lo: 0, hi: 5, neurons: 24}
    - {name: d6_plus, lo: 0, hi: 5, neurons: 24}
    - {name: d6_minus, lo: 0, hi: 5, neurons: 24}
    - {name: d7_plus, lo: 0, hi: 5, neurons: 24}
    - {name: d7_minus, lo: 0, hi: 5, neurons: 24}
    - {name: d8_plus, lo: 0, hi: 0.05, neurons: 24}
    - {name: d8_minus, lo: 0, hi: 0.05, neurons: 24}
    - {name: d9_plus, lo: 0, hi: 0.05, neurons: 24}
    - {name: d9_minus, lo: 0, hi: 0.05, neurons: 24}
    - {name: d10_plus, lo: 0, hi: 0.05, neurons: 24}
    - {name: d10_minus, lo: 0, hi: 0.05, neurons: 24}
    - {name: d11_plus, lo: 0, hi: 0.05, neurons: 24}
    - {name: d11_minus, lo: 0, hi: 0.05, neurons: 24}
    - {name: x0, lo: 0, hi: 1000, neurons: 24}
    - {name: x1, lo: 0, hi: 1000, neurons: 24}
    - {name: x2, lo: 0, hi: 1000, neurons: 24}
    - {name: x3, lo: 0, hi: 1000, neurons: 24}
    - {name: x4, lo: 0, hi: 1000, neurons: 24}
    - {name: x5, lo: 0, hi: 1000, neurons: 24}
    - {name: x6, lo: 0, hi: 1000, neurons: 24}
    - {name: x7, lo: 0, hi: 1000, neurons: 24}
    - {name: x8, lo: -3.14159, hi: 3.14159265358979, neurons: 24}
    - {name: x9, lo: -3.14159, hi: 3.14159265358979, neurons: 24}
    - {name: x10, lo: -3.14159, hi: 3.14159265358979, neurons: 24}
    - {name: x11, lo: -3.14159, hi: 3.14159265358979, neurons: 24}
layers:
  - {name: fc1, type: dense, size: 1000, from: input}
  - {name: out, type: dense, size: 800, from: fc1}
output:
  # Push-pull pairs: value = plus - minus (translations um/s, rotations rad/s), bounded targets (see header).
  layer: out
  coding:
    - {name: tau_p1_0_plus, lo: 0, hi: 2000, neurons: 40}
    - {name: tau_p1_0_minus, lo: 0, hi: 2000, neurons: 40}
    - {name: tau_p1_1_plus, lo: 0, hi: 2000, neurons: 40}
    - {name: tau_p1_1_minus, lo: 0, hi: 2000, neurons: 40}
    - {name: tau_p1_2_plus, lo: 0, hi: 2000, neurons: 40}
    - {name: tau_p1_2_minus, lo: 0, hi: 2000, neurons: 40}
    - {name: tau_p1_3_plus, lo: 0, hi: 2000, neurons: 40}
    - {name: tau_p1_3_minus, lo: 0, hi: 2000, neurons: 40}
    - {name: tau_p1_4_plus, lo: 0, hi: 2000, neurons: 40}
    - {name: tau_p1_4_minus, lo: 0, hi: 2000, neurons: 40}
    - {name: tau_p1_5_plus, lo: 0, hi: 2000, neurons: 40}
    - {name: tau_p1_5_minus, lo: 0, hi: 2000, neurons: 40}
    - {name: tau_p1_6_plus, lo: 0, hi: 15, neurons: 40}
    - {name: tau_p1_6_minus, lo: 0, hi: 15, neurons: 40}
    - {name: tau_p1_7_plus, lo: 0, hi: 15, neurons: 40}
    - {name: tau_p1_7_minus, lo: 0, hi: 15, neurons: 40}
    - {name: tau_p1_8_plus, lo: 0, hi: 15, neurons: 40}
    - {name: tau_p1_8_minus, lo: 0, hi: 15, neurons: 40}
    - {name: tau_p1_9_plus, lo: 0, hi: 15, neurons: 40}
    - {name: tau_p1_9_minus, lo: 0, hi: 15, neurons: 40}
