# High-level visual cortex (VH): V1's state x_t -> the distance s_t (SPEC §4;
# docs/snn.md, "The high-level visual cortex"). Structure: a fixed calibrated stage in the coding
# (regions/high_visual_cortex_snn.hpp, VhCoding) applies eqs. 9-10 with the calibration the model
# records, so the network learns eq. 11 from the two cylinders' relative end-face centre p_s
# (p_x, p_y, p_z and its length p_r, um) and their axes d_a, d_b (unit vectors).
# Ranges from the data: on `neuroservo dataset --module vh --count 50000 --seed 301` |p_s| a
# component has its 99.9th percentile at 6221 um (max 6874), |p_s| at 8147 um, r at 4317 um (max 5670); larger values clamp.
# Outputs: s Cartesian as push-pull pairs (value = plus - minus, each on [0, 5000] um with 50
# neurons: 5 um a spike, SPEC §2's Delta = (hi - lo) / (N T); |s_x|, |s_y| have their 99.9th
# percentile at 2354 um, |s_z| at 3900 um, max 4775 um); the region publishes [r, theta, phi]
# of the decoded s. Contact is a silent network and nothing wraps around at +-pi. Measured on the
# same 12 000 states and 3 epochs, this gave r std 209 um on the test set against 283 um for
# [r, theta, phi] outputs (r 200, theta 50, phi 50 neurons; docs/snn.md); vh_paper keeps the
# paper's [r, theta, phi].
# Inputs also in the cylinders' own frames (pa_along, pa_perp: b's end face along and off a's
# axis; pb_along, pb_perp: a's along and off b's; d_dot = d_a . d_b): for long cylinders side by
# side the distance is the small offset between their axes, which the world-frame p_s resolves
# only to its 130 um neuron spacing. Measured (6 epochs, same data and schedule): on the all-SNN
# loop's states within 100 um of contact r read +90 um high against +282 without them, and the
# mixed test set's r std fell from 140 to 100 um (docs/snn.md, "VH in the cylinders' frames").
name: vh_compact
module: vh
preset: compact
T: 20
seed: 1
defaults: {k_r: 0.2, v_th: 0.5, surrogate: rectangular, surrogate_width: 1.0}
input:
  size: 960
  coding:
    - {name: p_x, lo: -6500, hi: 6500, neurons: 100}
    - {name: p_y, lo: -6500, hi: 6500, neurons: 100}
    - {name: p_z, lo: -6500, hi: 6500, neurons: 100}
    - {name: p_r, lo: 0, hi: 8500, neurons: 100}
    - {name: da_x, lo: -1, hi: 1, neurons: 20}
    - {name: da_y, lo: -1, hi: 1, neurons: 20}
    - {name: da_z, lo: -1, hi: 1, neurons: 20}
    - {name: db_x, lo: -1, hi: 1, neurons: 20}
    - {name: db_y, lo: -1, hi: 1, neurons: 20}
    - {name: db_z, lo: -1, hi: 1, neurons: 20}
    - {name: pa_along, lo: -8000, hi: 8000, neurons: 100}
    - {name: pa_perp, lo: 0, hi: 4000, neurons: 100}
    - {name: pb_along, lo: -8000, hi: 8000, neurons: 100}
    - {name: pb_perp, lo: 0, hi: 4000, neurons: 100}
    - {name: d_dot, lo: -1, hi: 1, neurons: 40}
layers:
  - {name: fc1, type: dense, size: 256, from: input}
  - {name: fc2, type: dense, size: 256, from: fc1}
  - {name: out, type: dense, size: 300, from: fc2}
output:
  layer: out
  coding:
    - {name: s_x_plus, lo: 0, hi: 5000, neurons: 50}
    - {name: s_x_minus, lo: 0, hi: 5000, neurons: 50}
    - {name: s_y_plus, lo: 0, hi: 5000, neurons: 50}
    - {name: s_y_minus, lo: 0, hi: 5000, neurons: 50}
    - {name: s_z_plus, lo: 0, hi: 5000, neurons: 50}
    - {name: s_z_minus, lo: 0, hi: 5000, neurons: 50}
