#!/usr/bin/env bash
# Measurements of issue 14 (docs/hosts.md), as root on one machine with network namespaces
# (scripts/hosts):
#  1. The teacher loop over 1, 2 and 3 namespace hosts (deploy/hosts/{one,two,three}_host*.yaml,
#     participant lan, UDPv4 only) and, beside them, deploy/teacher.yaml on the machine itself
#     (participant neuroservo: shared memory + UDP): goal, steps, step time p50/p99 (the episode
#     monitor's, from the rig's stamps of consecutive steps), RUNS runs each.
#  2. rig/frames between two hosts (the rig in h1, bench_dds frames-sub in h2, participant lan):
#     lockstep (the three-host loop, frames watched from h3; binned by 4, and 30 steps at full
#     resolution), and real time binned by 4 at 20 Hz
#     and at full resolution at 15 fps, FRAME_SECONDS each: received fps, frames missing, latency
#     p50/p99 (publication stamp to reception, one clock). Full resolution also with
#     NEUROSERVO_DDS_FLOW_MBPS (the flow controller of common/dds) at FLOW_MBPS; and the transport
#     alone (bench_dds frames-pub: no rendering) at full resolution, 15 fps, h1 to h2 and in h1.
# Usage: sudo bench/hosts/run.sh [BUILD_DIR]  (default build/release)   env: RUNS, FRAME_SECONDS,
# FLOW_MBPS. Uses namespaces bh-h1..3 on bridge bhbr and DDS domain 59; removes them at the end.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$root/build/release}
bin=$build/bin
runs=${RUNS:-3}
fsecs=${FRAME_SECONDS:-20}
flow=${FLOW_MBPS:-400}
domain=59
hosts=("$root/scripts/hosts")
opts=(--prefix bh- --bridge bhbr)
out=$(mktemp -d)
cleanup() { "${hosts[@]}" down "${opts[@]}" > /dev/null 2>&1 || true; rm -rf "$out"; }
trap cleanup EXIT
echo "machine: $(nproc) cores, $(uptime | sed 's/.*load average/load average/')"
"${hosts[@]}" up 3 "${opts[@]}"

summary() { grep -o 'episode summary: .*' "$1" | sed 's/episode summary: //'; }

echo
echo "== 1. the teacher loop, $runs runs a layout"
printf "%-16s %-4s %-6s %-6s %-10s %-10s\n" layout run goal steps p50_ms p99_ms
for layout in local one_host two_hosts three_hosts; do
  for r in $(seq "$runs"); do
    rm -rf "$out/logs"
    if [[ $layout == local ]]; then
      "$bin/neuroservo" launch "$root/deploy/teacher.yaml" --domain $domain --quiet --log-dir "$out/logs" > "$out/launch.log" 2>&1 || true
    else
      "$bin/neuroservo" launch "$root/deploy/hosts/$layout.yaml" --hosts netns --netns-prefix bh- --domain $domain --quiet --log-dir "$out/logs" > "$out/launch.log" 2>&1 || true
    fi
    summary "$out/logs/episode_monitor.log" | /usr/bin/python3 -c "
