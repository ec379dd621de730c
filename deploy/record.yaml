# The teacher loop (deploy/teacher.yaml) recorded as it runs: the same services, plus
# `neuroservo record` writing every topic of the loop to runs/demo.mcap (relative to where you
# launch; MCAP, zstd, readable by standard MCAP tools; `neuroservo info runs/demo.mcap` summarises
# it). The rig waits for the recorder too (one more goal reader and rig/truth reader than the
# teacher loop), and the recorder reads the rig's topics only once every region's output has its
# writers here (--wait-writers), so the recording starts at step 0 on every topic; when the
# episode monitor ends the launch, the recorder is stopped with SIGTERM and closes the file. For
# the spiking loop, point the region services at deploy/config/snn/ as deploy/local.yaml does.
#   build/release/bin/neuroservo launch deploy/record.yaml
# Replay it into the perception and prediction services: deploy/replay.yaml.
stop_timeout_s: 5
services:
  - name: record
    exec: neuroservo
    args: [record, -o, runs/demo.mcap, --wait-writers, v1/state, vh/distance,
           pfc/prediction/member=3, pfc/prediction, pfc/torque, cerebellum/torque, gateway/command]
  - name: episode_monitor
    exec: neuroservo-episode-monitor
    args: [--config, "${LAUNCH_DIR}/config/teacher/episode_monitor.yaml"]
    main: true
  - name: gateway
    exec: neuroservo-gateway
    args: [--config, "${LAUNCH_DIR}/config/teacher/gateway.yaml"]
    restart: on-failure
  - name: v1
    exec: neuroservo-v1
    args: [--config, "${LAUNCH_DIR}/config/teacher/v1.yaml"]
    restart: on-failure   # rebuilds its state from the topics (docs/faults.md)
  - name: vh
    exec: neuroservo-vh
    args: [--config, "${LAUNCH_DIR}/config/teacher/vh.yaml"]
    restart: on-failure   # rebuilds its state from the topics (docs/faults.md)
  - name: pfc_predict_0
    exec: neuroservo-pfc_predict
    args: [--config, "${LAUNCH_DIR}/config/teacher/pfc_predict.yaml", --member, "0"]
    required: false    # a live ensemble: the loop goes on without a member
    restart: on-failure
  - name: pfc_predict_1
    exec: neuroservo-pfc_predict
    args: [--config, "${LAUNCH_DIR}/config/teacher/pfc_predict.yaml", --member, "1"]
    required: false    # a live ensemble: the loop goes on without a member
    restart: on-failure
  - name: pfc_predict_2
    exec: neuroservo-pfc_predict
    args: [--config, "${LAUNCH_DIR}/config/teacher/pfc_predict.yaml", --member, "2"]
    required: false    # a live ensemble: the loop goes on without a member
    restart: on-failure
  - name: pfc_summary
    exec: neuroservo-pfc_summary
    args: [--config, "${LAUNCH_DIR}/config/teacher/pfc_summary.yaml"]
    restart: on-failure   # rebuilds its state from the topics (docs/faults.md)
  - name: pfc_plan
    exec: neuroservo-pfc_plan
    args: [--config, "${LAUNCH_DIR}/config/teacher/pfc_plan.yaml"]
    restart: on-failure   # rebuilds its state from the topics (docs/faults.md)
  - name: cerebellum
    exec: neuroservo-cerebellum
    args: [--config, "${LAUNCH_DIR}/config/teacher/cerebellum.yaml"]
    restart: on-failure   # rebuilds its state from the topics (docs/faults.md)
  - name: rig
    exec: neuroservo-rig
    # No restart: its process is the (simulated) world; a new one would start the episode over.
    # Step 0 waits until pfc_plan, the cerebellum, the gateway, the monitor and the recorder hold
    # the goal, and the monitor and the recorder read rig/truth.
    args: [--config, "${LAUNCH_DIR}/config/teacher/rig.yaml", --wait-goal-readers, "5",
           --wait-readers, "2"]
    start_delay_s: 1.0
