#!/usr/bin/env bash
# Runs every contender in one run on this machine and prints the comparison table:
#   NeuroServo (bench_snn, Google Benchmark), PyTorch (bench/peers/torch_snn.py) and Brian2
#   (bench/peers/brian2_snn.py) on the same networks, weights and inputs (exported by bench_snn).
# Usage: bench/snn/run_peers.sh [BUILD_DIR] [OUT_DIR]
#   env NETS="cerebellum_compact ..." (default: all four), MIN_TIME (s per measurement, default 2),
#   THREADS (PyTorch threads, default 2; NeuroServo trains with 2, infers with 1), BRIAN2_TARGET.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${1:-$root/build/release}"
out="${2:-$(mktemp -d /tmp/snn_peers.XXXXXX)}"
nets="${NETS:-cerebellum_compact cerebellum_paper pfc_predict_compact pfc_predict_paper}"
min_time="${MIN_TIME:-2}"
threads="${THREADS:-2}"
py=/usr/bin/python3
mkdir -p "$out"
echo "output in $out" >&2
"$build/bin/bench_snn" --export "$out" >&2
"$build/bin/bench_snn" --stats | tee "$out/stats.txt"
filter="$(echo "$nets" | sed 's/ \+/|/g')"
"$build/bin/bench_snn" --benchmark_filter="/($filter)(/|\$)" --benchmark_min_time="$min_time" \
  --benchmark_format=console --benchmark_out_format=json --benchmark_out="$out/neuroservo.json" >&2
$py "$here/../peers/torch_snn.py" --dir "$out" --nets $nets --threads "$threads" \
  --min-time "$min_time" > "$out/torch.json"
$py "$here/../peers/brian2_snn.py" --dir "$out" --nets $nets --target "${BRIAN2_TARGET:-cython}" \
  --min-time "$min_time" > "$out/brian2.json" 2> >(grep -v -i warning >&2)
$py "$here/compare.py" "$out" | tee "$out/table.txt"
