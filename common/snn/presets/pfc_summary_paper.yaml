# PFC prediction summary: the n members' predictions -> 3 x 500 -> the means s^_{t+1..t+q}
# and sigma_{t+1..t+q} (SPEC section 4; docs/snn.md, "The prediction summary"). Coding
# (regions/summary_snn.hpp, PfcSummaryCoding), relative to c_j, the plain mean of the members
# present (the rule adds it back):
#   inputs  per member slot i: present_m<i> (fires every step while member i contributes) and
#           m<i>_p<j>_<a> = member i's s_{t+j} - c_j as push-pull pairs on [0, 20 j] um (silent
#           when the member is absent); the mean's motion c_j - c_{j-1} (j = 2, 3) as pairs on
#           [0, 100] um (the rig's |s_{t+1} - s_t| has its 99.9th percentile at 105 um);
#   outputs s^_j - c_j as push-pull pairs on [0, 40 j] um, then sigma_j on [0, 60 j] um, trained
#           to 1.177 |s_{t+j} - c_j| (the 68 % radius of a 3-D Gaussian error of that mean norm).
# Paper: n = 5 member slots, 3 x 500 (SPEC section 4), T = 50; not trained here.

name: pfc_summary_paper
module: pfc_summary
preset: paper
T: 50
seed: 1
defaults: {k_r: 0.2, v_th: 0.5, surrogate: rectangular, surrogate_width: 1.0}
input:
  size: 922
  coding:
    - {name: present_m0, lo: 0, hi: 1, neurons: 2}
    - {name: m0_p1_x_plus, lo: 0, hi: 20, neurons: 8}
    - {name: m0_p1_x_minus, lo: 0, hi: 20, neurons: 8}
    - {name: m0_p1_y_plus, lo: 0, hi: 20, neurons: 8}
    - {name: m0_p1_y_minus, lo: 0, hi: 20, neurons: 8}
    - {name: m0_p1_z_plus, lo: 0, hi: 20, neurons: 8}
    - {name: m0_p1_z_minus, lo: 0, hi: 20, neurons: 8}
    - {name: m0_p2_x_plus, lo: 0, hi: 40, neurons: 8}
    - {name: m0_p2_x_minus, lo: 0, hi: 40, neurons: 8}
    - {name: m0_p2_y_plus, lo: 0, hi: 40, neurons: 8}
    - {name: m0_p2_y_minus, lo: 0, hi: 40, neurons: 8}
    - {name: m0_p2_z_plus, lo: 0, hi: 40, neurons: 8}
    - {name: m0_p2_z_minus, lo: 0, hi: 40, neurons: 8}
    - {name: m0_p3_x_plus, lo: 0, hi: 60, neurons: 8}
    - {name: m0_p3_x_minus, lo: 0, hi: 60, neurons: 8}
    - {name: m0_p3_y_plus, lo: 0, hi: 60, neurons: 8}
    - {name: m0_p3_y_minus, lo: 0, hi: 60, neurons: 8}
    - {name: m0_p3_z_plus, lo: 0, hi: 60, neurons: 8}
    - {name: m0_p3_z_minus, lo: 0, hi: 60, neurons: 8}
    - {name: present_m1, lo: 0, hi: 1, neurons: 2}
    - {name: m1_p1_x_plus, lo: 0, hi: 20, neurons: 8}
    - {name: m1_p1_x_minus, lo: 0, hi: 20, neurons: 8}
    - {name: m1_p1_y_plus, lo: 0, hi: 20, neurons: 8}
    - {name: m1_p1_y_minus, lo: 0, hi: 20, neurons: 8}
    - {name: m1_p1_z_plus, lo: 0, hi: 20, neurons: 8}
    - {name: m1_p1_z_minus, lo: 0, hi: 20, neurons: 8}
    - {name: m1_p2_x_plus, lo: 0, hi: 40, neurons: 8}
    - {name: m1_p2_x_minus, lo: 0, hi: 40, neurons: 8}
    - {name: m1_p2_y_plus, lo: 0, hi: 40, neurons: 8}
    - {name: m1_p2_y_minus, lo: 0, hi: 40, neurons: 8}
    - {name: m1_p2_z_plus, lo: 0, hi: 40, neurons: 8}
    - {name: m1_p2_z_minus, lo: 0, hi: 40, neurons: 8}
    - {name: m1_p3_x_plus, lo: 0, hi: 60, neurons: 8}
    - {name: m1_p3_x_minus, lo: 0, hi: 60, neurons: 8}
    - {name: m1_p3_y_plus, lo: 0, hi: 60, neurons: 8}
    - {name: m1_p3_y_minus, lo: 0, hi: 60, neurons: 8}
    - {name: m1_p3_z_plus, lo: 0, hi: 60, neurons: 8}
    - {name: m1_p3_z_minus, lo: 0, hi: 60, neurons: 8}
    - {name: present_m2, lo: 0, hi: 1, neurons: 2}
    - {name: m2_p1_x_plus, lo: 0, hi: 20, neurons: 8}
    - {name: m2_p1_x_minus, lo: 0, hi: 20, neurons: 8}
    - {name: m2_p1_y_plus, lo: 0, hi: 20, neurons: 8}
    - {name: m2_p1_y_minus, lo: 0, hi: 20, neurons: 8}
    - {name: m2_p1_z_plus, lo: 0, hi: 20, neurons: 8}
    - {name: m2_p1_z_minus, lo: 0, hi: 20, neurons: 8}
    - {name: m2_p2_x_plus, lo: 0, hi: 40, neurons: 8}
    - {name: m2_p2_x_minus, lo: 0, hi: 40, neurons: 8}
    - {name: m2_p2_y_plus, lo: 0, hi: 40, neurons: 8}
    - {name: m2_p2_y_minus, lo: 0, hi: 40, neurons: 8}
    - {name: m2_p2_z_plus, lo: 0, hi: 40, neurons: 8}
    - {name: m2_p2_z_minus, lo: 0, hi: 40, neurons: 8}
    - {name: m2_p3_x_plus, lo: 0, hi: 60, neurons: 8}
    - {name: m2_p3_x_minus, lo: 0, hi: 60, neurons: 8}
    - {name: m2_p3_y_plus, lo: 0, hi: 60, neurons: 8}
    - {name: m2_p3_y_minus, lo: 0, hi: 60, neurons: 8}
    - {name: m2_p3_z_plus, lo: 0, hi: 60, neurons: 8}
    - {name: m2_p3_z_minus, lo: 0, hi: 60, neurons: 8}
    - {name: present_m3, lo: 0, hi: 1, neurons: 2}
    - {name: m3_p1_x_plus, lo: 0, hi: 20, neurons: 8}
    - {name: m3_p1_x_minus, lo: 0, hi: 20, neurons: 8}
    - {name: m3_p1_y_plus, lo: 0, hi: 20, neurons: 8}
    - {name: m3_p1_y_minus, lo: 0, hi: 20, neurons: 8}
    - {name: m3_p1_z_plus, lo: 0, hi: 20, neurons: 8}
    - {name: m3_p1_z_minus, lo: 0, hi: 20, neurons: 8}
    - {name: m3_p2_x_plus, lo: 0, hi: 40, neurons: 8}
    - {name: m3_p2_x_minus, lo: 0, hi: 40, neurons: 8}
    - {name: m3_p2_y_plus, lo: 0, hi: 40, neurons: 8}
    - {name: m3_p2_y_minus, lo: 0, hi: 40, neurons: 8}
    - {name: m3_p2_z_plus, lo: 0, hi: 40, neurons: 8}
    - {name: m3_p2_z_minus, lo: 0, hi: 40, neurons: 8}
    - {name: m3_p3_x_plus, lo: 0, hi: 60, neurons: 8}
    - {name: m3_p3_x_minus, lo: 0, hi: 60, neurons: 8}
    - {name: m3_p3_y_plus, lo: 0, hi: 60, neurons: 8}
    - {name: m3_p3_y_minus, lo: 0, hi: 60, neurons: 8}
    - {name: m3_p3_z_plus, lo: 0, hi: 60, neurons: 8}
    - {name: m3_p3_z_minus, lo: 0, hi: 60, neurons: 8}
    - {name: present_m4, lo: 0, hi: 1, neurons: 2}
    - {name: m4_p1_x_plus, lo: 0, hi: 20, neurons: 8}
    - {name: m4_p1_x_minus, lo: 0, hi: 20, neurons: 8}
    - {name: m4_p1_y_plus, lo: 0, hi: 20, neurons: 8}
    - {name: m4_p1_y_minus, lo: 0, hi: 20, neurons: 8}
    - {name: m4_p1_z_plus, lo: 0, hi: 20, neurons: 8}
    - {name: m4_p1_z_minus, lo: 0, hi: 20, neurons: 8}
    - {name: m4_p2_x_plus, lo: 0, hi: 40, neurons: 8}
    - {name: m4_p2_x_minus, lo: 0, hi: 40, neurons: 8}
    - {name: m4_p2_y_plus, lo: 0, hi: 40, neurons: 8}
    - {name: m4_p2_y_minus, lo: 0, hi: 40, neurons: 8}
    - {name: m4_p2_z_plus, lo: 0, hi: 40, neurons: 8}
    - {name: m4_p2_z_minus, lo: 0, hi: 40, neurons: 8}
    - {name: m4_p3_x_plus, lo: 0, hi: 60, neurons: 8}
    - {name: m4_p3_x_minus, lo: 0, hi: 60, neurons: 8}
    - {name: m4_p3_y_plus, lo: 0, hi: 60, neurons: 8}
    - {name: m4_p3_y_minus, lo: 0, hi: 60, neurons: 8}
    - {name: m4_p3_z_plus, lo: 0, hi: 60, neurons: 8}
    - {name: m4_p3_z_minus, lo: 0, hi: 60, neurons: 8}
    - {name: c2_x_plus, lo: 0, hi: 100, neurons: 16}
    - {name: c2_x_minus, lo: 0, hi: 100, neurons: 16}
    - {name: c2_y_plus, lo: 0, hi: 100, neurons: 16}
    - {name: c2_y_minus, lo: 0, hi: 100, neurons: 16}
    - {name: c2_z_plus, lo: 0, hi: 100, neurons: 16}
    - {name: c2_z_minus, lo: 0, hi: 100, neurons: 16}
    - {name: c3_x_plus, lo: 0, hi: 100, neurons: 16}
    - {name: c3_x_minus, lo: 0, hi: 100, neurons: 16}
    - {name: c3_y_plus, lo: 0, hi: 100, neurons: 16}
    - {name: c3_y_minus, lo: 0, hi: 100, neurons: 16}
    - {name: c3_z_plus, lo: 0, hi: 100, neurons: 16}
    - {name: c3_z_minus, lo: 0, hi: 100, neurons: 16}
