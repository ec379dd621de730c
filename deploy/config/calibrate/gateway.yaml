# Gateway of a calibration run: only the planner's seat (pfc/torque), where calibrate stands.
# Calibrate refuses a run in which this gateway saturated a move (axis_max below, or the task's
# tau_max, which the gateway takes from task/goal).
axis_max: [1000, 1000, 1000, 1000, 1000, 1000, 0.5, 0.5, 0.5, 0.5]   # µm/s x6, rad/s x4
deadline_s: 2.5
inputs:
  - {name: pfc, topic: pfc/torque, required: true}
