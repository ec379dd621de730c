# The perception and prediction services on a recording, with no rig and no gateway: `neuroservo
# replay` publishes the rig/frames of runs/demo.mcap (deploy/record.yaml writes it; relative to
# where you launch) in lockstep: step k+1 once v1, vh and pfc_summary have answered step k, so the
# services see every frame, as they would behind the lockstep rig. v1 -> vh -> the ensemble ->
# pfc_summary run with their teacher configs (swap a config's backend to run a network on the same
# frames), and `neuroservo record` keeps what they publish in runs/replay.mcap. The recorder reads
# rig/frames (without keeping them) only once every answer topic has its writers, and the replay
# waits for two readers of rig/frames (v1 and the recorder): step 0 goes out when the recorder
# can keep the answers to it. The launch ends when the replay has published its last step and
# every reader has acknowledged it.
#   build/release/bin/neuroservo launch deploy/replay.yaml
stop_timeout_s: 5
services:
  - name: record
    exec: neuroservo
    args: [record, -o, runs/replay.mcap, --topics, v1/state, vh/distance, pfc/prediction/member,
           pfc/prediction, --wait-writers, v1/state, vh/distance, pfc/prediction/member=3,
           pfc/prediction]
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
  - name: replay
    exec: neuroservo
    args: [replay, runs/demo.mcap, --step, --topics, rig/frames, --answer, v1/state, vh/distance,
           pfc/prediction, --wait-readers, "2"]
    main: true
