# Calibration run (SPEC §3 "Image Jacobians", issue 3 item 2): simulated rig (lockstep, default
# start poses) + gateway + v1 (teacher backend); `neuroservo calibrate` stands where the planner
# would, moves every axis by known steps and writes the regressed Jacobians.
#   build/release/bin/neuroservo launch deploy/calibrate.yaml
# The result goes to runs/calibration.yaml (relative to where you launch); copy it over
# deploy/config/calibration.yaml to make the other services use it. On a real rig, replace the rig
# service with the rig's driver; the procedure is the same (calibrate never reads rig/truth).
stop_timeout_s: 5
services:
  - name: calibrate
    exec: neuroservo
    args: [calibrate, --out, runs/calibration.yaml, --base, "${LAUNCH_DIR}/config/calibration.yaml",
           --period-s, "0.05"]
    main: true
  - name: gateway
    exec: neuroservo-gateway
    args: [--config, "${LAUNCH_DIR}/config/calibrate/gateway.yaml"]
    restart: on-failure
  - name: v1
    exec: neuroservo-v1
    args: [--config, "${LAUNCH_DIR}/config/teacher/v1.yaml"]
  - name: rig
    exec: neuroservo-rig
    args: [--config, "${LAUNCH_DIR}/config/calibrate/rig.yaml"]
    start_delay_s: 1.0
