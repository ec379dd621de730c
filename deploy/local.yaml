# The demo (scripts/demo): the closed loop of the paper (SPEC §3, §5) on the simulated rig, every
# brain region on its trained spiking network: the rig (lockstep, seeded start and goal), the
# gateway, and v1 (with its tracking rule), vh, three pfc_predict members, pfc_summary, pfc_plan
# and the cerebellum on their `backend: snn` configs (deploy/config/snn/, the shipped models/;
# docs/snn.md), each its own process. The episode monitor ends the launch when the goal is reached
# (or after max_steps), prints the summary and exits 0 only for a goal reached without collision.
#   build/release/bin/neuroservo launch deploy/local.yaml
# The same loop on the classical teachers, the networks' reference: deploy/teacher.yaml.
# Other scenario: edit deploy/config/teacher/rig.yaml (scenario.seed, scenario.episode).
# In one process over many episodes: `neuroservo eval avoidance --backends snn` (docs/evaluation.md;
# its measured results: docs/snn.md, "The all-SNN loop on a fresh seed").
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
    args: [--config, "${LAUNCH_DIR}/config/snn/v1.yaml"]
    restart: on-failure   # rebuilds its state from the topics (docs/faults.md)
  - name: vh
    exec: neuroservo-vh
    args: [--config, "${LAUNCH_DIR}/config/snn/vh.yaml"]
    restart: on-failure   # rebuilds its state from the topics (docs/faults.md)
  - name: pfc_predict_0
    exec: neuroservo-pfc_predict
    args: [--config, "${LAUNCH_DIR}/config/snn/pfc_predict.yaml", --member, "0"]
    required: false    # a live ensemble: the loop goes on without a member
    restart: on-failure
  - name: pfc_predict_1
    exec: neuroservo-pfc_predict
    args: [--config, "${LAUNCH_DIR}/config/snn/pfc_predict.yaml", --member, "1"]
    required: false    # a live ensemble: the loop goes on without a member
    restart: on-failure
  - name: pfc_predict_2
    exec: neuroservo-pfc_predict
    args: [--config, "${LAUNCH_DIR}/config/snn/pfc_predict.yaml", --member, "2"]
    required: false    # a live ensemble: the loop goes on without a member
    restart: on-failure
  - name: pfc_summary
    exec: neuroservo-pfc_summary
    args: [--config, "${LAUNCH_DIR}/config/snn/pfc_summary.yaml"]
    restart: on-failure   # rebuilds its state from the topics (docs/faults.md)
  - name: pfc_plan
    exec: neuroservo-pfc_plan
    args: [--config, "${LAUNCH_DIR}/config/snn/pfc_plan.yaml"]
    restart: on-failure   # rebuilds its state from the topics (docs/faults.md)
  - name: cerebellum
    exec: neuroservo-cerebellum
    args: [--config, "${LAUNCH_DIR}/config/snn/cerebellum.yaml"]
    restart: on-failure   # rebuilds its state from the topics (docs/faults.md)
  - name: rig
    exec: neuroservo-rig
    # No restart: its process is the (simulated) world; a new one would start the episode over.
    # Step 0 waits until pfc_plan, the cerebellum, the gateway and the monitor hold the goal, and
    # the monitor reads rig/truth.
    args: [--config, "${LAUNCH_DIR}/config/teacher/rig.yaml", --wait-goal-readers, "4",
           --wait-readers, "1"]
    start_delay_s: 1.0
