# source: simulator model (exact), not a calibration run
# Written by neuroservo-calibration-from-sim --rig deploy/config/teacher/rig.yaml --out deploy/config/calibration.yaml
# J_u in px of the published frames (camera downscale 4, 4); J_alpha at each object's initial pose.
# Replace with the output of `neuroservo calibrate` once that exists.
source: "simulator model (exact), not a calibration run"
J_u:  # px/um: rows u1, v1, u2, v2; columns x, y, z
  - [0.0507246376812, -3.10598825871e-18, 0]
  - [-0, -0, -0.0507246376812]
  - [6.21197651741e-18, 0.0507246376812, -0]
  - [-0, -0, -0.0507246376812]
J_alpha_a:  # rad/rad: rows alpha1, alpha2; columns yaw, pitch
  - [0, 1.41421356237]
  - [0, 1.41421356237]
J_alpha_b:  # rad/rad: rows alpha1, alpha2; columns yaw, pitch
  - [-0, -1.41421356237]
  - [0, -1.41421356237]
radius_um: [492.5, 492.5]
length_um: [6000, 6000]
v0_px: [256, 256]
