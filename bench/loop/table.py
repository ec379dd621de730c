#!/usr/bin/python3
"""Markdown tables of `neuroservo bench loop` runs side by side (docs/latency.md):
    bench/loop/table.py RUN_DIR [RUN_DIR ...]     (each holding the run's summary.json)
One column per run: per hop and end to end p50 / p99 / max [ms], the end-to-end split, the
commands that missed their period, each executable's CPU time per rig frame and the load."""
import json
import os
import sys


def f(x, p=1):
    return "-" if x is None else f"{x:.{p}f}"


def main(dirs):
    runs = [(os.path.basename(os.path.normpath(d)), json.load(open(os.path.join(d, "summary.json"))))
            for d in dirs]
    head = "| | " + " | ".join(f"{n} ({s['backends']})" for n, s in runs) + " |"
    sep = "| --- |" + " --- |" * len(runs)
    print("p50 / p99 / max [ms]; DDS p50 of the upstream sample in brackets\n")
    print(head)
    print(sep)
    for i, h in enumerate(runs[0][1]["hops"]):
        cells = []
        for _, s in runs:
            x = s["hops"][i]
            cells.append(f"{f(x['p50_ms'])} / {f(x['p99_ms'])} / {f(x['max_ms'])} "
                         f"({f(x['dds_of_upstream']['p50_ms'], 2)})")
        print(f"| {h['node']}: {h['from']} → {h['to']} | " + " | ".join(cells) + " |")
    cells = [f"**{f(s['end_to_end']['p50_ms'])} / {f(s['end_to_end']['p99_ms'])} / "
             f"{f(s['end_to_end']['max_ms'])}**" for _, s in runs]
    print("| **end to end: rig/frames → gateway/command** | " + " | ".join(cells) + " |")
    cells = []
    for _, s in runs:
        x = s["end_to_end"].get("less_publishing")
        cells.append("-" if x is None else f"{f(x['p50_ms'])} / {f(x['p99_ms'])} / {f(x['max_ms'])}")
    print("| end to end less publishing (rig: rendering) | " + " | ".join(cells) + " |")
    def pct(s, k):
        v = s["end_to_end"]["split"][k]
        return "-" if v is None else f"{100 * v:.1f} %"
    for k, name in (("publish_share", "publishing (rig: rendering)"), ("dds_share", "DDS"),
                    ("node_share", "nodes")):
        print(f"| share of end to end: {name} | " + " | ".join(pct(s, k) for _, s in runs) + " |")
    print("| critical-path hops the bench took after the node published | " + " | ".join(
        f"{s['end_to_end']['split']['hops_where_the_bench_took_the_input_after_the_node_published']}"
        f" / {s['end_to_end']['split']['hops_on_paths']}" for _, s in runs) + " |")
    print("| commands missed their period (late + none) of steps | " + " | ".join(
        f"{c['missed_period']} ({c['late']} + {c['none']}) / {c['expected']}"
        for c in (s["commands"] for _, s in runs)) + " |")
    print("| safe stops | " + " | ".join(str(s["commands"]["safe_stop"]) for _, s in runs) + " |")
    exes = sorted({e for _, s in runs for e in s.get("cpu_per_step", {})})
    for e in exes:
        print(f"| CPU ms per rig frame: {e.replace('neuroservo-', '')} | " + " | ".join(
            f(s.get("cpu_per_step", {}).get(e, {}).get("cpu_ms_per_step"), 2) for _, s in runs) + " |")
    print("| load average 1 min: start / mean / end | " + " | ".join(
        f"{f(l['start'], 1)} / {f(l['mean'], 1)} / {f(l['end'], 1)}"
        for l in (s["load_average_1min"] for _, s in runs)) + " |")


if __name__ == "__main__":
    if len(sys.argv) < 2 or sys.argv[1] in ("-h", "--help"):
        print(__doc__)
        sys.exit(0 if len(sys.argv) >= 2 else 2)
    main(sys.argv[1:])
