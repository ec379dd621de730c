# Teacher-controller gains (SPEC section 3). Each tuned part is written by one stage of
# `neuroservo tune` (repulsion, baseline, attraction, predictive), which rewrites only the keys it
# owns and its own '# <stage>:' lines below, so no stage undoes another; the first of a stage's
# lines is the command that made its part (common/control/README.md). The other keys are set by
# hand; the stages read dt and repulsion.epsilon from here. s_T and tau_max are not set here:
# they are the task's (the rig config's `task:`, published on task/goal); the provenance lines
# record the values a stage was tuned with.
# repulsion: neuroservo tune repulsion --seed 1 --episodes 256 --evaluations 400 --s-T 400 --tau-max 2000
# repulsion: episodes: 256 random intrusions (seed 1) x 60 steps of 0.05 s, gamma_c = 0.01 s^2, axis time constant 0.05 s, s_T = 400 um, tau_max = 2000, epsilon = 800 um
# repulsion: K_rs, K_rd (eqs. 13-15): Nelder-Mead on log-gains, mean sum_t L_c per episode (eq. 7) 249403 -> 132556 (402 evaluations)
# repulsion: check, 1000 fresh intrusions (seed 2): mean sum_t L_c 144287, steps to r >= s_T - 0.5 um mean 6.631 max 8, final r [400.008, 405.866] um
# baseline: neuroservo tune baseline --seed 1 --episodes 256 --evaluations 400 --s-T 400 --tau-max 2000
# baseline: episodes: 256 random intrusions (seed 1) x 60 steps of 0.05 s, gamma_c = 0.01 s^2, axis time constant 0.05 s, s_T = 400 um, tau_max = 2000, epsilon = 800 um
# baseline: k_s, k_d (ref. [6]): Nelder-Mead on log-gains, mean sum_t L_c per episode (eq. 7) 326428 -> 132992 (90 evaluations)
# baseline: check, 1000 fresh intrusions (seed 2): mean sum_t L_c 144715, steps to r >= s_T - 0.5 um mean 10.606 max 13, final r [400, 404.581] um
# attraction: neuroservo tune attraction
# attraction: K_ap, K_ai (eq. 16): Ziegler-Nichols PI on the axis model at dt = 0.05 s: translation (time constant 0.05 s) K_u = 3.78442, T_u = 0.149045 s; rotation (time constant 0.05 s) K_u = 3.78442, T_u = 0.149045 s
# predictive: neuroservo tune predictive --seed 1001 --episodes 100 --k 1.3,2.5,5,10,20,40,80,160 --target-ratio 0.25 --blind-policy suspend --stall-steps 0 --boundary-attraction full
# predictive: episodes: 100 closed-loop scenarios (seed 1001), exact features, neuroservo eval's deployment files; pfc_plan saturation priority, blind_policy suspend, stall_steps 0, boundary_attraction full
# predictive: K_ar = k I (eq. 17), the smallest k with 0 collisions, goal reach >= the baseline's and a ratio of mean deepest intrusions (over the episodes where either intrudes) <= 0.25: k = 40
# predictive:   k 1.3: ratio 0.683 (150.4 vs 220.2 um over 88 episodes), collisions 0, goals 100/100 (baseline 100), mean steps to goal 93.0 (baseline 84.2)
# predictive:   k 2.5: ratio 0.677 (149.1 vs 220.2 um over 88 episodes), collisions 0, goals 100/100 (baseline 100), mean steps to goal 95.3 (baseline 84.2)
# predictive:   k 5: ratio 0.578 (127.4 vs 220.2 um over 88 episodes), collisions 0, goals 100/100 (baseline 100), mean steps to goal 99.7 (baseline 84.2)
# predictive:   k 10: ratio 0.459 (101.1 vs 220.2 um over 88 episodes), collisions 0, goals 100/100 (baseline 100), mean steps to goal 105.9 (baseline 84.2)
# predictive:   k 20: ratio 0.330 (72.7 vs 220.2 um over 88 episodes), collisions 0, goals 100/100 (baseline 100), mean steps to goal 110.6 (baseline 84.2)
# predictive:   k 40: ratio 0.247 (54.3 vs 220.2 um over 88 episodes), collisions 0, goals 100/100 (baseline 100), mean steps to goal 114.3 (baseline 84.2)
# predictive:   k 80: ratio 0.199 (43.9 vs 220.2 um over 88 episodes), collisions 0, goals 100/100 (baseline 100), mean steps to goal 115.9 (baseline 84.2)
# predictive:   k 160: ratio 0.170 (37.4 vs 220.2 um over 88 episodes), collisions 0, goals 100/100 (baseline 100), mean steps to goal 118.5 (baseline 84.2)
dt: 0.05  # control period [s]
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
