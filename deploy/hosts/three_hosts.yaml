# The teacher loop of deploy/teacher.yaml on three hosts (issue 14): the rig and the gateway | the
# visual regions v1 and vh | the PFC regions (ensemble, summary, plan), the cerebellum and the
# episode monitor. Every machine runs this same file with its own name:
#   neuroservo launch deploy/hosts/three_hosts.yaml --host h1     # on the rig's machine, etc.
# or all three on one machine, each host in its own network namespace (root):
#   scripts/hosts up 3 && neuroservo launch deploy/hosts/three_hosts.yaml --hosts netns
# Participant `lan`: UDPv4 only, multicast discovery (deploy/fastdds/profiles.xml; docs/hosts.md).
# The episode monitor (h3) is the main service: with --hosts netns its exit ends the launch; with
# --host, h1 and h2 run until stopped.
participant: lan
stop_timeout_s: 5
services:
  - name: episode_monitor
    host: h3
    exec: neuroservo-episode-monitor
    args: [--config, "${LAUNCH_DIR}/../config/teacher/episode_monitor.yaml"]
    main: true
  - name: gateway
    host: h1
    exec: neuroservo-gateway
    args: [--config, "${LAUNCH_DIR}/../config/teacher/gateway.yaml"]
    restart: on-failure
  - name: v1
    host: h2
    exec: neuroservo-v1
    args: [--config, "${LAUNCH_DIR}/../config/teacher/v1.yaml"]
  - name: vh
    host: h2
    exec: neuroservo-vh
    args: [--config, "${LAUNCH_DIR}/../config/teacher/vh.yaml"]
  - name: pfc_predict_0
    host: h3
    exec: neuroservo-pfc_predict
    args: [--config, "${LAUNCH_DIR}/../config/teacher/pfc_predict.yaml", --member, "0"]
    required: false    # a live ensemble: the loop goes on without a member
    restart: on-failure
  - name: pfc_predict_1
    host: h3
    exec: neuroservo-pfc_predict
    args: [--config, "${LAUNCH_DIR}/../config/teacher/pfc_predict.yaml", --member, "1"]
    required: false
    restart: on-failure
  - name: pfc_predict_2
    host: h3
    exec: neuroservo-pfc_predict
    args: [--config, "${LAUNCH_DIR}/../config/teacher/pfc_predict.yaml", --member, "2"]
    required: false
    restart: on-failure
  - name: pfc_summary
    host: h3
    exec: neuroservo-pfc_summary
    args: [--config, "${LAUNCH_DIR}/../config/teacher/pfc_summary.yaml"]
  - name: pfc_plan
    host: h3
    exec: neuroservo-pfc_plan
    args: [--config, "${LAUNCH_DIR}/../config/teacher/pfc_plan.yaml"]
  - name: cerebellum
    host: h3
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
