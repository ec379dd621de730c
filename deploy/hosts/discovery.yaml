# The three-host loop of three_hosts.yaml found through a discovery server instead of multicast
# (issue 14), for networks without multicast. A server (what `fastdds discovery -i 0 -l 10.231.0.1`
# runs: the launcher starts its binary, fast-discovery-server of Debian's fastdds-tools, directly,
# since the `fastdds` Python wrapper leaves it running when it gets SIGTERM) on h1, 10.231.0.1:11811
# (scripts/hosts up: host hI is 10.231.0.I). Every service is its client through
# ROS_DISCOVERY_SERVER (Fast DDS turns a SIMPLE participant into a client of the servers listed;
# the position in the list is the server id). The same with the XML client profile instead:
# `participant: lan_client` and no ROS_DISCOVERY_SERVER (deploy/fastdds/profiles.xml).
#   scripts/hosts up 3 && neuroservo launch deploy/hosts/discovery.yaml --hosts netns
participant: lan
env:
  ROS_DISCOVERY_SERVER: "10.231.0.1:11811"

stop_timeout_s: 5
services:
  - name: discovery_server
    host: h1
    exec: fast-discovery-server
    args: [-i, "0", -l, 10.231.0.1, -p, "11811"]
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
