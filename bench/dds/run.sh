#!/usr/bin/env bash
# Inter-process DDS measurements for issue 2, every contender in this one run on this machine:
#  1. Command-topic one-way latency (RTT/2, 10-double Command, reliable, loopback + SHM):
#     common/dds against raw Fast DDS with the same types, profiles and listener style,
#     alternating the two `rounds` times; prints p50/p99 and the ratio neuroservo/raw.
#  2. Frame transport of CameraPair (two 2448x2050 8-bit frames, 10 MB a step) between two
#     processes in real time at several target rates: received fps, gaps/missing, latency.
#  3. The rig service itself in real time at full resolution (renders every frame) watched by a
#     subscriber process.
# Usage: bench/dds/run.sh [BUILD_DIR]   (default build/release)   env: SECONDS_PER_RUN, ROUNDS
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$root/build/release}
bin=$build/bin
secs=${SECONDS_PER_RUN:-10}
rounds=${ROUNDS:-3}
domain=$((200 + RANDOM % 30))
out=$(mktemp -d)
trap 'pkill -P $$ 2>/dev/null || true; rm -rf "$out"; fastdds shm clean >/dev/null 2>&1 || true' EXIT
echo "machine: $(nproc) cores, $(uptime | sed 's/.*load average/load average/')"
echo
echo "== 1. gateway/command-style latency, one-way (RTT/2), 2000 pings at 200 Hz, 1 thread each"
for r in $(seq "$rounds"); do
  for impl in neuroservo raw; do
    "$bin/bench_dds" --impl $impl --domain $domain pong --seconds 120 > /dev/null 2>&1 &
    pong=$!
    "$bin/bench_dds" --impl $impl --domain $domain ping --count 2000 --rate 200 >> "$out/lat_$impl.jsonl"
    kill $pong; wait $pong 2>/dev/null || true
  done
done
/usr/bin/python3 - "$out" <<'PY'
import json, sys, statistics as st
d = sys.argv[1]
res = {i: [json.loads(l) for l in open(f"{d}/lat_{i}.jsonl")] for i in ("neuroservo", "raw")}
print(f"{'impl':<11} {'p50 us (per round)':<28} {'p99 us (per round)':<28} lost")
med = {}
for i, rs in res.items():
    p50 = [r["p50_us"] for r in rs]; p99 = [r["p99_us"] for r in rs]
    med[i] = (st.median(p50), st.median(p99))
    print(f"{i:<11} {', '.join(f'{x:.1f}' for x in p50):<28} {', '.join(f'{x:.1f}' for x in p99):<28} {sum(r['lost'] for r in rs)}")
print(f"ratio neuroservo/raw (median of rounds): p50 {med['neuroservo'][0]/med['raw'][0]:.2f}x, p99 {med['neuroservo'][1]/med['raw'][1]:.2f}x")
PY
echo
echo "== 2. CameraPair 2x 2448x2050 between two processes, real time, ${secs} s a rate"
printf "%-10s %-10s %-10s %-8s %-8s %-10s %-10s\n" target sent_fps recv_fps missing late p50_ms p99_ms
for fps in 5 10 15 20 30 60; do
  "$bin/bench_dds" --domain $domain frames-sub --seconds $((secs + 4)) > "$out/sub.json" 2>/dev/null &
  sub=$!
  sleep 0.5
  "$bin/bench_dds" --domain $domain frames-pub --seconds "$secs" --fps $fps > "$out/pub.json" 2>/dev/null
  wait $sub
  /usr/bin/python3 -c "
import json; p=json.load(open('$out/pub.json')); s=json.load(open('$out/sub.json'))
print(f\"{$fps:<10} {p['sent_fps']:<10.1f} {s['fps']:<10.1f} {s['missing']:<8} {p['late']:<8} {s['latency_p50_ms']:<10.1f} {s['latency_p99_ms']:<10.1f}\")"
done
echo
echo "== 3. neuroservo-rig, real time, full resolution, rendering every frame, ${secs} s a rate"
printf "%-10s %-10s %-8s %-10s %-10s\n" target recv_fps missing p50_ms p99_ms
for fps in 5 10 15; do
  cfg="$out/rig.yaml"
  printf 'mode: realtime\nperiod_s: %s\n' "$(/usr/bin/python3 -c "print(1/$fps)")" > "$cfg"
  "$bin/bench_dds" --domain $domain frames-sub --topic rig/frames --seconds $((secs + 2)) > "$out/sub.json" 2>/dev/null &
  sub=$!
  NEUROSERVO_DDS_PARTICIPANT=loopback "$bin/neuroservo-rig" --config "$cfg" --domain $domain --log-level warn > "$out/rig.log" 2>&1 &
  rig=$!
  wait $sub
  kill $rig; wait $rig 2>/dev/null || true
  /usr/bin/python3 -c "
import json; s=json.load(open('$out/sub.json'))
print(f\"{$fps:<10} {s['fps']:<10.1f} {s['missing']:<8} {s['latency_p50_ms']:<10.1f} {s['latency_p99_ms']:<10.1f}\")"
done
