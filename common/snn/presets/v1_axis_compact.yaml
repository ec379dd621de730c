# V1's axis stage, compact (regions/visual_cortex_fovea.hpp, V1AxisCoding): a 64 x 64 px crop of
# the frame at bin 1 (the rig's downscale-4 frames: 256 full-resolution px across, about 1.3
# times an object's diameter of 2R ≈ 50 px, so both edges of the body are in it), centred on a
# point of the estimated axis 1.6-8 radii (40-200 px) behind the end face, mirrored for object a, binarised by
# V1's rule → one channel of spikes (a 1 fires at every step). One network for all four views
# and both points.
# Layers: conv 8 (5x5, stride 2) + 2x2 avg-pool → conv 16 (3x3) + 2x2 avg-pool → FC 128 →
# population output. T = 4 as the foveal stages: 64 neurons x 4 steps over 40 px, 0.16 px a
# spike; two points ≈ 100 px apart resolve α to ≈ 2 mrad a spike.
# Output: the axis's vertical offset from the crop's centre at its middle column [px of the
# frame; training crops are N(0, 5 px) off the axis clipped to ±15, and the axis is within
# 0.5 rad of horizontal, so its offset at the middle column is within ±17; ±20 holds it].
name: v1_axis_compact
module: v1_axis
preset: compact
T: 4
seed: 1
defaults: {k_r: 0.2, v_th: 0.5, surrogate: rectangular, surrogate_width: 1.0}
input:
  shape: [1, 64, 64]
layers:
  - {name: conv1, type: conv2d, from: input, channels: 8, kernel: 5, stride: 2, padding: 2}
  - {name: pool1, type: avgpool2d, from: conv1, kernel: 2}
  - {name: conv2, type: conv2d, from: pool1, channels: 16, kernel: 3, stride: 1, padding: 1}
  - {name: pool2, type: avgpool2d, from: conv2, kernel: 2}
  # As the foveal stages: larger initial weights and a bias inside the surrogate's window, or the
  # sparse pooled spikes leave FC and output silent where the surrogate is zero.
  - {name: fc1, type: dense, size: 128, from: pool2, init_gain: 3.0, bias_init: 0.2}
  - {name: out, type: dense, size: 64, from: fc1, init_gain: 2.0, bias_init: 0.2}
output:
  layer: out
  coding:
    - {name: dv, lo: -20, hi: 20, neurons: 64}
