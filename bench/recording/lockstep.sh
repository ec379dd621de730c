#!/usr/bin/env bash
# Lockstep replay against the live lockstep rig on the same pipeline (issue 12, "Measure"), in one
# run on this machine:
#   1. live: the teacher loop (deploy/record.yaml's services: rig, gateway, v1, vh, 3 pfc_predict,
#      pfc_summary, pfc_plan, cerebellum, episode monitor) runs one episode in lockstep while
#      `neuroservo record` keeps its rig/frames; live steps/s = (steps - 1) / the frames' time span;
#   2. replay --step of those frames into fresh v1 -> vh (the minimal set: a step is answered on
#      v1/state), steps/s = steps / replay wall time;
#   3. replay --step into deploy/replay.yaml's consumers (v1, vh, 3 pfc_predict, pfc_summary;
#      answered on v1/state, vh/distance, pfc/prediction).
# Prints each rate and its ratio to the live one, with the load average before each part.
# Usage: bench/recording/lockstep.sh [BUILD_DIR]
#   env: NEUROSERVO_DOMAIN_ID (default 250), OUT (folder, default a temporary one),
#        ROUNDS (default 1: parts 1-3 again, in that order)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$root/build/release}
bin=$build/bin
cfg=$root/deploy/config/teacher
export NEUROSERVO_DOMAIN_ID=${NEUROSERVO_DOMAIN_ID:-250}
export NEUROSERVO_DDS_PARTICIPANT=loopback
domain=$NEUROSERVO_DOMAIN_ID
out=${OUT:-$(mktemp -d)}
rounds=${ROUNDS:-1}
mkdir -p "$out"
pids=()
stop_all() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2> /dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2> /dev/null || true; done
  pids=()
}
source "$root/bench/recording/shm.sh"
trap 'stop_all; clean_domain_shm "$domain"' EXIT
load() { sed 's/.*load average: //' < <(uptime); }
svc() {  # svc LOG EXE ARGS...: starts a service in the background
  local log=$1; shift
  "$@" > "$out/$log" 2>&1 &
  pids+=($!)
}
echo "machine: $(nproc) cores, DDS domain $domain, files in $out"
for ((round = 1; round <= rounds; ++round)); do
  f=$out/live$round.mcap
  # --- 1. live teacher loop, recorded
  l1=$(load)
  svc record$round.log "$bin/neuroservo" record -o "$f" --topics rig/frames task/goal --compression none
  rec=$!
  until grep -q "record: recording" "$out/record$round.log"; do sleep 0.1; done
  svc monitor$round.log "$bin/neuroservo-episode-monitor" --config "$cfg/episode_monitor.yaml"
  mon=$!
  svc gateway.log "$bin/neuroservo-gateway" --config "$cfg/gateway.yaml"
  svc v1.log "$bin/neuroservo-v1" --config "$cfg/v1.yaml"
  svc vh.log "$bin/neuroservo-vh" --config "$cfg/vh.yaml"
  for m in 0 1 2; do
    svc member$m.log "$bin/neuroservo-pfc_predict" --config "$cfg/pfc_predict.yaml" --member $m
  done
  svc summary.log "$bin/neuroservo-pfc_summary" --config "$cfg/pfc_summary.yaml"
  svc plan.log "$bin/neuroservo-pfc_plan" --config "$cfg/pfc_plan.yaml"
  svc cerebellum.log "$bin/neuroservo-cerebellum" --config "$cfg/cerebellum.yaml"
  # Step 0 once pfc_plan, the cerebellum, the gateway, the monitor and the recorder hold the goal
  # and the monitor reads rig/truth.
  svc rig$round.log "$bin/neuroservo-rig" --config "$cfg/rig.yaml" --wait-goal-readers 5 --wait-readers 1
  wait "$mon" || true
  kill -INT "$rec"; wait "$rec" || true
  stop_all
  clean_domain_shm "$domain"
  # rig/frames' span: the last minus the first frame's log time (neuroservo info of a file that
  # holds rig/frames and the one latched goal, written before step 0).
  grep -h "episode summary" "$out/monitor$round.log" | sed 's/^/  live: /'
  frames=$("$bin/neuroservo" info "$f" | sed -n 's/^  rig\/frames *\([0-9]*\) msgs.*/\1/p')

  # --- 2. and 3. replay --step into v1 -> vh, then into replay.yaml's consumers
  declare -A rate
  for part in minimal replay_yaml; do
    l=$(load)
    svc v1r.log "$bin/neuroservo-v1" --config "$cfg/v1.yaml"
    svc vhr.log "$bin/neuroservo-vh" --config "$cfg/vh.yaml"
    answer=()
    if [[ $part == replay_yaml ]]; then
      for m in 0 1 2; do
        svc memberr$m.log "$bin/neuroservo-pfc_predict" --config "$cfg/pfc_predict.yaml" --member $m
      done
      svc summaryr.log "$bin/neuroservo-pfc_summary" --config "$cfg/pfc_summary.yaml"
      answer=(--answer v1/state vh/distance pfc/prediction)
    fi
    line=$("$bin/neuroservo" replay "$f" --step --topics rig/frames "${answer[@]}" | tail -1)
    stop_all
    clean_domain_shm "$domain"
    # "replay: N samples, S steps (R re-published) in T s ..."
    steps=$(sed -n 's/.* \([0-9]*\) steps.*/\1/p' <<< "$line")
    wall=$(sed -n 's/.* in \([0-9.e+-]*\) s.*/\1/p' <<< "$line")
    rate[$part]=$(echo "$steps / $wall" | bc -l)
    printf "  replay --step into %-11s %s  (load before: %s)\n" "$part:" "$line" "$l"
  done
  # The live loop's span from the recording: (steps - 1) / (t_last - t_first) of rig/frames.
  span=$(/usr/bin/python3 - "$f" << 'EOF'
import struct, sys
# A closed, uncompressed neuroservo recording: scan its Message records (opcode 0x05) in the
# chunks for rig/frames' channel; enough for one number, not a general reader.
data = open(sys.argv[1], "rb").read()
pos, chan, times = 8, None, []
def records(buf, pos, end):
    while pos + 9 <= end:
        op = buf[pos]; n = struct.unpack_from("<Q", buf, pos + 1)[0]
        yield op, pos + 9, n
        pos += 9 + n
for op, at, n in records(data, 8, len(data) - 8):
    if op == 0x04:  # Channel
        cid = struct.unpack_from("<H", data, at)[0]
        tl = struct.unpack_from("<I", data, at + 4)[0]
        if data[at + 8: at + 8 + tl] == b"rig/frames": chan = cid
    if op == 0x06:  # Chunk: uncompressed records after its header
        # start, end, uncompressed size (u64 each), CRC (u32), compression (string), records size
        rl = struct.unpack_from("<I", data, at + 28)[0]
        size = struct.unpack_from("<Q", data, at + 32 + rl)[0]
        body = at + 32 + rl + 8
        for op2, at2, n2 in records(data, body, body + size):
            if op2 == 0x05 and struct.unpack_from("<H", data, at2)[0] == chan:
                times.append(struct.unpack_from("<Q", data, at2 + 6)[0])
    if op == 0x0F: break  # Data End
print((max(times) - min(times)) / 1e9 if times else 0)
EOF
)
  steps_live=$(sed -n 's/.* \([0-9]*\) steps.*/\1/p' <<< "$line")
  live=$(echo "($steps_live - 1) / $span" | bc -l)
  printf "round %d: live lockstep rig %.2f steps/s (%d steps, %d frame samples, %.2f s; load before: %s)\n" \
    "$round" "$live" "$steps_live" "$frames" "$span" "$l1"
  for part in minimal replay_yaml; do
    printf "round %d: replay --step into %-11s %.2f steps/s = %.2f x live\n" "$round" "$part:" \
      "${rate[$part]}" "$(echo "${rate[$part]} / $live" | bc -l)"
  done
  unset rate
done
