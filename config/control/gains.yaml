# Teacher-controller gains (SPEC section 3), produced by neuroservo::control::tune_gains
# command: neuroservo_control_tune --seed 1 --out config/control/gains.yaml
# seed: 1
# episodes: 256 random intrusions x 60 steps of 0.05 s, gamma_c = 0.01 s^2, axis time constant 0.05 s (rotation 0.05 s), tau_max = 2000
# repulsion (eqs. 13-15): Nelder-Mead on log-gains, mean sum_t L_c per episode (eq. 7) 249403 -> 132556 (402 evaluations)
# baseline (ref. [6]): same episodes, 326428 -> 132992 (90 evaluations)
# attraction (eq. 16), Ziegler-Nichols PI on the axis model: translation K_u = 3.78442, T_u = 0.149045 s; rotation K_u = 3.78442, T_u = 0.149045 s
# predictive (eq. 17): K_ar = 40 I, from tools/tune/predictive_gain.py --seed 1001 --episodes 100 (closed loop, exact features,
#   pfc_plan saturation 'priority'): the smallest of k in {1.3, 2.5, 5, 10, 20, 40, 80, 160} with 0 collisions, goal reach >= the
#   baseline's and mean deepest intrusion <= 0.25 of the baseline's (k 40: 42.3 vs 186.1 um; k 1.3, the former K_rs / q: 133.6 um)
#   (neuroservo_control_tune writes K_ar = K_rs / q again: rerun tools/tune/predictive_gain.py after it)
# check, repulsion, 1000 fresh intrusions (seed 2): mean sum_t L_c 144287, steps to r >= s_T - 0.5 um mean 6.631 max 8, final r [400.008, 405.866] um
# check, baseline, 1000 fresh intrusions (seed 2): mean sum_t L_c 144715, steps to r >= s_T - 0.5 um mean 10.606 max 13, final r [400, 404.581] um
dt: 0.05  # control period [s]
s_T: 400  # region thickness [um]
tau_max: 2000  # drive norm bound
repulsion:
  K_rs:
    - [3.948894997, 0, 0]
    - [0, 3.931022673, 0]
    - [0, 0, 3.887635201]
  K_rd:
    - [0.09017250825, 0, 0]
    - [0, 0.09199240759, 0]
    - [0, 0, 0.09114619589]
  epsilon: 800
attraction:
  K_ap: [34.05975807, 34.05975807, 34.05975807, 34.05975807]
  K_ai: [13.71119236, 13.71119236, 13.71119236, 13.71119236]
predictive:
  K_ar:
    - [40, 0, 0]
    - [0, 40, 0]
    - [0, 0, 40]
  sigma0: 13.6
baseline:
  k_s: 4.961301714
  k_d: 0.1969473113
