# High-level visual cortex (VH): V1's state x_t -> [r, theta, phi] of the distance s_t (SPEC §4;
# docs/snn.md, "The high-level visual cortex"). Structure: a fixed calibrated stage in the coding
# (regions/high_visual_cortex_snn.hpp, VhCoding) applies eqs. 9-10 with the calibration the model
# records, so the network learns eq. 11 from the two cylinders' relative end-face centre p_s
# (p_x, p_y, p_z and its length p_r, um) and their axes d_a, d_b (unit vectors).
# Ranges from the data: on `neuroservo dataset --module vh --count 50000 --seed 301` |p_s| a
# component has its 99.9th percentile at 6221 um (max 6874), |p_s| at 8147 um, r at 4317 um (max 5670); larger values clamp.
# Outputs (SPEC §2 resolution rule, Delta = (hi - lo) / (N T)): r 1.375 um a spike, theta
# 0.0063 rad, phi 0.0031 rad. r is coded from 0, so contact (overlap) is a silent population.
name: vh_compact
module: vh
preset: compact
T: 20
seed: 1
defaults: {k_r: 0.2, v_th: 0.5, surrogate: rectangular, surrogate_width: 1.0}
input:
  size: 520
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
layers:
  - {name: fc1, type: dense, size: 256, from: input}
  - {name: fc2, type: dense, size: 256, from: fc1}
  - {name: out, type: dense, size: 300, from: fc2}
output:
  layer: out
  coding:
    - {name: r, lo: 0, hi: 5500, neurons: 200}
    - {name: theta, lo: -3.141592653589793, hi: 3.141592653589793, neurons: 50}
    - {name: phi, lo: 0, hi: 3.141592653589793, neurons: 50}
