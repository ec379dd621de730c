#!/bin/sh
# The loop's latency, teacher and SNN backends back to back, twice (docs/latency.md): four runs of
# `neuroservo bench loop` (1200 measured steps each, real time, 50 ms), then the side-by-side table.
#   bench/loop/run.sh [BUILD] [OUT]      BENCH_DOMAIN=173 (4 domains from it), BENCH_STEPS=1200
set -e
here=$(cd "$(dirname "$0")" && pwd)
build=$(cd "${1:-$here/../../build/release}" && pwd)
out=${2:-runs/bench-loop-$(date -u +%Y%m%d-%H%M%S)}
domain=${BENCH_DOMAIN:-173}
steps=${BENCH_STEPS:-1200}
mkdir -p "$out"
i=0
dirs=""
for b in teacher snn teacher snn; do
  i=$((i + 1))
  echo "=== run $i $b domain $((domain + i - 1)) $(date -u +%H:%M:%S) load $(cut -d' ' -f1-3 /proc/loadavg)"
  rc=0
  "$build/bin/neuroservo" bench loop --backends $b --steps "$steps" --domain $((domain + i - 1)) \
      --out "$out/run$i-$b" || rc=$?
  echo "=== end $(date -u +%H:%M:%S) load $(cut -d' ' -f1-3 /proc/loadavg) rc=$rc"
  dirs="$dirs $out/run$i-$b"
done
/usr/bin/python3 "$here/table.py" $dirs | tee "$out/table.md"
