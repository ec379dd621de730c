# Cerebellum: MF -> GC -> PC -> DCN (DCN excitatory from MF, inhibitory from PC), gated off when r > s_T = 400 um.
# Generated sizes follow SPEC §4 (paper preset); see docs/snn.md for the format.
name: cerebellum_paper
module: cerebellum
preset: paper
T: 50
seed: 1
defaults: {k_r: 0.2, v_th: 0.5, surrogate: rectangular, surrogate_width: 1.0}
input:
  size: 910
  coding:
    - {name: s_r, lo: 0, hi: 1000, neurons: 400}
    - {name: s_theta, lo: -3.141592653589793, hi: 3.141592653589793, neurons: 125}
    - {name: s_phi, lo: 0, hi: 3.141592653589793, neurons: 125}
    - {name: s_T, lo: 0, hi: 1000, neurons: 20}
    - {name: s_prev_x, lo: -1000, hi: 1000, neurons: 80}
    - {name: s_prev_y, lo: -1000, hi: 1000, neurons: 80}
    - {name: s_prev_z, lo: -1000, hi: 1000, neurons: 80}
layers:
  # Comparison neuron: no leak, fires while the r population spikes faster than it does at
  # r = s_T = 400 um (160 spikes a step: r/2.5 um), and then silences the whole block. r is coded
  # on [0, 1000] um (beyond clamps, so the gate stays on), so the gate goes from off to on within
  # 2.5 um below s_T (one spike a step).
  - {name: gate, type: gate, size: 1, k_r: 0.0, bias: false, from: [{layer: input, slice: [0, 400], constant: 0.003125, trainable: false}], inhibits: [mf, gc, pc, dcn], strength: 10.0}
  - {name: mf, type: dense, size: 100, from: input}
  - {name: gc, type: dense, size: 1500, from: mf}
  - {name: pc, type: dense, size: 540, from: gc}
  - name: dcn
    type: dense
    size: 540
    from:
      - {layer: mf, sign: excitatory, init_gain: 1.5}
      - {layer: pc, sign: inhibitory, init_gain: 0.3}
output:
  # Push-pull: each axis of tau~ and of s~_t is the difference of a positive and a negative
  # population (value = plus - minus), so a block silenced by the gate decodes to zero. s~_t is
  # the block's own memory, fed back as s_prev at the next step while it stays active (SPEC §4).
  layer: dcn
  coding:
    - {name: tau_x_plus, lo: 0, hi: 2500, neurons: 50}
    - {name: tau_x_minus, lo: 0, hi: 2500, neurons: 50}
    - {name: tau_y_plus, lo: 0, hi: 2500, neurons: 50}
    - {name: tau_y_minus, lo: 0, hi: 2500, neurons: 50}
    - {name: tau_z_plus, lo: 0, hi: 2500, neurons: 50}
    - {name: tau_z_minus, lo: 0, hi: 2500, neurons: 50}
    - {name: s_tilde_x_plus, lo: 0, hi: 1000, neurons: 40}
    - {name: s_tilde_x_minus, lo: 0, hi: 1000, neurons: 40}
    - {name: s_tilde_y_plus, lo: 0, hi: 1000, neurons: 40}
    - {name: s_tilde_y_minus, lo: 0, hi: 1000, neurons: 40}
    - {name: s_tilde_z_plus, lo: 0, hi: 1000, neurons: 40}
    - {name: s_tilde_z_minus, lo: 0, hi: 1000, neurons: 40}
