# Cerebellum: MF -> GC -> PC -> DCN (DCN excitatory from MF, inhibitory from PC), gated off when r > s_T = 400 um.
# Generated sizes follow SPEC §4 (compact preset); see docs/snn.md for the format.
name: cerebellum_compact
module: cerebellum
preset: compact
T: 50
seed: 1
defaults: {k_r: 0.2, v_th: 0.5, surrogate: rectangular, surrogate_width: 1.0}
input:
  size: 150
  coding:
    - {name: s_r, lo: 0, hi: 2000, neurons: 40}
    - {name: s_theta, lo: -3.141592653589793, hi: 3.141592653589793, neurons: 20}
    - {name: s_phi, lo: 0, hi: 3.141592653589793, neurons: 20}
    - {name: s_T, lo: 0, hi: 1000, neurons: 10}
    - {name: s_prev_x, lo: -1000, hi: 1000, neurons: 20}
    - {name: s_prev_y, lo: -1000, hi: 1000, neurons: 20}
    - {name: s_prev_z, lo: -1000, hi: 1000, neurons: 20}
layers:
  # Comparison neuron: no leak, fires while the r population spikes faster than it does at
  # r = s_T = 400 um (8 spikes a step), and then silences the whole block.
  - {name: gate, type: gate, size: 1, k_r: 0.0, bias: false, from: [{layer: input, slice: [0, 40], constant: 0.0625, trainable: false}], inhibits: [mf, gc, pc, dcn], strength: 10.0}
  - {name: mf, type: dense, size: 64, from: input}
  - {name: gc, type: dense, size: 256, from: mf}
  - {name: pc, type: dense, size: 96, from: gc}
  - name: dcn
    type: dense
    size: 96
    from:
      - {layer: mf, sign: excitatory, init_gain: 1.0}
      - {layer: pc, sign: inhibitory, init_gain: 0.6}
output:
  layer: dcn
  coding:
    - {name: tau_x, lo: -100, hi: 100, neurons: 16}
    - {name: tau_y, lo: -100, hi: 100, neurons: 16}
    - {name: tau_z, lo: -100, hi: 100, neurons: 16}
    - {name: s_tilde_x, lo: -1000, hi: 1000, neurons: 16}
    - {name: s_tilde_y, lo: -1000, hi: 1000, neurons: 16}
    - {name: s_tilde_z, lo: -1000, hi: 1000, neurons: 16}
