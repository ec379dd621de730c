# pfc_plan intrusion subnetwork: the prediction summary + s_T -> tau~ of eq. 17 (the drive tau_p2 =
# [-tau~; tau~; 0]), bounded so |tau_p2| <= tau_max = 2000, gated off when min_j r_bar_{t+j} > s_T
# (regions/planning_snn.hpp). Per horizon step j: r<j> = |s_bar_j| on [250, 450] um (beyond clamps: the
# spring K_ar (s_T - r) saturates the drive ~35 um inside s_T), d<j>_* = s_bar_j / r_bar_j, sigma<j> (eq. 18).
name: pfc_plan_intrusion_compact
module: pfc_plan
preset: compact
T: 20
seed: 1
defaults: {k_r: 0.2, v_th: 0.5, surrogate: rectangular, surrogate_width: 1.0}
input:
  size: 290
  coding:
    - {name: r_min, lo: 0, hi: 500, neurons: 100}
    - {name: s_T, lo: 0, hi: 1000, neurons: 10}
    - {name: r1, lo: 250, hi: 450, neurons: 20}
    - {name: r2, lo: 250, hi: 450, neurons: 20}
    - {name: r3, lo: 250, hi: 450, neurons: 20}
    - {name: d1_x, lo: -1, hi: 1, neurons: 10}
    - {name: d1_y, lo: -1, hi: 1, neurons: 10}
    - {name: d1_z, lo: -1, hi: 1, neurons: 10}
    - {name: d2_x, lo: -1, hi: 1, neurons: 10}
    - {name: d2_y, lo: -1, hi: 1, neurons: 10}
    - {name: d2_z, lo: -1, hi: 1, neurons: 10}
    - {name: d3_x, lo: -1, hi: 1, neurons: 10}
    - {name: d3_y, lo: -1, hi: 1, neurons: 10}
    - {name: d3_z, lo: -1, hi: 1, neurons: 10}
    - {name: sigma1, lo: 0, hi: 100, neurons: 10}
    - {name: sigma2, lo: 0, hi: 100, neurons: 10}
    - {name: sigma3, lo: 0, hi: 100, neurons: 10}
layers:
  # Comparison neuron on the r_min population (min_j r_bar_{t+j}), no leak: fires while it spikes
  # faster than at r_min = s_T = 400 um and then silences the block (eq. 17's gate). r_min is coded on
  # [0, 500] um (beyond clamps, so the gate stays on); it switches within one spike a step
  # (5 um) below s_T, as the cerebellum's gate.
  - {name: gate, type: gate, size: 1, k_r: 0.0, bias: false, from: [{layer: input, slice: [0, 100], constant: 0.00625, trainable: false}], inhibits: [fc1, fc2, out], strength: 10.0}
  - {name: fc1, type: dense, size: 128, from: input}
  - {name: fc2, type: dense, size: 128, from: fc1}
  - {name: out, type: dense, size: 72, from: fc2}
output:
  # Push-pull pairs (value = plus - minus), so a block the gate silences decodes to exactly zero.
  layer: out
  coding:
    - {name: tau_p2_x_plus, lo: 0, hi: 1415, neurons: 12}
    - {name: tau_p2_x_minus, lo: 0, hi: 1415, neurons: 12}
    - {name: tau_p2_y_plus, lo: 0, hi: 1415, neurons: 12}
    - {name: tau_p2_y_minus, lo: 0, hi: 1415, neurons: 12}
    - {name: tau_p2_z_plus, lo: 0, hi: 1415, neurons: 12}
    - {name: tau_p2_z_minus, lo: 0, hi: 1415, neurons: 12}
