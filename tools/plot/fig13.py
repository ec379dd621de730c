#!/usr/bin/python3
"""Draws the paper's Fig. 13 (one full run) from the output of `neuroservo eval avoidance --out DIR`:

  (a) the distance r: the truth, VH's estimate and the ensemble summary's prediction for the next
      step with its ±σ band, with s_T;
  (b) the size of the planner's parts, |τ_p1| (attraction), |τ_p2| (predictive repulsion) and the
      cerebellum's |τ_r| (reactive), in µm/s;
  (c) the published drive per channel (a's and b's translations in µm/s, the four rotations in
      rad/s on the right axis);
  (d) with the run's spikes (`eval avoidance --spikes`: traces/episode_EEEE_predictive_spikes.csv),
      a raster of each region's output layer over the run: V1's global stage, VH, member 0, the
      summary, the planner's attraction subnetwork and the cerebellum (a dot per spike at step
      k + t/T of its window).

Episode: --episode E (default: summary.json's fig13_episode, chosen by `eval avoidance`: of the
predictive controller's episodes that came inside s_T, the one whose deepest intrusion is the
median; else its first episode). Needs python3-matplotlib (Debian);
reads summary.json and traces/episode_EEEE_predictive.csv.
"""
import argparse
import os
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from avoidance_dir import read_summary, read_trace
except ImportError as e:  # pragma: no cover
    sys.exit(f"fig13.py: {e}: install python3-matplotlib (apt) and run with /usr/bin/python3")

# τ's SPEC order: a trans x, y, z; b trans x, y, z; a yaw, pitch; b yaw, pitch.
CHANNELS = ["a x", "a y", "a z", "b x", "b y", "b z", "a yaw", "a pitch", "b yaw", "b pitch"]


TRACE_COLUMNS = ["k", "r_um", "r_est_um", "r_pred_um", "sigma_pred_um", "tau_attraction",
                 "tau_predictive", "tau_reactive"] + [f"tau_{i}" for i in range(10)]


# Fig. 13's rasters: one network run per region (regions/spikes.hpp names them).
RASTERS = ["v1/global", "vh", "pfc_predict/m0", "pfc_summary", "pfc_plan/attraction", "cerebellum"]


def read_spikes(path):
    """{network: (x, neuron, neurons)} for the RASTERS networks, x = k + t / T."""
    import csv
    xs = {n: ([], [], 0) for n in RASTERS}
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            n = r["network"]
            if n in xs:
                x, y, _ = xs[n]
                x.append(int(r["k"]) + int(r["t"]) / int(r["T"]))
                y.append(int(r["neuron"]))
                xs[n] = (x, y, int(r["neurons"]))
    return xs


def pick_episode(summary):
    # The rule lives in one place, evaluation::fig13_episode (C++), which wrote this field.
    e = summary.get("fig13_episode")
    if e is None:
        sys.exit("fig13.py: summary.json has no fig13_episode (no predictive runs, or written by "
                 "an older neuroservo): pass --episode")
    return e


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir", help="output directory of `neuroservo eval avoidance`")
    ap.add_argument("--episode", type=int, help="episode to draw (default: see above)")
    ap.add_argument("--out", help="figure file (default: DIR/fig13.png)")
    a = ap.parse_args()
    summary = read_summary(a.dir, "fig13.py")
    e = a.episode if a.episode is not None else pick_episode(summary)
    path = os.path.join(a.dir, "traces", f"episode_{e:04d}_predictive.csv")
    if not os.path.exists(path):
        sys.exit(f"fig13.py: {path} missing (no predictive run of episode {e}, or --no-traces)")
    t = read_trace(path, TRACE_COLUMNS, "fig13.py")
    s_T = summary["config"]["s_T_um"]
    cfg = summary["config"]
    backends = ", ".join(f"{r} {cfg.get(r + '_backend', '?')}"
                         for r in ("v1", "vh", "pfc_predict", "pfc_summary", "pfc_plan", "cerebellum"))

    spikes_path = os.path.join(a.dir, "traces", f"episode_{e:04d}_predictive_spikes.csv")
    rasters = read_spikes(spikes_path) if os.path.exists(spikes_path) else None
    fig = plt.figure(figsize=(11, 17 if rasters else 11))
    grid = fig.add_gridspec(5 if rasters else 3, 3, height_ratios=[1, 1, 1, 0.8, 0.8][:5 if rasters else 3])
    ax_a = fig.add_subplot(grid[0, :])
    ax_b = fig.add_subplot(grid[1, :], sharex=ax_a)
    ax_c = fig.add_subplot(grid[2, :], sharex=ax_a)
    if rasters:
        for i, n in enumerate(RASTERS):
            ax = fig.add_subplot(grid[3 + i // 3, i % 3], sharex=ax_a)
            x, y, neurons = rasters[n]
            ax.scatter(x, y, s=0.3, marker=".", color="black", linewidths=0)
            ax.set(title=f"(d) {n}: output layer", ylabel=f"neuron (of {neurons})" if neurons else "neuron",
                   xlabel="step + t/T")
            if not x:
                ax.text(0.5, 0.5, "no spikes recorded", transform=ax.transAxes, ha="center")
    k = t["k"]
    ax_a.plot(k, t["r_um"], color="black", label="r, truth")
    ax_a.plot(k, t["r_est_um"], color="tab:green", label="r, VH's estimate")
    # The prediction made at step k is for step k + 1: drawn there.
    ax_a.plot(k + 1, t["r_pred_um"], color="tab:red", label="r̄ of t+1, predicted a step before")
    ax_a.fill_between(k + 1, t["r_pred_um"] - t["sigma_pred_um"], t["r_pred_um"] + t["sigma_pred_um"],
                      color="tab:red", alpha=0.2, label="± σ")
    ax_a.axhline(s_T, color="grey", linewidth=0.8, label="s_T")
    ax_a.set(ylabel="r [µm]", title="(a) distance: truth, estimate, prediction")
    ax_b.plot(k, t["tau_attraction"], label="|τ_p1| attraction")
    ax_b.plot(k, t["tau_predictive"], label="|τ_p2| predictive repulsion")
    ax_b.plot(k, t["tau_reactive"], label="|τ_r| cerebellum")
    ax_b.set_yscale("symlog", linthresh=100.0)  # eq. 16 asks up to ~35 tau_max far from the goal
    ax_b.set(ylabel="µm/s (log above 100)", title="(b) the parts of the command, before saturation")
    for i in range(6):
        ax_c.plot(k, t[f"tau_{i}"], linewidth=0.9, label=CHANNELS[i])
    ax_c.set(xlabel="step (50 ms)", ylabel="translation [µm/s]", title="(c) published drive per channel")
    ax_r = ax_c.twinx()
    for i in range(6, 10):
        ax_r.plot(k, t[f"tau_{i}"], linewidth=0.9, linestyle="--", label=CHANNELS[i])
    ax_r.set_ylabel("rotation [rad/s]")
    for ax in (ax_a, ax_b, ax_c):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    ax_r.legend(fontsize=8, loc="lower right")
    run = next(r for r in summary["runs"] if r["episode"] == e and r["controller"] == "predictive")
    fig.suptitle(f"One full run: episode {e} (seed {summary['seed']}, perception "
                 f"{summary['perception']}; {backends}); min r {run['r_min_um']:.0f} µm, goal "
                 f"{'reached' if run['goal_reached'] else 'not reached'}", fontsize=9)
    fig.tight_layout()
    out = a.out or os.path.join(a.dir, "fig13.png")
    fig.savefig(out, dpi=110)
    print(f"wrote {out} (episode {e})")


if __name__ == "__main__":
    main()
