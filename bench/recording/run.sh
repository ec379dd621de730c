#!/usr/bin/env bash
# Recording measurements (issue 12, "Measure"), every contender in this one run on this machine:
#   1. neuroservo record of rig/frames published by bench_record (rendered frames, noise on) at a
#      fixed rate, for zstd, lz4 and none: sent vs recorded (0 lost?), MB/s written, the
#      recorder's CPU (user+sys seconds per second recorded), compression ratio;
#   2. neuroservo replay --rate 0 of the zstd recording to a subscriber: the rate reached against
#      real time;
#   3. neuroservo info on the longest recording: its wall time.
# Usage: bench/recording/run.sh [BUILD_DIR]
#   env: CASES="downscale:fps:seconds ..." (default "1:15:60 1:30:60 4:20:600", the issue's),
#        OUT (folder for the recordings, default a temporary one; needs up to ~40 GB for the default)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$root/build/release}
bin=$build/bin
cases=${CASES:-"1:15:60 1:30:60 4:20:600"}
domain=$((200 + RANDOM % 30))
out=${OUT:-$(mktemp -d)}
mkdir -p "$out"
export NEUROSERVO_DDS_PARTICIPANT=loopback
cleanup() { fastdds shm clean > /dev/null 2>&1 || true; }
trap cleanup EXIT
echo "machine: $(nproc) cores, $(uptime | sed 's/.*load average/load average/'), recordings in $out"
echo
echo "== 1. record rig/frames (2 cameras); CPU = recorder user+sys s per recorded s"
printf "%-22s %-5s %7s %8s %6s %8s %7s %9s\n" case comp sent recorded lost "MB/s" CPU "ratio"
longest=""
for c in $cases; do
  IFS=: read -r ds fps secs <<< "$c"
  for comp in zstd lz4 none; do
    f="$out/d${ds}_f${fps}_${comp}.mcap"
    /usr/bin/time -f '%U %S %e' -o "$out/time.txt" \
      "$bin/neuroservo" record -o "$f" --topics rig/frames --compression "$comp" --domain $domain \
      > "$out/rec.log" 2>&1 &
    tpid=$!
    sleep 0.5
    rpid=$(pgrep -P $tpid)
    pub=$("$bin/bench_record" --downscale "$ds" --fps "$fps" --seconds "$secs" --domain $domain)
    kill -INT "$rpid"
    wait $tpid || true
    sent=$(sed 's/.*"sent":\([0-9]*\).*/\1/' <<< "$pub")
    recorded=$(sed -n 's/.*rig\/frames *\([0-9]*\) recorded.*/\1/p' "$out/rec.log")
    lost=$(sed -n 's/.*recorded, \([0-9]*\) lost.*/\1/p' "$out/rec.log"); lost=${lost:-0}
    read -r user sys _ < "$out/time.txt"
    bytes=$(stat -c %s "$f")
    ratio=$("$bin/neuroservo" info "$f" | sed -n 's/.*MB (\([0-9.]*\) %).*/\1 %/p')
    printf "%-22s %-5s %7s %8s %6s %8.1f %7.2f %9s\n" "${ds}x bin ${fps} fps ${secs} s" "$comp" "$sent" \
      "$recorded" "$lost" "$(echo "$bytes / $secs / 1000000" | bc -l)" \
      "$(echo "($user + $sys) / $secs" | bc -l)" "$ratio"
    if [[ "$comp" == zstd ]]; then
      keep="$f"
    else
      rm -f "$f"
    fi
  done
  zstd_files+=("$keep")
  longest=$keep
done
echo
echo "== 2. replay --rate 0 of each zstd recording to one subscriber (bench_dds frames-sub)"
for f in "${zstd_files[@]}"; do
  "$bin/bench_dds" --domain $domain frames-sub --topic rig/frames --seconds 900 > "$out/sub.json" 2>&1 &
  spid=$!
  line=$("$bin/neuroservo" replay "$f" --rate 0 --domain $domain --wait-readers 1 | tail -1)
  kill -INT $spid 2>/dev/null || true; wait $spid 2>/dev/null || true
  echo "$(basename "$f"): $line"
done
echo
echo "== 3. neuroservo info on $(basename "$longest") ($(du -h "$longest" | cut -f1))"
/usr/bin/time -f 'info: %e s wall, %M KB max RSS' "$bin/neuroservo" info "$longest" > /dev/null
