# V1's foveal stage, compact (regions/visual_cortex_fovea.hpp): one view's end face through a
# 96 x 96 px crop of the frame at bin 1 (the rig's downscale-4 frames: 384 full-resolution px
# across, about twice an object's diameter of 2R ≈ 50 px), centred on the global stage's estimate
# and mirrored for object a, binarised by V1's rule (threshold 0.5 of the local background, the
# brightest pixel of the 3 x 3 blocks of 32 px around it) → one channel of spikes (a 1 fires at
# every step). One network for all four views.
# Layers: conv 8 (5x5, stride 2) + 2x2 avg-pool → conv 16 (3x3) + 2x2 avg-pool → FC 128 →
# population outputs. T = 4: the input is constant, T buys output resolution (96 neurons x 4
# steps over 80 px: 0.21 px a spike) at a cost linear in T.
# Outputs: the end face's offset from the crop's centre du, dv [px of the frame; training crops
# are centred on the truth plus an offset of N(0, 10 px) per axis clipped to ±30, so ±40 holds
# them] and the axis angle in the mirrored crop [rad; both objects' lie within ±0.48 there].
name: v1_fovea_compact
module: v1_fovea
preset: compact
T: 4
seed: 1
defaults: {k_r: 0.2, v_th: 0.5, surrogate: rectangular, surrogate_width: 1.0}
input:
  shape: [1, 96, 96]
layers:
  - {name: conv1, type: conv2d, from: input, channels: 8, kernel: 5, stride: 2, padding: 2}
  - {name: pool1, type: avgpool2d, from: conv1, kernel: 2}
  - {name: conv2, type: conv2d, from: pool1, channels: 16, kernel: 3, stride: 1, padding: 1}
  - {name: pool2, type: avgpool2d, from: conv2, kernel: 2}
  # As v1_compact: larger initial weights and a bias inside the surrogate's window, or the sparse
  # pooled spikes leave FC and output silent where the surrogate is zero.
  - {name: fc1, type: dense, size: 128, from: pool2, init_gain: 3.0, bias_init: 0.2}
  - {name: out, type: dense, size: 240, from: fc1, init_gain: 2.0, bias_init: 0.2}
output:
  layer: out
  coding:
    - {name: du, lo: -40, hi: 40, neurons: 96}
    - {name: dv, lo: -40, hi: 40, neurons: 96}
    - {name: alpha, lo: -0.7, hi: 0.7, neurons: 48}
