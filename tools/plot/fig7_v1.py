#!/usr/bin/env python3
"""Fig. 7 / Fig. 10 for V1 from `neuroservo eval perception --module v1` (DIR/perception_v1.json,
DIR/v1_errors.csv): error histograms of the positions (full-resolution px) and the angles (rad)
with their Gaussian fits, SNN beside the teacher; firing rate and synaptic operations per layer."""
import csv, json, math, os, sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

d = sys.argv[1]
j = json.load(open(os.path.join(d, "perception_v1.json")))
ds = j["data"]["downscale"]
err = {}
with open(os.path.join(d, "v1_errors.csv")) as f:
    for r in csv.DictReader(f):
        k = int(r["feature"])
        e = float(r["error"])
        if not math.isfinite(e):
            continue
        kind = "position" if k < 8 else "angle"
        err.setdefault((r["backend"], kind), []).append(e * ds if kind == "position" else e)

# One row a backend, each on its own scale: the teacher's errors on exact frames are far narrower.
backends = [b for b in ("snn", "teacher") if (b, "position") in err]
fig, ax = plt.subplots(len(backends), 2, figsize=(11, 3.6 * len(backends)), squeeze=False)
for row, backend in enumerate(backends):
    colour = "tab:blue" if backend == "snn" else "tab:orange"
    for a, kind, unit in ((ax[row][0], "position", "full-resolution px"), (ax[row][1], "angle", "rad")):
        e = err.get((backend, kind))
        if not e:
            continue
        m = sum(e) / len(e)
        s = math.sqrt(max(sum((v - m) ** 2 for v in e) / len(e), 1e-30))
        lim = 4 * s
        a.hist([v for v in e if abs(v - m) <= lim], bins=80, density=True, alpha=0.5,
               color=colour, label=f"{backend}: {len(e)} errors")
        xs = [m - lim + 2 * lim * i / 200 for i in range(201)]
        a.plot(xs, [math.exp(-0.5 * ((x - m) / s) ** 2) / (s * math.sqrt(2 * math.pi)) for x in xs],
               color="k", lw=1, label=f"Gaussian fit: mean {m:.3g}, std {s:.3g}")
        a.set_xlabel(f"{kind} error [{unit}]")
        a.set_ylabel("density")
        a.legend(fontsize=8)
fig.suptitle(f"V1 on {j['data']['samples']} test frames (seed {j['data']['seed']:.0f}), "
             f"{j['preset']} T = {j['T']}")
fig.tight_layout()
fig.savefig(os.path.join(d, "fig7_v1.png"), dpi=110)

layers = [l for l in j.get("layers", []) if l["name"] != "input"]
if layers:
    # One bar a layer of every stage (global, fovea<i>/..., axis/...): labels stand upright.
    fig, ax = plt.subplots(1, 2, figsize=(max(11, 0.45 * len(layers)), 5.5))
    names = [l["name"] for l in layers]
    ax[0].bar(names, [100 * l["firing_rate"] for l in layers])
    ax[0].set_ylabel("firing rate [%]")
    ax[1].bar(names, [l["synops"] for l in layers], label="synaptic operations done")
    ax[1].bar(names, [l["dense_cost"] for l in layers], alpha=0.3, label="dense cost (eqs. 5-6)")
    ax[1].set_yscale("log")
    ax[1].legend(fontsize=8)
    for a in ax:
        a.tick_params(axis="x", labelrotation=90, labelsize=7)
    fig.suptitle("V1 SNN per layer (Fig. 10), mean over the test frames")
    fig.tight_layout()
    fig.savefig(os.path.join(d, "fig10_v1.png"), dpi=110)
