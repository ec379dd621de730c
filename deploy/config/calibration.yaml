# Shipped calibration of the simulated teacher rig: `neuroservo launch deploy/calibrate.yaml` (frames binned 4x),
# copied here. Regenerate it the same way after changing the rig's cameras or objects.
# source: neuroservo calibrate
# date: 2026-12-12T14:13:12Z
# steps: 200 um, 0.05 rad; 5 drive + 10 settle steps of 0.05 s each
# residuals (RMS): J_u from a 0.00691642 px, from b 0.00533689 px (a/b relative disagreement 0.00395179; J_u is their mean); J_alpha_a 0.000015 rad, J_alpha_b 0.000007 rad
# radius_um measured from v1's radius_px; v0_px and length_um from the previous deploy/config/calibration.yaml (simulator model)
source: "neuroservo calibrate 2026-12-12T14:13:12Z"
J_u:  # px/um: rows u1, v1, u2, v2; columns x, y, z
  - [0.0507144878577, 4.65187363767e-05, 1.37740423507e-05]
  - [-3.11130432738e-06, 6.09596322619e-06, -0.0507058617973]
  - [4.80342675199e-05, 0.0506975702989, 2.79743392095e-05]
  - [-4.93201639305e-06, -9.9732424605e-07, -0.0507051367368]
J_alpha_a:  # rad/rad: rows alpha1, alpha2; columns yaw, pitch
  - [-0.000457515859771, 1.41282702855]
  - [-0.000455036484426, 1.41240689045]
J_alpha_b:  # rad/rad: rows alpha1, alpha2; columns yaw, pitch
  - [0.000292766338235, -1.41251603639]
  - [-4.16143985848e-05, -1.41362902457]
radius_um: [492.83628333, 492.832106978]
length_um: [6000, 6000]
v0_px: [256, 256]
