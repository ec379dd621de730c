#!/usr/bin/python3
"""Draws the paper's Fig. 7 (VH's error distributions) and Fig. 10 (firing rate per layer) from
the output of `neuroservo eval perception --module vh --out DIR`: one panel each for the errors
of r (um), theta and phi (rad) of the SNN beside the classical teacher on the same samples, the
histogram with its Gaussian fit (mean, std in the legend; angles only where the truth has a
direction, r > 0), and r^ against r.

Writes DIR/fig7_vh.png and DIR/fig10_vh.png. Needs python3-matplotlib and python3-numpy
(Debian); run with /usr/bin/python3.
"""
import argparse
import csv
import json
import math
import os
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
except ImportError as e:  # pragma: no cover
    sys.exit(f"fig7.py: {e}: install python3-matplotlib (apt) and run with /usr/bin/python3")


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir")
    a = ap.parse_args()
    with open(os.path.join(a.dir, "perception_vh.json")) as f:
        j = json.load(f)
    rows = list(csv.DictReader(open(os.path.join(a.dir, "vh_errors.csv"))))
    col = lambda k: np.array([float(r[k]) for r in rows])
    r, th, ph = col("r"), col("theta"), col("phi")
    has_dir = r > 0
    errs = {
        "snn": {"r": col("snn_r") - r, "theta": wrap(col("snn_theta") - th)[has_dir],
                "phi": (col("snn_phi") - ph)[has_dir]},
        "teacher": {"r": col("teacher_r") - r, "theta": wrap(col("teacher_theta") - th)[has_dir],
                    "phi": (col("teacher_phi") - ph)[has_dir]},
    }
    fig, ax = plt.subplots(1, 4, figsize=(18, 4.2))
    for k, (name, unit) in enumerate([("r", "um"), ("theta", "rad"), ("phi", "rad")]):
        e = errs["snn"][name]
        e = e[np.isfinite(e)]
        lim = max(4 * e.std(), 1e-9)
        bins = np.linspace(-lim, lim, 81)
        for who, color in (("snn", "C0"), ("teacher", "C1")):
            v = errs[who][name]
            v = v[np.isfinite(v)]
            mu, sd = v.mean(), v.std()
            ax[k].hist(np.clip(v, -lim, lim), bins=bins, density=True, alpha=0.5, color=color,
                       label=f"{who}: mean {mu:.3g}, std {sd:.3g}")
            if sd > 0:
                xs = np.linspace(-lim, lim, 400)
                ax[k].plot(xs, np.exp(-0.5 * ((xs - mu) / sd) ** 2) / (sd * math.sqrt(2 * math.pi)),
                           color=color)
        ax[k].set_xlabel(f"{name} error ({unit})")
        ax[k].set_ylabel("density")
        ax[k].legend(fontsize=8)
    ax[3].scatter(r, col("snn_r"), s=2, label="snn")
    ax[3].plot([0, r.max()], [0, r.max()], color="k", lw=0.8)
    ax[3].set_xlabel("true r (um)")
    ax[3].set_ylabel("estimated r (um)")
    ax[3].set_title(f"R2 snn {j['snn']['r_R2']:.4f}")
    fig.suptitle(f"VH on {j['data']['samples']} test samples (seed {j['data']['seed']:.0f}), "
                 f"{j['network']['name']}, T = {j['network']['T']}")
    fig.tight_layout()
    fig.savefig(os.path.join(a.dir, "fig7_vh.png"), dpi=110)

    layers = j["layers"]
    fig, ax = plt.subplots(1, 2, figsize=(11, 3.8))
    names = [l["layer"] for l in layers]
    ax[0].bar(names, [100 * l["firing_rate"] for l in layers])
    ax[0].set_ylabel("firing rate (%)")
    ax[1].bar(names, [l["synops_per_window"] for l in layers], label="synaptic operations done")
    ax[1].bar(names, [l["cost_model_per_window"] for l in layers], fill=False, label="dense cost (eqs. 5-6)")
    ax[1].set_yscale("log")
    ax[1].set_ylabel("operations per window")
    ax[1].legend(fontsize=8)
    fig.suptitle("VH layers (Fig. 10)")
    fig.tight_layout()
    fig.savefig(os.path.join(a.dir, "fig10_vh.png"), dpi=110)


if __name__ == "__main__":
    main()
