#!/usr/bin/python3
"""Draws the paper's Fig. 9 (the prediction error distribution) from the output of
`neuroservo eval control --module pfc_predict --out DIR`: one panel a horizon step t+j, the
histogram of r^ - r (um) of each SNN member given (and their mean, and the pfc_summary network's
mean when eval control had --summary), beside the best teacher member and holding the last value,
with mean and std in the legend.

Writes DIR/fig9.png. Needs python3-matplotlib (Debian); run with /usr/bin/python3.
"""
import argparse
import json
import os
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as e:  # pragma: no cover
    sys.exit(f"fig9.py: {e}: install python3-matplotlib (apt) and run with /usr/bin/python3")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir")
    a = ap.parse_args()
    with open(os.path.join(a.dir, "control_pfc_predict.json")) as f:
        j = json.load(f)
    preds = j["predictors"]
    q = j["horizon"]
    bin_um, rng = j["histogram"]["bin_um"], j["histogram"]["range_um"]
    teachers = [k for k in preds if k.startswith("teacher_member_")]
    best_teacher = min(teachers, key=lambda k: preds[k][0]["r_error_std_um"]) if teachers else None
    shown = [k for k in preds if k.startswith("snn_")] + ([best_teacher] if best_teacher else []) + ["hold_last"]
    fig, axes = plt.subplots(1, q, figsize=(5 * q, 4), squeeze=False)
    for s in range(q):
        ax = axes[0][s]
        for k in shown:
            st = preds[k][s]
            h = st["r_error_histogram"][1:-1]  # the out-of-range bins are counted, not drawn
            n = sum(st["r_error_histogram"])
            centres = [-rng + bin_um * (i + 0.5) for i in range(len(h))]
            ax.step(centres, [c / n / bin_um for c in h], where="mid",
                    label=f"{k}: {st['r_error_mean_um']:.1f} / {st['r_error_std_um']:.1f} um",
                    linewidth=1.6 if k.startswith("snn") else 1.0,
                    linestyle="-" if k.startswith("snn") else "--")
        ax.set_title(f"t+{s + 1}")
        ax.set_xlabel("r^ - r [um]")
        ax.set_ylabel("density [1/um]")
        ax.legend(fontsize=7, title="mean / std", title_fontsize=7)
    fig.suptitle(f"prediction error, {j['data']['sequences']} test sequences (seed {j['data']['seed']:.0f})")
    fig.tight_layout()
    out = os.path.join(a.dir, "fig9.png")
    fig.savefig(out, dpi=110)
    print(f"  wrote {out}")


if __name__ == "__main__":
    main()
