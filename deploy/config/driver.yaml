# Scripted drive of the bring-up demo: a moves +x, then b moves -y, then a rotates, then rest.
topic: pfc/torque
segments:
  - {steps: 40, tau: [200, 0, 0,   0, 0, 0,   0, 0,     0, 0]}
  - {steps: 40, tau: [0, 0, 0,     0, -200, 0, 0, 0,    0, 0]}
  - {steps: 20, tau: [0, 0, 0,     0, 0, 0,   0, 0.2,   0, 0]}
  - {steps: 20, tau: [0, 0, 0,     0, 0, 0,   0, 0,     0, 0]}
