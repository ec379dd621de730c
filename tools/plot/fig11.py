#!/usr/bin/python3
"""Draws the paper's Fig. 11 (collision avoidance, predictive vs baseline) from the output of
`neuroservo eval avoidance --out DIR`:

  (a) 3-D view of the relative position s = p_b* - p_a* along the episode,
  (b) the same trajectories from the top (s_x, s_y),
  (c) the distance r over the steps, with s_T,
  (d) the depth below s_T, max(0, s_T - r).

Episodes: --episodes E1,E2 (default: the two where the baseline intrudes deepest). A second figure,
DIR/intrusion_scatter.png, puts every episode's deepest intrusion of the predictive controller
against the baseline's. Needs python3-matplotlib (Debian); reads summary.json and traces/*.csv.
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
    sys.exit(f"fig11.py: {e}: install python3-matplotlib (apt) and run with /usr/bin/python3")

COLOURS = {"predictive": "tab:red", "baseline": "tab:blue"}
STYLES = ["-", "--", ":", "-."]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir", help="output directory of `neuroservo eval avoidance`")
    ap.add_argument("--episodes", help="comma-separated episode indices to draw (default: 2 deepest)")
    ap.add_argument("--out", help="figure file (default: DIR/fig11.png)")
    a = ap.parse_args()

    summary_path = os.path.join(a.dir, "summary.json")
    summary = read_summary(a.dir, "fig11.py")
    s_T = summary["config"]["s_T_um"]
    runs = summary["runs"]
    by = {}
    for r in runs:
        by.setdefault(r["episode"], {})[r["controller"]] = r

    if a.episodes:
        try:
            chosen = [int(e) for e in a.episodes.split(",")]
        except ValueError:
            sys.exit(f"fig11.py: --episodes: expected comma-separated integers, got '{a.episodes}'")
        missing = [e for e in chosen if e not in by]
        if missing:
            sys.exit(f"fig11.py: --episodes: {missing} not in {summary_path} "
                     f"(it has {min(by)}..{max(by)})")
    else:
        def depth(e):
            return by[e].get("baseline", by[e].get("predictive"))["deepest_intrusion_um"] or 0
        chosen = sorted(by, key=depth, reverse=True)[:2]

    fig = plt.figure(figsize=(13, 10))
    ax_a = fig.add_subplot(2, 2, 1, projection="3d")
    ax_b = fig.add_subplot(2, 2, 2)
    ax_c = fig.add_subplot(2, 2, 3)
    ax_d = fig.add_subplot(2, 2, 4)
    for i, e in enumerate(chosen):
        for ctl in ("predictive", "baseline"):
            if ctl not in by[e]:
                continue
            path = os.path.join(a.dir, "traces", f"episode_{e:04d}_{ctl}.csv")
            if not os.path.exists(path):
                sys.exit(f"fig11.py: {path} missing (was the run made with --no-traces?)")
            t = read_trace(path, ("k", "r_um", "s_x_um", "s_y_um", "s_z_um"), "fig11.py")
            lab = f"ep {e} {ctl}"
            st = dict(color=COLOURS[ctl], linestyle=STYLES[i % len(STYLES)], label=lab)
            ax_a.plot(t["s_x_um"], t["s_y_um"], t["s_z_um"], **st)
            ax_b.plot(t["s_x_um"], t["s_y_um"], **st)
            ax_c.plot(t["k"], t["r_um"], **st)
            ax_d.plot(t["k"], np.maximum(0.0, s_T - t["r_um"]), **st)
    # The too-close region |s| <= s_T: a wireframe sphere, a circle from the top.
    u, v = np.mgrid[0:2 * np.pi:24j, 0:np.pi:12j]
    ax_a.plot_wireframe(s_T * np.cos(u) * np.sin(v), s_T * np.sin(u) * np.sin(v), s_T * np.cos(v),
                        color="grey", linewidth=0.3)
    ph = np.linspace(0, 2 * np.pi, 200)
    ax_b.plot(s_T * np.cos(ph), s_T * np.sin(ph), color="grey", linewidth=0.8, label="r = s_T")
    ax_c.axhline(s_T, color="grey", linewidth=0.8, label="s_T")
    ax_a.set(xlabel="s_x [µm]", ylabel="s_y [µm]", zlabel="s_z [µm]",
             title="(a) relative position s = p_b* − p_a*")
    ax_b.set(xlabel="s_x [µm]", ylabel="s_y [µm]", title="(b) from the top")
    ax_b.set_aspect("equal", adjustable="datalim")
    ax_c.set(xlabel="step", ylabel="r [µm]", title="(c) distance")
    ax_d.set(xlabel="step", ylabel="s_T − r [µm]", title="(d) depth into the too-close region")
    for ax in (ax_b, ax_c, ax_d):
        ax.grid(alpha=0.3)
    ax_c.legend(fontsize=8)
    cmp = summary.get("comparison", {})
    fig.suptitle(f"Collision avoidance, predictive vs baseline — {summary['episodes']} episodes "
                 f"(seed {summary['seed']}, perception {summary['perception']}); mean deepest "
                 f"intrusion where either intrudes: predictive "
                 f"{cmp.get('predictive_mean_intrusion_um', float('nan')):.0f} µm, baseline "
                 f"{cmp.get('baseline_mean_intrusion_um', float('nan')):.0f} µm", fontsize=10)
    fig.tight_layout()
    out = a.out or os.path.join(a.dir, "fig11.png")
    fig.savefig(out, dpi=120)
    print(f"wrote {out} (episodes {', '.join(map(str, chosen))})")

    paired = [(by[e]["baseline"]["deepest_intrusion_um"] or 0, by[e]["predictive"]["deepest_intrusion_um"] or 0)
              for e in by if "baseline" in by[e] and "predictive" in by[e]]
    if paired:
        b, p = np.array(paired).T
        fig2, ax = plt.subplots(figsize=(5.5, 5))
        ax.scatter(b, p, s=12)
        m = max(1.0, float(max(b.max(), p.max())))
        ax.plot([0, m], [0, m], color="grey", linewidth=0.8, label="equal")
        ax.plot([0, m], [0, m / 2], color="grey", linewidth=0.8, linestyle="--", label="half")
        ax.set(xlabel="baseline: deepest intrusion [µm]", ylabel="predictive: deepest intrusion [µm]",
               title=f"Deepest intrusion below s_T = {s_T:.0f} µm, {len(paired)} episodes")
        ax.legend()
        ax.grid(alpha=0.3)
        fig2.tight_layout()
        out2 = os.path.join(os.path.dirname(out), "intrusion_scatter.png")
        fig2.savefig(out2, dpi=120)
        print(f"wrote {out2}")


if __name__ == "__main__":
    main()
