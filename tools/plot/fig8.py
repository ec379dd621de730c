#!/usr/bin/python3
"""Draws the paper's Fig. 8 (the cerebellum alone, from random intrusion states) from the output of
`neuroservo eval control --module cerebellum --out DIR`:

  (a) the paths of s = p_b* - p_a* in 3-D for a few episodes, the SNN's (solid) beside the
      teacher's (dashed), with the start marked;
  (b) r over the steps for the same episodes, with s_T;
  (c) the share of episodes still inside s_T at each step, SNN and teacher.

Writes DIR/fig8.png. Needs python3-matplotlib (Debian); run with /usr/bin/python3.
"""
import argparse
import csv
import json
import os
import sys
from collections import defaultdict

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as e:  # pragma: no cover
    sys.exit(f"fig8.py: {e}: install python3-matplotlib (apt) and run with /usr/bin/python3")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir")
    ap.add_argument("--episodes", type=int, default=6, help="episodes drawn in (a) and (b)")
    a = ap.parse_args()
    with open(os.path.join(a.dir, "control_cerebellum.json")) as f:
        summary = json.load(f)
    s_T = summary["setup"]["s_T_um"]
    paths = defaultdict(list)  # (episode, backend) -> [(x, y, z, r)]
    with open(os.path.join(a.dir, "cerebellum_paths.csv")) as f:
        for row in csv.DictReader(f):
            paths[(int(row["episode"]), row["backend"])].append(
                (float(row["s_x"]), float(row["s_y"]), float(row["s_z"]), float(row["r"])))
    episodes = sorted({e for e, _ in paths})
    fig = plt.figure(figsize=(15, 4.8))
    ax3 = fig.add_subplot(1, 3, 1, projection="3d")
    axr = fig.add_subplot(1, 3, 2)
    axs = fig.add_subplot(1, 3, 3)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, e in enumerate(episodes[: a.episodes]):
        c = colours[i % len(colours)]
        for backend, style in (("snn", "-"), ("teacher", "--")):
            p = paths[(e, backend)]
            ax3.plot([q[0] for q in p], [q[1] for q in p], [q[2] for q in p], style, color=c)
            axr.plot([q[3] for q in p], style, color=c)
        p0 = paths[(e, "snn")][0]
        ax3.scatter([p0[0]], [p0[1]], [p0[2]], color=c, s=12)
    axr.axhline(s_T, color="k", lw=0.8)
    ax3.set_title("(a) s along the reaction [um]\nsolid: SNN, dashed: teacher")
    axr.set_title("(b) r over the steps (line: s_T)")
    axr.set_xlabel("step")
    axr.set_ylabel("r [um]")
    steps = max(len(v) for v in paths.values())
    for backend, style in (("snn", "-"), ("teacher", "--")):
        inside = []
        for t in range(steps):
            n = sum(1 for e in episodes if paths[(e, backend)][t][3] < s_T - 0.5)
            inside.append(100.0 * n / len(episodes))
        axs.plot(inside, style, color="k", label=backend)
    axs.set_title(f"(c) share still inside s_T ({len(episodes)} episodes)")
    axs.set_xlabel("step")
    axs.set_ylabel("%")
    axs.legend()
    fig.tight_layout()
    out = os.path.join(a.dir, "fig8.png")
    fig.savefig(out, dpi=110)
    print("wrote", out)


if __name__ == "__main__":
    main()
