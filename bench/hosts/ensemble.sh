#!/usr/bin/env bash
# The prediction ensemble over two hosts (issue 14, docs/hosts.md), as root on one machine with
# network namespaces (scripts/hosts), participant lan (UDPv4 only):
#  1. The teacher loop of deploy/hosts/two_hosts.yaml with N = MEMBERS (default 1 5 10)
#     pfc_predict members, members 0..ceil(N/2)-1 on h1 and the rest on h2, pfc_summary expecting
#     N (launch files from bench/hosts/ensemble_layout.py), lockstep, the teacher rig's seed and
#     scenario: goal reached, steps, step time p50/p99 (the episode monitor's, from the rig's
#     stamps), and from a recording (`neuroservo record` in h2: rig/truth, vh/distance,
#     pfc/prediction, pfc/prediction/member; bench/hosts/ensemble_read.py): the error of the
#     summary's one-step prediction s̄_{k+1} against the truth's s of step k+1 and against vh's
#     measured s of step k+1, the mean σ_1 (σ of the one-step prediction), and the steps whose
#     summary went out at pfc_summary's deadline (0.2 s after the first member). RUNS runs each
#     (runs outermost, the order of N reversed every other run).
#  2. Live: N = LIVE_MEMBERS (default 10) members started by hand, half in each namespace, the
#     summary expecting N, and the task's tau_max at LIVE_TAU_MAX (default 250, the teacher's
#     2000: a slower, longer episode, so the schedule fits in it). From step 0 on, every
#     KILL_EVERY_S (default 2.5) seconds one member is SIGKILLed (N-1 down to 1; member 0 stays),
#     then every KILL_EVERY_S seconds one is started again (1 up to N-1). Per step: the summary's
#     member count and σ_1, the steps without a summary (no pfc/prediction, or one with 0
#     members), the steps at the deadline, and pfc_plan's own count of steps planned without
#     prediction.
# Usage: sudo bench/hosts/ensemble.sh [BUILD_DIR]  (default build/release)
# env: MEMBERS (empty: skip part 1), RUNS (default 2), LIVE=0 (skip part 2), LIVE_MEMBERS, LIVE_TAU_MAX, KILL_EVERY_S, DOMAIN (default 226), KEEP=DIR (keep
# the recordings, per-step CSVs and logs there). Uses namespaces be-h1, be-h2 on bridge bebr and
# removes them at the end.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$root/build/release}
bin=$build/bin
members_list=${MEMBERS:-1 5 10}
live_n=${LIVE_MEMBERS:-10}
live_tau=${LIVE_TAU_MAX:-250}
runs=${RUNS:-2}
kill_every=${KILL_EVERY_S:-2.5}
domain=${DOMAIN:-226}
hosts=("$root/scripts/hosts")
opts=(--prefix be- --bridge bebr)
out=$(mktemp -d)
keep=${KEEP:-}
topics=(rig/truth vh/distance pfc/prediction pfc/prediction/member)
declare -A member_pid=()
echo "$(uptime | sed 's/.*load average/load average/')"
rec_pid=""
cleanup() {
  for p in "${member_pid[@]}" $rec_pid; do kill -9 "$p" 2> /dev/null || true; done
  "${hosts[@]}" down "${opts[@]}" > /dev/null 2>&1 || true
  if [[ -n $keep ]]; then mkdir -p "$keep" && cp -r "$out"/. "$keep"/; fi
  rm -rf "$out"
}
trap cleanup EXIT
[[ -x $bin/neuroservo ]] || { echo "ensemble.sh: no $bin/neuroservo (build first)" >&2; exit 2; }
echo "machine: $(nproc) cores, $(uptime | sed 's/.*load average/load average/')"
"${hosts[@]}" up 2 "${opts[@]}"

