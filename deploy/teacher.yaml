# The teacher loop: the demo's loop (deploy/local.yaml) with every brain region on its classical
# teacher backend (SPEC §3, §5; deploy/config/teacher/), the reference the spiking networks were
# trained on and are checked against: the rig (lockstep, seeded start and goal), the gateway, v1,
# vh, three pfc_predict members, pfc_summary, pfc_plan and the cerebellum, each its own process.
# The episode monitor ends the launch when the goal is reached (or after max_steps), prints the
# summary and exits 0 only for a goal reached without collision.
#   build/release/bin/neuroservo launch deploy/teacher.yaml
# Other scenario: edit deploy/config/teacher/rig.yaml (scenario.seed, scenario.episode).
# Calibration: deploy/config/calibration.yaml is a `neuroservo launch deploy/calibrate.yaml` run on
# this rig. The same loop runs in one process, many episodes at a time, as `neuroservo eval
# avoidance` (its default configs; docs/evaluation.md, where its measured results are kept).
# deploy/bringup.yaml is the earlier bring-up stage (rig + gateway + scripted driver).
stop_timeout_s: 5
services:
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
    # Step 0 waits until pfc_plan, the cerebellum, the gateway and the monitor hold the goal, and
    # the monitor reads rig/truth.
    args: [--config, "${LAUNCH_DIR}/config/teacher/rig.yaml", --wait-goal-readers, "4",
           --wait-readers, "1"]
    start_delay_s: 1.0
