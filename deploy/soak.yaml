# The soak (bench/soak/run.sh, docs/faults.md "Soak"): the teacher loop of deploy/teacher.yaml in
# real time (frames at 1/period_s, late commands are late, none older than the rig config's
# max_command_age: refused, the stages halt) for as long as the launch runs: the rig
# starts the next seeded episode whenever one ends (--episodes 0, scored by the episode monitor's
# rules) and is the main service, so the launch ends only when stopped (SIGINT/SIGTERM). No episode
# monitor (it ends a launch); `neuroservo record` keeps rig/truth and gateway/command (stamps of each
# step: the step latency, the safe stops) in steps.mcap, relative to where you launch.
#   cd RUN_DIR && neuroservo launch /path/to/deploy/soak.yaml --domain 5
stop_timeout_s: 5
services:
  - name: record
    exec: neuroservo
    args: [record, --topics, rig/truth, gateway/command, --compression, none, -o, steps.mcap]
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
    # Step 0 waits until pfc_plan, the cerebellum and the gateway hold the goal, and the recorder
    # reads rig/truth.
    args: [--config, "${LAUNCH_DIR}/config/teacher/rig.yaml", --mode, realtime, --episodes, "0",
           --episode-rules, "${LAUNCH_DIR}/config/teacher/episode_monitor.yaml",
           --wait-goal-readers, "3", --wait-readers, "1"]
    main: true
    start_delay_s: 1.0