import json,sys; s=json.loads(sys.stdin.read())
print(f\"{'$layout':<16} {$r:<4} {str(s['goal_reached']):<6} {s['steps']:<6} {s['step_ms_p50']:<10.1f} {s['step_ms_p99']:<10.1f}\")"
  done
done

frames_row() {  # frames_row LABEL SUB_JSON
  /usr/bin/python3 -c "
import json; s=json.load(open('$2'))
exp = (s['last_step'] - s['first_step'] + 1) if s['first_step'] is not None else 0
print(f\"{'$1':<28} {s['received']:<9} {exp:<9} {s['missing']:<8} {s['fps']:<8.1f} {s['latency_p50_ms']:<9.1f} {s['latency_p99_ms']:<9.1f}\")"
}

echo
echo "== 2. rig/frames from h1 to another host (participant lan)"
printf "%-28s %-9s %-9s %-8s %-8s %-9s %-9s\n" case received span missing fps p50_ms p99_ms
# Lockstep: the three-host loop (rig in h1), frames watched from h3 from before step 0.
ip netns exec bh-h3 "$bin/bench_dds" --domain $domain --participant lan frames-sub --topic rig/frames --seconds 60 > "$out/sub.json" 2>/dev/null &
sub=$!
sleep 1
rm -rf "$out/logs"
"$bin/neuroservo" launch "$root/deploy/hosts/three_hosts.yaml" --hosts netns --netns-prefix bh- --domain $domain --quiet --log-dir "$out/logs" > "$out/launch.log" 2>&1 || true
kill -INT $sub; wait $sub || true
frames_row "lockstep ds4 (3-host loop)" "$out/sub.json"
# Lockstep at full resolution: the same loop with the rig's cameras unbinned, 30 steps (v1's
# calibration is for binned frames, so the loop does not steer there: this measures the frames).
sed 's/{downscale: 4}/{downscale: 1}/' "$root/deploy/config/teacher/rig.yaml" > "$out/rig_full.yaml"
printf 'max_steps: 30\n' > "$out/monitor30.yaml"
sed "s#\${LAUNCH_DIR}/../config/teacher/rig.yaml#$out/rig_full.yaml#; s#\${LAUNCH_DIR}/../config/teacher/episode_monitor.yaml#$out/monitor30.yaml#; s#\${LAUNCH_DIR}#$root/deploy/hosts#g" \
  "$root/deploy/hosts/three_hosts.yaml" > "$out/full.yaml"
ip netns exec bh-h3 "$bin/bench_dds" --domain $domain --participant lan frames-sub --topic rig/frames --seconds 300 > "$out/sub.json" 2>/dev/null &
sub=$!
sleep 1
rm -rf "$out/logs"
"$bin/neuroservo" launch "$out/full.yaml" --hosts netns --netns-prefix bh- --domain $domain --quiet --log-dir "$out/logs" > "$out/launch.log" 2>&1 || true
kill -INT $sub; wait $sub || true
frames_row "lockstep full (3-host loop)" "$out/sub.json"
# Real time: the rig alone in h1 (no commands: it steps on its clock), a subscriber in h2.
realtime() {  # realtime LABEL DOWNSCALE PERIOD [ENV...]
  local label=$1 ds=$2 period=$3; shift 3
  printf 'mode: realtime\nperiod_s: %s\nframes: true\nrig:\n  cameras:\n    - {downscale: %s}\n    - {downscale: %s}\n' "$period" "$ds" "$ds" > "$out/rig.yaml"
  env "$@" ip netns exec bh-h2 "$bin/bench_dds" --domain $domain --participant lan frames-sub --topic rig/frames --seconds $((fsecs + 3)) > "$out/sub.json" 2>/dev/null &
  local s=$!
  env "$@" NEUROSERVO_DDS_PARTICIPANT=lan ip netns exec bh-h1 "$bin/neuroservo-rig" --config "$out/rig.yaml" --domain $domain --log-level warn > "$out/rig.log" 2>&1 &
  local g=$!
  wait $s || true
  kill $g; wait $g 2>/dev/null || true
  frames_row "$label" "$out/sub.json"
}
realtime "realtime ds4 20 Hz" 4 0.05
realtime "realtime full 15 fps" 1 0.0666667
realtime "realtime full 15 fps flow $flow" 1 0.0666667 NEUROSERVO_DDS_FLOW_MBPS=$flow
# Transport alone (no rendering): bench_dds frames-pub, a random full-resolution pair (2x
# 2448x2050, 10 MB) at 15 fps, from h1 to h2; and the same within one namespace over loopback and
# shared memory (participant loopback) for reference.
transport() {  # transport LABEL PUB_NS SUB_NS PARTICIPANT [ENV...]
  local label=$1 pns=$2 sns=$3 part=$4; shift 4
  env "$@" ip netns exec "$sns" "$bin/bench_dds" --domain $domain --participant "$part" frames-sub --seconds $((fsecs + 4)) > "$out/sub.json" 2>/dev/null &
  local s=$!
  sleep 0.5
  env "$@" ip netns exec "$pns" "$bin/bench_dds" --domain $domain --participant "$part" frames-pub --seconds "$fsecs" --fps 15 > "$out/pub.json" 2>/dev/null || true
  wait $s || true
  frames_row "$label" "$out/sub.json"
}
transport "bench full 15 fps" bh-h1 bh-h2 lan
transport "bench full 15 fps flow $flow" bh-h1 bh-h2 lan NEUROSERVO_DDS_FLOW_MBPS=$flow
transport "bench full 15 fps, 1 host shm" bh-h1 bh-h1 loopback
