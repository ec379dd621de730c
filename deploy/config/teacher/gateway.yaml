# Gateway of the teacher loop: planning and cerebellum both required for every step.
axis_max: [1000, 1000, 1000, 1000, 1000, 1000, 0.5, 0.5, 0.5, 0.5]   # µm/s x6, rad/s x4
deadline_s: 2.0           # lockstep: generous, so a slow host does not turn into safe stops
inputs:
  - {name: pfc, topic: pfc/torque, required: true}
  - {name: cerebellum, topic: cerebellum/torque, required: true}
