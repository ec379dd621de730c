# Gateway of the local demo: the scripted driver stands where pfc_plan would.
axis_max: [1000, 1000, 1000, 1000, 1000, 1000, 0.5, 0.5, 0.5, 0.5]   # µm/s x6, rad/s x4
deadline_s: 0.5
inputs:
  - {name: pfc, topic: pfc/torque, required: true}
  - {name: cerebellum, topic: cerebellum/torque, required: false}