layers:
  - {name: fc1, type: dense, size: 500, from: input}
  - {name: fc2, type: dense, size: 500, from: fc1}
  - {name: fc3, type: dense, size: 500, from: fc2}
  - {name: out, type: dense, size: 384, from: fc3}
output:
  layer: out
  coding:
    - {name: p1_x_plus, lo: 0, hi: 40, neurons: 16}
    - {name: p1_x_minus, lo: 0, hi: 40, neurons: 16}
    - {name: p1_y_plus, lo: 0, hi: 40, neurons: 16}
    - {name: p1_y_minus, lo: 0, hi: 40, neurons: 16}
    - {name: p1_z_plus, lo: 0, hi: 40, neurons: 16}
    - {name: p1_z_minus, lo: 0, hi: 40, neurons: 16}
    - {name: p2_x_plus, lo: 0, hi: 80, neurons: 16}
    - {name: p2_x_minus, lo: 0, hi: 80, neurons: 16}
    - {name: p2_y_plus, lo: 0, hi: 80, neurons: 16}
    - {name: p2_y_minus, lo: 0, hi: 80, neurons: 16}
    - {name: p2_z_plus, lo: 0, hi: 80, neurons: 16}
    - {name: p2_z_minus, lo: 0, hi: 80, neurons: 16}
    - {name: p3_x_plus, lo: 0, hi: 120, neurons: 16}
    - {name: p3_x_minus, lo: 0, hi: 120, neurons: 16}
    - {name: p3_y_plus, lo: 0, hi: 120, neurons: 16}
    - {name: p3_y_minus, lo: 0, hi: 120, neurons: 16}
    - {name: p3_z_plus, lo: 0, hi: 120, neurons: 16}
    - {name: p3_z_minus, lo: 0, hi: 120, neurons: 16}
    - {name: sigma1, lo: 0, hi: 60, neurons: 32}
    - {name: sigma2, lo: 0, hi: 120, neurons: 32}
    - {name: sigma3, lo: 0, hi: 180, neurons: 32}
