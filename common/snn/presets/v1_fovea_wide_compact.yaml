# V1's wide foveal stage, compact (regions/visual_cortex_fovea.hpp): as v1_fovea_compact, but
# trained with `--fovea-bin 2` (scripts/train-models v1_fovea): a 192 x 192 px crop of the frame
# binned 2 x 2 into the same 96 x 96 input (a binned pixel is 1 where at least half of its 4 px
# are), centred on the global stage's estimate. It runs once per view between the global stage
# and the fine one: the global stage's u error exceeded the fine stage's reach (±29 px) in 6.5 %
# of the views (docs/snn.md), the wide stage reaches ±60 px (training crops: the truth plus
# N(0, 20 px) per axis clipped to ±60) and leaves the fine stage a few px to correct.
# Outputs: du, dv [px of the frame, ±80] and the axis angle in the mirrored crop [rad].
name: v1_fovea_wide_compact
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
    - {name: du, lo: -80, hi: 80, neurons: 96}
    - {name: dv, lo: -80, hi: 80, neurons: 96}
    - {name: alpha, lo: -0.7, hi: 0.7, neurons: 48}
