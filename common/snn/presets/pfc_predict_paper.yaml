# PFC prediction member: the last 5 distance vectors -> LSM (random, fixed, 20 % inhibitory) ->
# trained FC readout -> the next q = 3 distance vectors (SPEC §4; docs/snn.md, "The prediction
# member"). The coding is relative and Cartesian (regions/prediction_snn.hpp, PfcPredictCoding):
#   inputs  d_k = s_t - s_{t-k}, k = 1..4, each axis as a push-pull pair (plus = max(d, 0),
#           minus = max(-d, 0), so no motion is silence), on [0, 100 k] um;
#   outputs s_{t+j} - s_t, j = 1..3, each axis as a push-pull pair on [0, 100 j] um (value =
#           plus - minus, so no motion is a silent pair); the backend adds s_t.
# Ranges from the data: on `neuroservo dataset --module pfc_predict --count 20000 --seed 201`
# |s_t - s_{t-k}| has its 99.9th percentile at 102, 200, 300, 399 um for k = 1..4 and
# |s_{t+j} - s_t| at 105, 202, 300 um (larger values are clamped). The former absolute coding
# ([r, theta, phi], r on [0, 2000] um with 20 neurons: 2 um a spike at T = 50 for a state that
# spans 0..5800 um and a one-step change of std 20-31 um an axis) is what this replaces.
# Members differ in LSM seed and lambda (neuroservo train pfc_predict --member i).
# Paper sizes: about 3250 input neurons (24 populations of 135 = 3240), LSM 7x7x7, FC 2000, 2000,
# 1000, about 650 outputs (18 populations of 36 = 648: q = 3 steps, where the paper's 650 fit one),
# T = 50. Not trained here (4-20 samples/s on 2 cores, docs/snn.md).
name: pfc_predict_paper
module: pfc_predict
preset: paper
T: 50
seed: 1
defaults: {k_r: 0.2, v_th: 0.5, surrogate: rectangular, surrogate_width: 1.0}
input:
  size: 3240
  coding:
    - {name: d1_x_plus, lo: 0, hi: 100, neurons: 135}
    - {name: d1_x_minus, lo: 0, hi: 100, neurons: 135}
    - {name: d1_y_plus, lo: 0, hi: 100, neurons: 135}
    - {name: d1_y_minus, lo: 0, hi: 100, neurons: 135}
    - {name: d1_z_plus, lo: 0, hi: 100, neurons: 135}
    - {name: d1_z_minus, lo: 0, hi: 100, neurons: 135}
    - {name: d2_x_plus, lo: 0, hi: 200, neurons: 135}
    - {name: d2_x_minus, lo: 0, hi: 200, neurons: 135}
    - {name: d2_y_plus, lo: 0, hi: 200, neurons: 135}
    - {name: d2_y_minus, lo: 0, hi: 200, neurons: 135}
    - {name: d2_z_plus, lo: 0, hi: 200, neurons: 135}
    - {name: d2_z_minus, lo: 0, hi: 200, neurons: 135}
    - {name: d3_x_plus, lo: 0, hi: 300, neurons: 135}
    - {name: d3_x_minus, lo: 0, hi: 300, neurons: 135}
    - {name: d3_y_plus, lo: 0, hi: 300, neurons: 135}
    - {name: d3_y_minus, lo: 0, hi: 300, neurons: 135}
    - {name: d3_z_plus, lo: 0, hi: 300, neurons: 135}
    - {name: d3_z_minus, lo: 0, hi: 300, neurons: 135}
    - {name: d4_x_plus, lo: 0, hi: 400, neurons: 135}
    - {name: d4_x_minus, lo: 0, hi: 400, neurons: 135}
    - {name: d4_y_plus, lo: 0, hi: 400, neurons: 135}
    - {name: d4_y_minus, lo: 0, hi: 400, neurons: 135}
    - {name: d4_z_plus, lo: 0, hi: 400, neurons: 135}
    - {name: d4_z_minus, lo: 0, hi: 400, neurons: 135}
layers:
  - {name: lsm, type: lsm, grid: [7, 7, 7], from: input, lambda: 2.0, inhibitory_fraction: 0.2, input_gain: 1.5, recurrent_gain: 1.0, seed: 1}
  - {name: fc1, type: dense, size: 2000, from: lsm}
  - {name: fc2, type: dense, size: 2000, from: fc1}
  - {name: fc3, type: dense, size: 1000, from: fc2}
  - {name: out, type: dense, size: 648, from: fc3}
output:
  layer: out
  coding:
    - {name: p1_x_plus, lo: 0, hi: 100, neurons: 36}
    - {name: p1_x_minus, lo: 0, hi: 100, neurons: 36}
    - {name: p1_y_plus, lo: 0, hi: 100, neurons: 36}
    - {name: p1_y_minus, lo: 0, hi: 100, neurons: 36}
    - {name: p1_z_plus, lo: 0, hi: 100, neurons: 36}
    - {name: p1_z_minus, lo: 0, hi: 100, neurons: 36}
    - {name: p2_x_plus, lo: 0, hi: 200, neurons: 36}
    - {name: p2_x_minus, lo: 0, hi: 200, neurons: 36}
    - {name: p2_y_plus, lo: 0, hi: 200, neurons: 36}
    - {name: p2_y_minus, lo: 0, hi: 200, neurons: 36}
    - {name: p2_z_plus, lo: 0, hi: 200, neurons: 36}
    - {name: p2_z_minus, lo: 0, hi: 200, neurons: 36}
    - {name: p3_x_plus, lo: 0, hi: 300, neurons: 36}
    - {name: p3_x_minus, lo: 0, hi: 300, neurons: 36}
    - {name: p3_y_plus, lo: 0, hi: 300, neurons: 36}
    - {name: p3_y_minus, lo: 0, hi: 300, neurons: 36}
    - {name: p3_z_plus, lo: 0, hi: 300, neurons: 36}
    - {name: p3_z_minus, lo: 0, hi: 300, neurons: 36}
