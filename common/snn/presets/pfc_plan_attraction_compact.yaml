# pfc_plan attraction subnetwork: x_d, x_t, x_{t-1} -> tau_p1 of eq. 16, bounded to tau_max = 2000
# (regions/planning_snn.hpp). Inputs are differences, push-pull: e<i> = x_d - x_t, d<i> = x_{t-1} - x_t
# (i in x's layout: u, v of a1, a2, b1, b2 in px, then the 4 angles, wrapped), and the current angles
# as cosine and sine, c8/s8..c11/s11 (the angle Jacobian depends on the pose; object a's angles lie
# near +-pi, where the angle itself, coded before as x8..x11, jumps by 2 pi: closed loop on exact
# features 147 goals of 200 with x<i>, 187 with c<i>/s<i>).
# Each image error is coded twice: coarse [0, 300] px (its direction when far) and fine [0, 8] px
# (clamped; one px asks ~300 of eq. 16's PI, so tau_p1 saturates within ~7 px of the goal).
# Rotations out: a coarse pair on [0, 15] rad/s and, after all coarse pairs, a fine pair on
# [0, 0.3] rad/s (0.0019 rad/s a spike): the fine pair carries the part within +-0.3, the coarse
# pair the rest (PfcPlanCoding::targets). Near the goal the rotations are small, and one coarse
# spike (0.125 rad/s) was more than they ask: closed loop, 34 goals of 200 without, 147 with.
name: pfc_plan_attraction_compact
module: pfc_plan
preset: compact
T: 20
seed: 1
defaults: {k_r: 0.2, v_th: 0.5, surrogate: rectangular, surrogate_width: 1.0}
input:
  size: 512
  coding:
    - {name: e0_plus, lo: 0, hi: 300, neurons: 8}
    - {name: e0_minus, lo: 0, hi: 300, neurons: 8}
    - {name: e1_plus, lo: 0, hi: 300, neurons: 8}
    - {name: e1_minus, lo: 0, hi: 300, neurons: 8}
    - {name: e2_plus, lo: 0, hi: 300, neurons: 8}
    - {name: e2_minus, lo: 0, hi: 300, neurons: 8}
    - {name: e3_plus, lo: 0, hi: 300, neurons: 8}
    - {name: e3_minus, lo: 0, hi: 300, neurons: 8}
    - {name: e4_plus, lo: 0, hi: 300, neurons: 8}
    - {name: e4_minus, lo: 0, hi: 300, neurons: 8}
    - {name: e5_plus, lo: 0, hi: 300, neurons: 8}
    - {name: e5_minus, lo: 0, hi: 300, neurons: 8}
    - {name: e6_plus, lo: 0, hi: 300, neurons: 8}
    - {name: e6_minus, lo: 0, hi: 300, neurons: 8}
    - {name: e7_plus, lo: 0, hi: 300, neurons: 8}
    - {name: e7_minus, lo: 0, hi: 300, neurons: 8}
    - {name: e0_fine_plus, lo: 0, hi: 8, neurons: 8}
    - {name: e0_fine_minus, lo: 0, hi: 8, neurons: 8}
    - {name: e1_fine_plus, lo: 0, hi: 8, neurons: 8}
    - {name: e1_fine_minus, lo: 0, hi: 8, neurons: 8}
    - {name: e2_fine_plus, lo: 0, hi: 8, neurons: 8}
    - {name: e2_fine_minus, lo: 0, hi: 8, neurons: 8}
    - {name: e3_fine_plus, lo: 0, hi: 8, neurons: 8}
    - {name: e3_fine_minus, lo: 0, hi: 8, neurons: 8}
    - {name: e4_fine_plus, lo: 0, hi: 8, neurons: 8}
    - {name: e4_fine_minus, lo: 0, hi: 8, neurons: 8}
    - {name: e5_fine_plus, lo: 0, hi: 8, neurons: 8}
    - {name: e5_fine_minus, lo: 0, hi: 8, neurons: 8}
    - {name: e6_fine_plus, lo: 0, hi: 8, neurons: 8}
    - {name: e6_fine_minus, lo: 0, hi: 8, neurons: 8}
    - {name: e7_fine_plus, lo: 0, hi: 8, neurons: 8}
    - {name: e7_fine_minus, lo: 0, hi: 8, neurons: 8}
    - {name: e8_plus, lo: 0, hi: 3.14159265358979, neurons: 6}
    - {name: e8_minus, lo: 0, hi: 3.14159265358979, neurons: 6}
    - {name: e9_plus, lo: 0, hi: 3.14159265358979, neurons: 6}
    - {name: e9_minus, lo: 0, hi: 3.14159265358979, neurons: 6}
    - {name: e10_plus, lo: 0, hi: 3.14159265358979, neurons: 6}
    - {name: e10_minus, lo: 0, hi: 3.14159265358979, neurons: 6}
    - {name: e11_plus, lo: 0, hi: 3.14159265358979, neurons: 6}
    - {name: e11_minus, lo: 0, hi: 3.14159265358979, neurons: 6}
    - {name: e8_fine_plus, lo: 0, hi: 0.2, neurons: 6}
    - {name: e8_fine_minus, lo: 0, hi: 0.2, neurons: 6}
    - {name: e9_fine_plus, lo: 0, hi: 0.2, neurons: 6}
    - {name: e9_fine_minus, lo: 0, hi: 0.2, neurons: 6}
    - {name: e10_fine_plus, lo: 0, hi: 0.2, neurons: 6}
    - {name: e10_fine_minus, lo: 0, hi: 0.2, neurons: 6}
    - {name: e11_fine_plus, lo: 0, hi: 0.2, neurons: 6}
    - {name: e11_fine_minus, lo: 0, hi: 0.2, neurons: 6}
    - {name: d0_plus, lo: 0, hi: 5, neurons: 4}
    - {name: d0_minus, lo: 0, hi: 5, neurons: 4}
    - {name: d1_plus, lo: 0, hi: 5, neurons: 4}
    - {name: d1_minus, lo: 0, hi: 5, neurons: 4}
    - {name: d2_plus, lo: 0, hi: 5, neurons: 4}
    - {name: d2_minus, lo: 0, hi: 5, neurons: 4}
    - {name: d3_plus, lo: 0, hi: 5, neurons: 4}
    - {name: d3_minus, lo: 0, hi: 5, neurons: 4}
    - {name: d4_plus, lo: 0, hi: 5, neurons: 4}
    - {name: d4_minus, lo: 0, hi: 5, neurons: 4}
    - {name: d5_plus, lo: 0, hi: 5, neurons: 4}
    - {name: d5_minus, lo: 0, hi: 5, neurons: 4}
    - {name: d6_plus, lo: 0, hi: 5, neurons: 4}
    - {name: d6_minus, lo: 0, hi: 5, neurons: 4}
    - {name: d7_plus, lo: 0, hi: 5, neurons: 4}
    - {name: d7_minus, lo: 0, hi: 5, neurons: 4}
    - {name: d8_plus, lo: 0, hi: 0.05, neurons: 4}
    - {name: d8_minus, lo: 0, hi: 0.05, neurons: 4}
    - {name: d9_plus, lo: 0, hi: 0.05, neurons: 4}
    - {name: d9_minus, lo: 0, hi: 0.05, neurons: 4}
    - {name: d10_plus, lo: 0, hi: 0.05, neurons: 4}
    - {name: d10_minus, lo: 0, hi: 0.05, neurons: 4}
    - {name: d11_plus, lo: 0, hi: 0.05, neurons: 4}
    - {name: d11_minus, lo: 0, hi: 0.05, neurons: 4}
    - {name: c8, lo: -1, hi: 1, neurons: 8}
    - {name: s8, lo: -1, hi: 1, neurons: 8}
    - {name: c9, lo: -1, hi: 1, neurons: 8}
    - {name: s9, lo: -1, hi: 1, neurons: 8}
    - {name: c10, lo: -1, hi: 1, neurons: 8}
    - {name: s10, lo: -1, hi: 1, neurons: 8}
    - {name: c11, lo: -1, hi: 1, neurons: 8}
    - {name: s11, lo: -1, hi: 1, neurons: 8}