summary() { grep -o 'episode summary: .*' "$1" | sed 's/episode summary: //'; }
# record DIR: the recorder in h2, from before the launch (the rig waits for it: --truth-readers 2)
record_start() {
  ip netns exec be-h2 "$bin/neuroservo" record -o "$1/run.mcap" --compression none \
    --topics "${topics[@]}" --domain $domain --dds-participant lan > "$1/record.log" 2>&1 &
  rec_pid=$!
}
record_stop() { kill -INT $rec_pid; wait $rec_pid || true; rec_pid=""; }
# member H M DIR: member M started by hand in host H
member() {
  NEUROSERVO_DDS_PARTICIPANT=lan ip netns exec "be-$1" "$bin/neuroservo-pfc_predict" \
    --config "$root/deploy/config/teacher/pfc_predict.yaml" --member "$2" --domain $domain \
    >> "$3/member_$2.log" 2>&1 &
  member_pid[$2]=$!
}
planned() { grep -o 'planned [0-9]* steps ([0-9]* without prediction' "$1/logs/pfc_plan.log" || echo "pfc_plan: no count"; }

echo
echo "== 1. the teacher loop over two hosts, N members (lockstep, scenario seed 1 episode 0)"
printf "%-4s %-4s %-6s %-6s %-8s %-8s %-9s %-10s %-10s %-9s %-9s %-8s %s\n" N run goal steps p50_ms p99_ms \
  sigma1_um err_truth err_vh no_summ deadline members "pfc_plan"
# Runs outermost, the order of N reversed every other run, so a load that drifts during the bench
# does not fall on one N only.
for r in $(seq "$runs"); do
  order=$members_list
  ((r % 2 == 0)) && order=$(printf '%s\n' $members_list | tac | tr '\n' ' ')
  for n in $order; do
  d=$out/n$n-$r
  mkdir -p "$d"
  /usr/bin/python3 "$root/bench/hosts/ensemble_layout.py" --root "$root" --out "$d" --members "$n" --truth-readers 2
  record_start "$d"
  sleep 1
  "$bin/neuroservo" launch "$d/ensemble.yaml" --hosts netns --netns-prefix be- --domain $domain \
    --quiet --log-dir "$d/logs" > "$d/launch.log" 2>&1 || true
  record_stop
  summary "$d/logs/episode_monitor.log" > "$d/monitor.json" || echo '{}' > "$d/monitor.json"
  /usr/bin/python3 "$root/bench/hosts/ensemble_read.py" "$d/run.mcap" --steps-out "$d/steps.csv" > "$d/read.json"
  /usr/bin/python3 - "$d" "$n" "$r" "$(planned "$d")" <<'EOF'
import json, sys
d, n, run, plan = sys.argv[1:]
m = json.load(open(f"{d}/monitor.json")); r = json.load(open(f"{d}/read.json"))
f = lambda x, k="mean": f"{x[k]:.1f}" if x.get("n") else "-"
common = max(r["by_members"].items(), key=lambda kv: kv[1]["steps"])[0]
print(f"{n:<4} {run:<4} {str(m.get('goal_reached')):<6} {m.get('steps', '-'):<6} {m.get('step_ms_p50', 0):<8.1f} "
      f"{m.get('step_ms_p99', 0):<8.1f} {f(r['sigma1']):<9} {f(r['err_truth']):<10} {f(r['err_vh']):<10} "
      f"{r['steps_without_summary'] + r['steps_with_0_members']:<9} {r['steps_at_deadline']:<9} {common:<8} {plan}")
EOF
done; done
echo "$(uptime | sed 's/.*load average/load average/')"

[[ ${LIVE:-1} == 0 ]] && exit 0
echo
echo "== 2. live: $live_n members by hand (h1: 0..$(((live_n + 1) / 2 - 1)), h2: the rest), tau_max $live_tau;"
echo "   one SIGKILLed every $kill_every s from step 0 ($((live_n - 1)) down to 1), then restarted (1 up to $((live_n - 1)))"
d=$out/live
mkdir -p "$d"
/usr/bin/python3 "$root/bench/hosts/ensemble_layout.py" --root "$root" --out "$d" --members "$live_n" \
  --members-by-hand --truth-readers 2 --tau-max "$live_tau" --max-steps 2000
