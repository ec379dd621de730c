# V1 (primary visual cortex), compact: both cameras' frames → binarised (regions/visual_cortex_snn.hpp,
# V1Coding: each frame binned 4 x 4, a binned pixel is 1 where its mean is below half the local
# background, the brightest binned pixel of the 3 x 3 blocks of 8 x 8 around it), stitched side by
# side and cut by the 2x4 window into 8 channels (snn::image_to_spikes): a pixel that is 1 fires at
# every step. On the rig's 612 x 513 frames (downscale 4) the input is 8 x 64 x 76 (the centred
# 608 x 512 px of each frame). Whole frame, every step (no ROI around the last estimate: a step's
# answer depends on its own frames only).
# Layers: conv 16 (5x5, stride 2) + 2x2 avg-pool → conv 32 (3x3) + 2x2 avg-pool → FC 256 →
# population outputs (833 k parameters, 3.3 MB). T = 6: the input is constant over the window, so T
# only buys output resolution (96 neurons x 6 steps: 0.68 px a spike over a 390 px range) and
# the training time scales with it. Chosen against the probes in docs/snn.md ("V1").
# Outputs: end-face centres (u, v) per object and camera [px of the frames], the axis angles α
# [rad; a's near ±π, coded on a range centred on π, unwrapped to it], radii R·k [px] and a validity
# per view (1 = the truth's `valid`; published valid = decoded ≥ 0.5). Ranges from the 99.9 %
# extent of `neuroservo dataset --module v1 --count 4000 --seed 911` with a margin (u 215..518 px
# for a, 110..401 for b, v 69..436, α_a π ± 0.47, α_b ± 0.48, R·k 24.98 px; valid was 1 for every
# view: the sampler keeps both end faces in both images).
name: v1_compact
module: v1
preset: compact
T: 6
seed: 1
defaults: {k_r: 0.2, v_th: 0.5, surrogate: rectangular, surrogate_width: 1.0}
input:
  shape: [8, 64, 76]
layers:
  - {name: conv1, type: conv2d, from: input, channels: 16, kernel: 5, stride: 2, padding: 2}
  - {name: pool1, type: avgpool2d, from: conv1, kernel: 2}
  - {name: conv2, type: conv2d, from: pool1, channels: 32, kernel: 3, stride: 1, padding: 1}
  - {name: pool2, type: avgpool2d, from: conv2, kernel: 2}
  # Larger initial weights and a bias inside the surrogate's window: the pooled conv spikes are
  # sparse (about 10 % of binned pixels are object), and with the default init FC and output
  # stayed silent at U = 0, where the rectangular surrogate is zero, so nothing learnt.
  - {name: fc1, type: dense, size: 256, from: pool2, init_gain: 3.0, bias_init: 0.2}
  - {name: out, type: dense, size: 896, from: fc1, init_gain: 2.0, bias_init: 0.2}
output:
  layer: out
  coding:
    - {name: u_a1, lo: 200, hi: 540, neurons: 96}
    - {name: v_a1, lo: 60, hi: 450, neurons: 96}
    - {name: u_a2, lo: 200, hi: 540, neurons: 96}
    - {name: v_a2, lo: 60, hi: 450, neurons: 96}
    - {name: u_b1, lo: 90, hi: 430, neurons: 96}
    - {name: v_b1, lo: 60, hi: 450, neurons: 96}
    - {name: u_b2, lo: 90, hi: 430, neurons: 96}
    - {name: v_b2, lo: 60, hi: 450, neurons: 96}
    - {name: alpha_a1, lo: 2.541592653589793, hi: 3.741592653589793, neurons: 24}
    - {name: alpha_a2, lo: 2.541592653589793, hi: 3.741592653589793, neurons: 24}
    - {name: alpha_b1, lo: -0.6, hi: 0.6, neurons: 24}
    - {name: alpha_b2, lo: -0.6, hi: 0.6, neurons: 24}
    - {name: radius_a1, lo: 15, hi: 35, neurons: 4}
    - {name: radius_a2, lo: 15, hi: 35, neurons: 4}
    - {name: radius_b1, lo: 15, hi: 35, neurons: 4}
    - {name: radius_b2, lo: 15, hi: 35, neurons: 4}
    - {name: valid_a1, lo: 0, hi: 1, neurons: 4}
    - {name: valid_a2, lo: 0, hi: 1, neurons: 4}
    - {name: valid_b1, lo: 0, hi: 1, neurons: 4}
    - {name: valid_b2, lo: 0, hi: 1, neurons: 4}
