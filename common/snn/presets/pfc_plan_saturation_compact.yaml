# pfc_plan saturation subnetwork: tau_p1 (bounded attraction) and tau~ of tau_p2 (bounded predictive
# drive) -> tau_p of eq. 19, 'priority': tau_p2 + sat(tau_p1, tau_max - |tau_p2|), tau_max = 2000
# (regions/planning_snn.hpp). Inputs and outputs push-pull. The rotations in and out also come as
# fine pairs on [0, 0.3] rad/s (as the attraction's outputs), so the small rotations near the goal
# pass the block at the fine pairs' resolution.
name: pfc_plan_saturation_compact
module: pfc_plan
preset: compact
T: 20
seed: 1
defaults: {k_r: 0.2, v_th: 0.5, surrogate: rectangular, surrogate_width: 1.0}
input:
  size: 328
  coding:
    - {name: tau_p1_0_plus, lo: 0, hi: 2000, neurons: 12}
    - {name: tau_p1_0_minus, lo: 0, hi: 2000, neurons: 12}
    - {name: tau_p1_1_plus, lo: 0, hi: 2000, neurons: 12}
    - {name: tau_p1_1_minus, lo: 0, hi: 2000, neurons: 12}
    - {name: tau_p1_2_plus, lo: 0, hi: 2000, neurons: 12}
    - {name: tau_p1_2_minus, lo: 0, hi: 2000, neurons: 12}
    - {name: tau_p1_3_plus, lo: 0, hi: 2000, neurons: 12}
    - {name: tau_p1_3_minus, lo: 0, hi: 2000, neurons: 12}
    - {name: tau_p1_4_plus, lo: 0, hi: 2000, neurons: 12}
    - {name: tau_p1_4_minus, lo: 0, hi: 2000, neurons: 12}
    - {name: tau_p1_5_plus, lo: 0, hi: 2000, neurons: 12}
    - {name: tau_p1_5_minus, lo: 0, hi: 2000, neurons: 12}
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
    - {name: tau_p2_x_plus, lo: 0, hi: 1415, neurons: 12}
    - {name: tau_p2_x_minus, lo: 0, hi: 1415, neurons: 12}
    - {name: tau_p2_y_plus, lo: 0, hi: 1415, neurons: 12}
    - {name: tau_p2_y_minus, lo: 0, hi: 1415, neurons: 12}
    - {name: tau_p2_z_plus, lo: 0, hi: 1415, neurons: 12}
    - {name: tau_p2_z_minus, lo: 0, hi: 1415, neurons: 12}
layers:
  - {name: fc1, type: dense, size: 256, from: input}
  - {name: out, type: dense, size: 232, from: fc1}
output:
  layer: out
  coding:
    - {name: tau_p_0_plus, lo: 0, hi: 2000, neurons: 10}
    - {name: tau_p_0_minus, lo: 0, hi: 2000, neurons: 10}
    - {name: tau_p_1_plus, lo: 0, hi: 2000, neurons: 10}
    - {name: tau_p_1_minus, lo: 0, hi: 2000, neurons: 10}
    - {name: tau_p_2_plus, lo: 0, hi: 2000, neurons: 10}
    - {name: tau_p_2_minus, lo: 0, hi: 2000, neurons: 10}
    - {name: tau_p_3_plus, lo: 0, hi: 2000, neurons: 10}
    - {name: tau_p_3_minus, lo: 0, hi: 2000, neurons: 10}
    - {name: tau_p_4_plus, lo: 0, hi: 2000, neurons: 10}
    - {name: tau_p_4_minus, lo: 0, hi: 2000, neurons: 10}
    - {name: tau_p_5_plus, lo: 0, hi: 2000, neurons: 10}
    - {name: tau_p_5_minus, lo: 0, hi: 2000, neurons: 10}
    - {name: tau_p_6_plus, lo: 0, hi: 15, neurons: 6}
    - {name: tau_p_6_minus, lo: 0, hi: 15, neurons: 6}
    - {name: tau_p_7_plus, lo: 0, hi: 15, neurons: 6}
    - {name: tau_p_7_minus, lo: 0, hi: 15, neurons: 6}
    - {name: tau_p_8_plus, lo: 0, hi: 15, neurons: 6}
    - {name: tau_p_8_minus, lo: 0, hi: 15, neurons: 6}
    - {name: tau_p_9_plus, lo: 0, hi: 15, neurons: 6}
    - {name: tau_p_9_minus, lo: 0, hi: 15, neurons: 6}
    - {name: tau_p_6_fine_plus, lo: 0, hi: 0.3, neurons: 8}
    - {name: tau_p_6_fine_minus, lo: 0, hi: 0.3, neurons: 8}
    - {name: tau_p_7_fine_plus, lo: 0, hi: 0.3, neurons: 8}
    - {name: tau_p_7_fine_minus, lo: 0, hi: 0.3, neurons: 8}
    - {name: tau_p_8_fine_plus, lo: 0, hi: 0.3, neurons: 8}
    - {name: tau_p_8_fine_minus, lo: 0, hi: 0.3, neurons: 8}
    - {name: tau_p_9_fine_plus, lo: 0, hi: 0.3, neurons: 8}
    - {name: tau_p_9_fine_minus, lo: 0, hi: 0.3, neurons: 8}
