#!/usr/bin/python3
"""Sweeps the predictive-repulsion gain K_ar (eq. 17, K_ar = k·I) over closed-loop episodes and
picks k: for each k it writes a copy of the gains file with K_ar = k·I, runs
`neuroservo eval avoidance --perception features` on training scenarios (a seed other than the
evaluation's), and prints a table. The chosen k is the smallest one that has no collision, a goal
reach rate at least the baseline's, and a mean deepest intrusion (over episodes where either
controller intrudes) at most --target-ratio of the baseline's. Smallest, because K_ar multiplies
the error of the predicted distance: with vision the prediction is noisy, and a larger gain turns
that noise into drive. The default target 0.25 is half the issue's bound of 0.5, a margin for
vision and for scenarios not seen here.

  tools/tune/predictive_gain.py [--seed 1001] [--episodes 100] [--k 5,10,20,40,80]

Run from the repository root after building (build/release/bin/neuroservo). Prints the YAML
lines to paste into config/control/gains.yaml; it does not edit the file.
"""
import argparse
import json
import os
import re
import subprocess
import sys
import tempfile


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=1001, help="training scenario seed")
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--k", default="1.3,2.5,5,10,20,40,80,160", help="comma-separated gains [1/s]")
    ap.add_argument("--gains", default="config/control/gains.yaml")
    ap.add_argument("--cli", default="build/release/bin/neuroservo")
    ap.add_argument("--jobs", type=int, default=0)
    ap.add_argument("--target-ratio", type=float, default=0.25)
    a = ap.parse_args()
    try:
        ks = [float(k) for k in a.k.split(",")]
    except ValueError:
        sys.exit(f"predictive_gain.py: --k: expected comma-separated numbers, got '{a.k}'")
    if not os.path.exists(a.cli):
        sys.exit(f"predictive_gain.py: {a.cli} not found: build first (scripts/test) or pass --cli")
    with open(a.gains) as f:
        text = f.read()
    m = re.search(r"predictive:\n  K_ar:\n(    - \[.*\]\n){3}", text)
    if not m:
        sys.exit(f"predictive_gain.py: {a.gains}: no 'predictive: K_ar:' block of 3 rows")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in ks:
            block = (f"predictive:\n  K_ar:\n    - [{k}, 0, 0]\n    - [0, {k}, 0]\n"
                     f"    - [0, 0, {k}]\n")
            g = os.path.join(tmp, f"gains_{k}.yaml")
            with open(g, "w") as f:
                f.write(text[:m.start()] + block + text[m.end():])
            out = os.path.join(tmp, f"eval_{k}")
            cmd = [a.cli, "eval", "avoidance", "--perception", "features", "--seed", str(a.seed),
                   "--episodes", str(a.episodes), "--gains", g, "--out", out, "--no-traces",
                   "--jobs", str(a.jobs)]
            r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            if r.returncode != 0:
                sys.exit(f"predictive_gain.py: {' '.join(cmd)} failed:\n{r.stderr}")
            with open(os.path.join(out, "summary.json")) as f:
                s = json.load(f)
            p, b, c = s["controllers"]["predictive"], s["controllers"]["baseline"], s["comparison"]
            rows.append((k, p, b, c))
            print(f"k {k:7.2f}: predictive mean deepest intrusion {p['mean_deepest_intrusion_um']:6.1f} um, "
                  f"ratio to baseline {c['ratio_predictive_to_baseline']:.3f}, collisions "
                  f"{p['episodes_with_collision']}, goal reached {p['goals_reached']}/{p['episodes']} "
                  f"(baseline {b['goals_reached']}), mean steps to goal {p['mean_steps_to_goal']:.1f} "
                  f"(baseline {b['mean_steps_to_goal']:.1f})", flush=True)
    ok = [r for r in sorted(rows, key=lambda r: r[0])
          if r[1]["episodes_with_collision"] == 0 and r[1]["goals_reached"] >= r[2]["goals_reached"]
          and r[3]["ratio_predictive_to_baseline"] is not None
          and r[3]["ratio_predictive_to_baseline"] <= a.target_ratio]
    if not ok:
        sys.exit("predictive_gain.py: no gain met the criteria (0 collisions, goal reach >= "
                 f"baseline, ratio <= {a.target_ratio}): try larger --k values")
    k, p, b, c = ok[0]
    print(f"\nchosen k = {k} (seed {a.seed}, {a.episodes} episodes): mean deepest intrusion "
          f"{p['mean_deepest_intrusion_um']:.1f} um vs baseline {b['mean_deepest_intrusion_um']:.1f} um")
    print(f"predictive:\n  K_ar:\n    - [{k}, 0, 0]\n    - [0, {k}, 0]\n    - [0, 0, {k}]")


if __name__ == "__main__":
    main()