host_of() { (($1 < (live_n + 1) / 2)) && echo h1 || echo h2; }
for ((m = 0; m < live_n; m++)); do member "$(host_of $m)" $m "$d"; done
record_start "$d"
sleep 1
"$bin/neuroservo" launch "$d/ensemble.yaml" --hosts netns --netns-prefix be- --domain $domain \
  --quiet --log-dir "$d/logs" > "$d/launch.log" 2>&1 &
launch_pid=$!
# Step 0: pfc_summary's first membership line that heard a member ("(heard 0, ...").
until grep -q 'members: .*(heard [0-9]' "$d/logs/pfc_summary.log" 2> /dev/null; do
  kill -0 $launch_pid 2> /dev/null || break
  sleep 0.1
done
t0=$(date +%s.%N)
events=()
note() { events+=("$(printf '%.2f' "$(echo "$(date +%s.%N) - $t0" | bc)") s: $*"); }
for ((m = live_n - 1; m >= 1; m--)); do
  sleep "$kill_every"
  kill -0 $launch_pid 2> /dev/null || break
  kill -9 "${member_pid[$m]}"; wait "${member_pid[$m]}" 2> /dev/null || true
  unset "member_pid[$m]"
  note "SIGKILL member $m"
done
for ((m = 1; m < live_n; m++)); do
  sleep "$kill_every"
  kill -0 $launch_pid 2> /dev/null || break
  member "$(host_of $m)" $m "$d"
  note "started member $m"
done
wait $launch_pid || true
record_stop
printf '%s\n' "${events[@]}" > "$d/events.txt"
cat "$d/events.txt"
summary "$d/logs/episode_monitor.log" > "$d/monitor.json" || echo '{}' > "$d/monitor.json"
echo "monitor: $(cat "$d/monitor.json")"
echo "pfc_plan: $(planned "$d")"
grep -h 'members: ' "$d/logs/pfc_summary.log" | sed 's/.*\] //' | uniq > "$d/membership.txt" || true
echo "pfc_summary membership lines: $(wc -l < "$d/membership.txt")"
/usr/bin/python3 "$root/bench/hosts/ensemble_read.py" "$d/run.mcap" --steps-out "$d/steps.csv" > "$d/read.json"
/usr/bin/python3 - "$d" <<'EOF'
import json, sys
r = json.load(open(f"{sys.argv[1]}/read.json"))
print(f"steps {r['steps']} ({r['first_step']}..{r['last_step']}), rig/truth steps missing from the recording "
      f"{r['missing_truth_steps']}; steps without a summary {r['steps_without_summary']}, with 0 members "
      f"{r['steps_with_0_members']}, answered more than once {r['steps_repeated_summary']}, at the deadline "
      f"{r['steps_at_deadline']}")
f = lambda x, k: f"{x[k]:.1f}" if x.get("n") else "-"
for part, title in (("by_members", "all steps"), ("by_members_dropping", "members dropping"),
                    ("by_members_back", "members coming back")):
    print(f"-- {title}")
    print(f"{'members':<8} {'steps':<6} {'deadline':<9} {'sigma1_mean_um':<15} {'sigma1_p50':<11} {'err_truth_mean':<15} {'step_ms_p50':<12} {'step_ms_p99'}")
    for n, b in sorted(r[part].items(), key=lambda kv: int(kv[0])):
        print(f"{n:<8} {b['steps']:<6} {b['at_deadline']:<9} {f(b['sigma1'], 'mean'):<15} {f(b['sigma1'], 'p50'):<11} "
              f"{f(b['err_truth'], 'mean'):<15} {f(b['step_ms'], 'p50'):<12} {f(b['step_ms'], 'p99')}")
EOF
for p in "${member_pid[@]}"; do kill -INT "$p" 2> /dev/null || true; done
for p in "${member_pid[@]}"; do wait "$p" 2> /dev/null || true; done
member_pid=()
echo "$(uptime | sed 's/.*load average/load average/')"
