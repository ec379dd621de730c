# High-level visual cortex (VH), the paper's sizes (SPEC §4): V1's output -> 5 FC x 2500 -> 650
# outputs (400 for r, 250 for theta and phi). Input: the paper's, V1's 12 image features x (px, rad)
# without the calibrated stage, 60 neurons each (720, as the paper's V1 output), so the network
# carries eqs. 9-11 (camera geometry included). Ranges: features of
# `neuroservo dataset --module vh` at downscale 4 (612 x 513 px frames). Not trained here
# (docs/snn.md: its training throughput and the extrapolated time).
name: vh_paper
module: vh
preset: paper
T: 50
seed: 1
defaults: {k_r: 0.2, v_th: 0.5, surrogate: rectangular, surrogate_width: 1.0}
input:
  size: 720
  coding:
    - {name: u_a1, lo: 0, hi: 612, neurons: 60}
    - {name: v_a1, lo: 0, hi: 513, neurons: 60}
    - {name: u_a2, lo: 0, hi: 612, neurons: 60}
    - {name: v_a2, lo: 0, hi: 513, neurons: 60}
    - {name: u_b1, lo: 0, hi: 612, neurons: 60}
    - {name: v_b1, lo: 0, hi: 513, neurons: 60}
    - {name: u_b2, lo: 0, hi: 612, neurons: 60}
    - {name: v_b2, lo: 0, hi: 513, neurons: 60}
    - {name: alpha_a1, lo: -3.141592653589793, hi: 3.141592653589793, neurons: 60}
    - {name: alpha_a2, lo: -3.141592653589793, hi: 3.141592653589793, neurons: 60}
    - {name: alpha_b1, lo: -3.141592653589793, hi: 3.141592653589793, neurons: 60}
    - {name: alpha_b2, lo: -3.141592653589793, hi: 3.141592653589793, neurons: 60}
layers:
  - {name: fc1, type: dense, size: 2500, from: input}
  - {name: fc2, type: dense, size: 2500, from: fc1}
  - {name: fc3, type: dense, size: 2500, from: fc2}
  - {name: fc4, type: dense, size: 2500, from: fc3}
  - {name: fc5, type: dense, size: 2500, from: fc4}
  - {name: out, type: dense, size: 650, from: fc5}
output:
  layer: out
  coding:
    - {name: r, lo: 0, hi: 10000, neurons: 400}
    - {name: theta, lo: -3.141592653589793, hi: 3.141592653589793, neurons: 125}
    - {name: phi, lo: 0, hi: 3.141592653589793, neurons: 125}