layers:
  - {name: fc1, type: dense, size: 192, from: input}
  - {name: fc2, type: dense, size: 96, from: fc1}
  - {name: out, type: dense, size: 232, from: fc2}
output:
  # Push-pull pairs: value = plus - minus (translations um/s, rotations rad/s), bounded targets (see header).
  layer: out
  coding:
    - {name: tau_p1_0_plus, lo: 0, hi: 2000, neurons: 10}
    - {name: tau_p1_0_minus, lo: 0, hi: 2000, neurons: 10}
    - {name: tau_p1_1_plus, lo: 0, hi: 2000, neurons: 10}
    - {name: tau_p1_1_minus, lo: 0, hi: 2000, neurons: 10}
    - {name: tau_p1_2_plus, lo: 0, hi: 2000, neurons: 10}
    - {name: tau_p1_2_minus, lo: 0, hi: 2000, neurons: 10}
    - {name: tau_p1_3_plus, lo: 0, hi: 2000, neurons: 10}
    - {name: tau_p1_3_minus, lo: 0, hi: 2000, neurons: 10}
    - {name: tau_p1_4_plus, lo: 0, hi: 2000, neurons: 10}
    - {name: tau_p1_4_minus, lo: 0, hi: 2000, neurons: 10}
    - {name: tau_p1_5_plus, lo: 0, hi: 2000, neurons: 10}
    - {name: tau_p1_5_minus, lo: 0, hi: 2000, neurons: 10}
    - {name: tau_p1_6_plus, lo: 0, hi: 15, neurons: 6}
    - {name: tau_p1_6_minus, lo: 0, hi: 15, neurons: 6}
    - {name: tau_p1_7_plus, lo: 0, hi: 15, neurons: 6}
    - {name: tau_p1_7_minus, lo: 0, hi: 15, neurons: 6}
    - {name: tau_p1_8_plus, lo: 0, hi: 15, neurons: 6}
    - {name: tau_p1_8_minus, lo: 0, hi: 15, neurons: 6}
    - {name: tau_p1_9_plus, lo: 0, hi: 15, neurons: 6}
    - {name: tau_p1_9_minus, lo: 0, hi: 15, neurons: 6}
    - {name: tau_p1_6_fine_plus, lo: 0, hi: 0.3, neurons: 8}
    - {name: tau_p1_6_fine_minus, lo: 0, hi: 0.3, neurons: 8}
    - {name: tau_p1_7_fine_plus, lo: 0, hi: 0.3, neurons: 8}
    - {name: tau_p1_7_fine_minus, lo: 0, hi: 0.3, neurons: 8}
    - {name: tau_p1_8_fine_plus, lo: 0, hi: 0.3, neurons: 8}
    - {name: tau_p1_8_fine_minus, lo: 0, hi: 0.3, neurons: 8}
    - {name: tau_p1_9_fine_plus, lo: 0, hi: 0.3, neurons: 8}
    - {name: tau_p1_9_fine_minus, lo: 0, hi: 0.3, neurons: 8}
