# Bring-up stage: simulated rig + gateway + scripted driver, each its own process. The launch ends when
# the driver has played its script (it prints what the objects did).
#   build/release/bin/neuroservo launch deploy/bringup.yaml
stop_timeout_s: 5
services:
  - name: rig
    exec: neuroservo-rig
    args: [--config, "${LAUNCH_DIR}/config/rig.yaml"]
  - name: gateway
    exec: neuroservo-gateway
    args: [--config, "${LAUNCH_DIR}/config/gateway.yaml"]
    restart: on-failure
  - name: driver
    exec: neuroservo-driver
    args: [--config, "${LAUNCH_DIR}/config/driver.yaml"]
    main: true
