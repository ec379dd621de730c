# V1 (primary visual cortex), the paper's structure (SPEC §4): stitched binary frames as spikes,
# 8 x 1000 x 1000 (two 2000 x 2000 frames: the rig's full resolution 2448 x 2050, downscale 1,
# centred crop, bin 1; binarised as in v1_compact, regions/visual_cortex_snn.hpp V1Coding), conv
# (in, out, stride, pad, k) (8, 128, 5, 3, 11), (128, 128, 1, 2, 5), (128, 256, 1, 1, 3),
# (256, 256, 1, 1, 3), (256, 256, 1, 1, 3), each + 2x2 avg-pool, FC 2048, 2048, then the
# population outputs: 200 neurons a position, 60 an angle (the paper's), 20 a radius and 10 a
# validity (the paper gives no size for these), T = 50. The paper's first conv lists 1 input
# channel for the 8-channel input; 8 is used. Not trained here: see docs/snn.md ("V1") for its
# cost per frame and training throughput on this machine.
name: v1_paper
module: v1
preset: paper
T: 50
seed: 1
defaults: {k_r: 0.2, v_th: 0.5, surrogate: rectangular, surrogate_width: 1.0}
input:
  shape: [8, 1000, 1000]
layers:
  - {name: conv1, type: conv2d, from: input, channels: 128, kernel: 11, stride: 5, padding: 3}
  - {name: pool1, type: avgpool2d, from: conv1, kernel: 2}
  - {name: conv2, type: conv2d, from: pool1, channels: 128, kernel: 5, stride: 1, padding: 2}
  - {name: pool2, type: avgpool2d, from: conv2, kernel: 2}
  - {name: conv3, type: conv2d, from: pool2, channels: 256, kernel: 3, stride: 1, padding: 1}
  - {name: pool3, type: avgpool2d, from: conv3, kernel: 2}
  - {name: conv4, type: conv2d, from: pool3, channels: 256, kernel: 3, stride: 1, padding: 1}
  - {name: pool4, type: avgpool2d, from: conv4, kernel: 2}
  - {name: conv5, type: conv2d, from: pool4, channels: 256, kernel: 3, stride: 1, padding: 1}
  - {name: pool5, type: avgpool2d, from: conv5, kernel: 2}
  - {name: fc1, type: dense, size: 2048, from: pool5, init_gain: 3.0, bias_init: 0.2}
  - {name: fc2, type: dense, size: 2048, from: fc1, init_gain: 2.0, bias_init: 0.2}
  - {name: out, type: dense, size: 1960, from: fc2, init_gain: 2.0, bias_init: 0.2}
output:
  layer: out
  coding:
    - {name: u_a1, lo: 200, hi: 540, neurons: 200}
    - {name: v_a1, lo: 60, hi: 450, neurons: 200}
    - {name: u_a2, lo: 200, hi: 540, neurons: 200}
    - {name: v_a2, lo: 60, hi: 450, neurons: 200}
    - {name: u_b1, lo: 90, hi: 430, neurons: 200}
    - {name: v_b1, lo: 60, hi: 450, neurons: 200}
    - {name: u_b2, lo: 90, hi: 430, neurons: 200}
    - {name: v_b2, lo: 60, hi: 450, neurons: 200}
    - {name: alpha_a1, lo: 2.541592653589793, hi: 3.741592653589793, neurons: 60}
    - {name: alpha_a2, lo: 2.541592653589793, hi: 3.741592653589793, neurons: 60}
    - {name: alpha_b1, lo: -0.6, hi: 0.6, neurons: 60}
    - {name: alpha_b2, lo: -0.6, hi: 0.6, neurons: 60}
    - {name: radius_a1, lo: 15, hi: 35, neurons: 20}
    - {name: radius_a2, lo: 15, hi: 35, neurons: 20}
    - {name: radius_b1, lo: 15, hi: 35, neurons: 20}
    - {name: radius_b2, lo: 15, hi: 35, neurons: 20}
    - {name: valid_a1, lo: 0, hi: 1, neurons: 10}
    - {name: valid_a2, lo: 0, hi: 1, neurons: 10}
    - {name: valid_b1, lo: 0, hi: 1, neurons: 10}
    - {name: valid_b2, lo: 0, hi: 1, neurons: 10}
