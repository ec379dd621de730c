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
#        COMPRESSIONS (default "zstd lz4 none"), REPLAY (default 1; 0 skips part 2),
#        REC_ARGS (more options of neuroservo record, e.g. "--queue-mb 4000"),
#        OUT (folder for the recordings, default a temporary one; needs up to ~40 GB for the default),
#        NEUROSERVO_DOMAIN_ID (the DDS domain; default one in 200-229 at random),
#        NEUROSERVO_DDS_PROFILES (profiles file of the publisher and the recorder, e.g. to try
#        another frames history depth; default the home's deploy/fastdds/profiles.xml)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$root/build/release}
bin=$build/bin
cases=${CASES:-"1:15:60 1:30:60 4:20:600"}
compressions=${COMPRESSIONS:-"zstd lz4 none"}
domain=${NEUROSERVO_DOMAIN_ID:-$((200 + RANDOM % 30))}
out=${OUT:-$(mktemp -d)}
mkdir -p "$out"
export NEUROSERVO_DDS_PARTICIPANT=loopback
# Only this domain's shared-memory port files: other sessions' domains are left alone.
source "$root/bench/recording/shm.sh"
trap 'clean_domain_shm "$domain"' EXIT
profiles=${NEUROSERVO_DDS_PROFILES:-$root/deploy/fastdds/profiles.xml}
depth=$(/usr/bin/python3 -c '
import re, sys
s = open(sys.argv[1]).read()
m = re.search(r"<data_writer profile_name=\"frames\">.*?<depth>(\d+)</depth>", s, re.S)
print(m.group(1) if m else "?")' "$profiles")
echo "machine: $(nproc) cores, $(uptime | sed 's/.*load average/load average/'), recordings in $out"
echo "DDS domain $domain, profiles $profiles (frames writer history keep-last $depth)"
echo
echo "== 1. record rig/frames (2 cameras); CPU = recorder user+sys s per recorded s"
printf "%-22s %-5s %7s %5s %8s %6s %8s %7s %9s %6s  %s\n" case comp sent late recorded lost "MB/s" CPU "ratio" peak load
# late: steps the publisher could not send in their slot; peak: most samples waiting in the
# recorder's queue for its writer thread; load: the 1-minute load average at the case's end.
longest=""
for c in $cases; do
  IFS=: read -r ds fps secs <<< "$c"
  for comp in $compressions; do
    f="$out/d${ds}_f${fps}_${comp}.mcap"
    /usr/bin/time -f '%U %S %e' -o "$out/time.txt" \
      "$bin/neuroservo" record -o "$f" --topics rig/frames --compression "$comp" --domain $domain ${REC_ARGS:-} \
      > "$out/rec.log" 2>&1 &
    tpid=$!
    rpid=""
    until [[ -n $rpid ]]; do sleep 0.1; rpid=$(pgrep -P $tpid || true); done  # time's child
    until grep -q "record: recording" "$out/rec.log"; do sleep 0.1; done
    pub=$("$bin/bench_record" --downscale "$ds" --fps "$fps" --seconds "$secs" --domain $domain)
    kill -INT "$rpid"
    wait $tpid || true
    l1=$(uptime | sed 's/.*load average: \([0-9.]*\).*/\1/')
    sent=$(sed 's/.*"sent":\([0-9]*\).*/\1/' <<< "$pub")
    late=$(sed 's/.*"late":\([0-9]*\).*/\1/' <<< "$pub")
    peak=$(sed -n 's/.*queue peak \([0-9]*\).*/\1/p' "$out/rec.log")
    recorded=$(sed -n 's/.*rig\/frames *\([0-9]*\) recorded.*/\1/p' "$out/rec.log")
    lost=$(sed -n 's/.*recorded, \([0-9]*\) lost.*/\1/p' "$out/rec.log"); lost=${lost:-0}
    read -r user sys _ < "$out/time.txt"
    bytes=$(stat -c %s "$f")
    ratio=$("$bin/neuroservo" info "$f" | sed -n 's/.*MB (\([0-9.]*\) %).*/\1 %/p')
    printf "%-22s %-5s %7s %5s %8s %6s %8.1f %7.2f %9s %6s  %s\n" "${ds}x bin ${fps} fps ${secs} s" "$comp" \
      "$sent" "$late" "$recorded" "$lost" "$(echo "$bytes / $secs / 1000000" | bc -l)" \
      "$(echo "($user + $sys) / $secs" | bc -l)" "$ratio" "$peak" "$l1"
    cleanup
    if [[ "$comp" == "${compressions%% *}" ]]; then
      keep="$f"
    else
      rm -f "$f"
    fi
  done
  zstd_files+=("$keep")
  longest=$keep
done
[[ ${REPLAY:-1} == 0 ]] && zstd_files=()
echo
echo "== 2. replay --rate 0 of each ${compressions%% *} recording to one subscriber (bench_dds frames-sub)"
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
