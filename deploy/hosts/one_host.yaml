# The teacher loop with every service on one host h1 (issue 14): deploy/teacher.yaml placed, the
# baseline the two- and three-host layouts are measured against (docs/hosts.md), over the same
# participant `lan` (UDPv4 only).
#   scripts/hosts up 1 && neuroservo launch deploy/hosts/one_host.yaml --hosts netns
participant: lan
stop_timeout_s: 5
services:
  - name: episode_monitor
    host: h1
    exec: neuroservo-episode-monitor
    args: [--config, "${LAUNCH_DIR}/../config/teacher/episode_monitor.yaml"]
    main: true
  - name: gateway
    host: h1
    exec: neuroservo-gateway
    args: [--config, "${LAUNCH_DIR}/../config/teacher/gateway.yaml"]
    restart: on-failure
  - name: v1
    host: h1
    exec: neuroservo-v1
    args: [--config, "${LAUNCH_DIR}/../config/teacher/v1.yaml"]
  - name: vh
    host: h1
    exec: neuroservo-vh
    args: [--config, "${LAUNCH_DIR}/../config/teacher/vh.yaml"]
  - name: pfc_predict_0
    host: h1
    exec: neuroservo-pfc_predict
    args: [--config, "${LAUNCH_DIR}/../config/teacher/pfc_predict.yaml", --member, "0"]
    required: false    # a live ensemble: the loop goes on without a member
    restart: on-failure
  - name: pfc_predict_1
    host: h1
    exec: neuroservo-pfc_predict
    args: [--config, "${LAUNCH_DIR}/../config/teacher/pfc_predict.yaml", --member, "1"]
    required: false
    restart: on-failure
  - name: pfc_predict_2
    host: h1
    exec: neuroservo-pfc_predict
    args: [--config, "${LAUNCH_DIR}/../config/teacher/pfc_predict.yaml", --member, "2"]
    required: false
    restart: on-failure
  - name: pfc_summary
    host: h1
    exec: neuroservo-pfc_summary
    args: [--config, "${LAUNCH_DIR}/../config/teacher/pfc_summary.yaml"]
  - name: pfc_plan
    host: h1
    exec: neuroservo-pfc_plan
    args: [--config, "${LAUNCH_DIR}/../config/teacher/pfc_plan.yaml"]
  - name: cerebellum
    host: h1
    exec: neuroservo-cerebellum
    args: [--config, "${LAUNCH_DIR}/../config/teacher/cerebellum.yaml"]
  - name: rig
    host: h1
    exec: neuroservo-rig
    # Step 0 waits until pfc_plan, the cerebellum, the gateway and the monitor hold the goal, and
    # the monitor reads rig/truth: across hosts too, so no host starts the episode early.
    args: [--config, "${LAUNCH_DIR}/../config/teacher/rig.yaml", --wait-goal-readers, "4",
           --wait-readers, "1"]
    start_delay_s: 1.0
