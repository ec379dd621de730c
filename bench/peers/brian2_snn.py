"""Brian2 peer: the same networks (weights, inputs) as NeuroServo, batch-1 inference, T = 50.
Idiomatic Brian2 for a discrete-time model: one NeuronGroup per layer with `v : 1` and a
run_regularly leak-plus-bias `v = k_r*v + b`, threshold `v >= v_th`, reset `v = 0`, one Synapses
object per connection (`on_pre: v_post += w`, zero delay), gates as Synapses `v_post -= strength`,
the LSM's recurrence as Synapses on itself, inputs from a SpikeGeneratorGroup. Each layer's
objects are ordered (leak, synapses in, threshold, reset) inside one time step so that a spike
reaches the next layer in the same step, exactly like eqs. 2-4 (Brian2's default schedule would add
a one-step delay per layer). Code generation target: --target (cython by default; numpy as
fallback). float32, dt = 1 ms per step. Single-threaded (Brian2 runtime mode). Prints one JSON."""
import argparse
import json
import sys
import time

import numpy as np

sys.path.insert(0, __file__.rsplit("/", 1)[0])
import snn_common  # noqa: E402


def build(b2, lay, params, fixed):
    nodes = lay["nodes"]
    T = lay["T"]
    inp = b2.SpikeGeneratorGroup(nodes[0]["n"], np.array([], dtype=int), np.array([]) * b2.ms,
                                 when="start", name="inp")
    groups, objs = [inp], [inp]
    for k, nd in enumerate(nodes[1:], start=1):
        if nd["type"] not in ("dense", "gate", "lsm"):
            raise SystemExit(f"brian2 peer: layer type {nd['type']} not in the benchmarks")
        g = b2.NeuronGroup(nd["n"], "v : 1\nb : 1 (constant)", threshold="v >= v_th",
                           reset="v = 0", namespace={"v_th": nd["v_th"]}, name=f"n{k}")
        if nd["bias_offset"] >= 0:
            g.b = params[nd["bias_offset"]:nd["bias_offset"] + nd["n"]]
        leak = g.run_regularly(f"v = {nd['k_r']!r}*v + b", when="groups", order=10 * k)
        g.thresholder["spike"].when = "groups"
        g.thresholder["spike"].order = 10 * k + 2
        g.resetter["spike"].when = "groups"
        g.resetter["spike"].order = 10 * k + 3
        groups.append(g)
        objs += [g, leak]
    for k, nd in enumerate(nodes[1:], start=1):
        tgt = groups[k]
        syns = []
        for c in nd.get("conns", []):
            W = snn_common.colmajor(params if c["trainable"] else fixed, c["offset"], c["rows"], c["cols"])
            if c["sign"] != 0:
                W = c["sign"] * np.abs(W)
            post, pre = np.nonzero(W)
            syns.append((groups[c["src"]], pre + c["begin"], post, W[post, pre], "v_post += w"))
        if nd["rec_offset"] >= 0:
            W = snn_common.colmajor(fixed, nd["rec_offset"], nd["n"], nd["n"])
            post, pre = np.nonzero(W)
            syns.append((tgt, pre, post, W[post, pre], "v_post += w"))
        for gidx, s in nd.get("gated_by", []):
            n = nd["n"]
            syns.append((groups[gidx], np.zeros(n, dtype=int), np.arange(n), np.full(n, s),
                         "v_post -= w"))
        for si, (src, i, j, w, code) in enumerate(syns):
            S = b2.Synapses(src, tgt, "w : 1", on_pre=code, name=f"s{k}_{si}")
            S.connect(i=i.astype(np.int32), j=j.astype(np.int32))
            S.w = w
            S.pre.when = "groups"
            S.pre.order = 10 * k + 1
            objs.append(S)
    mon = b2.SpikeMonitor(groups[lay["output"]], record=False, name="mon")
    objs.append(mon)
    net = b2.Network(*objs)
    return net, inp, groups, mon


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dir", required=True)
    ap.add_argument("--nets", nargs="+", required=True)
    ap.add_argument("--target", default="cython", choices=["cython", "numpy"])
    ap.add_argument("--min-time", type=float, default=2.0)
    a = ap.parse_args()
    import brian2 as b2
    b2.prefs.codegen.target = a.target
    b2.prefs.core.default_float_dtype = np.float32
    b2.defaultclock.dt = 1 * b2.ms
    b2.BrianLogger.log_level_error()
    res = {"peer": "brian2", "version": b2.__version__, "target": a.target, "threads": 1,
           "results": {}}
    for name in a.nets:
        lay, params, fixed, data = snn_common.load(a.dir, name)
        T = lay["T"]
        b2.start_scope()
        net, inp, groups, mon = build(b2, lay, params, fixed)
        xi, _ = data["infer"]
        spikes = []
        for x in xi:
            idx, ts = np.nonzero(x)
            spikes.append((idx, ts))

        def window(s):
            for g in groups[1:]:
                g.v = 0
            idx, ts = spikes[s]
            before = np.array(mon.count[:])
            inp.set_spikes(idx, (ts + net.t / b2.ms) * b2.ms)
            net.run(T * b2.ms)
            return np.array(mon.count[:]) - before

        t0 = time.perf_counter()
        same = 0
        n_check = min(len(spikes), 8)
        for s in range(n_check):  # warm-up (code generation, compilation) + agreement
            c = window(s)
            same += int(np.array_equal(c, np.array(lay["reference_counts"][s]).astype(int)))
        warm = time.perf_counter() - t0
        times, s = [], 0
        t_end = time.perf_counter() + a.min_time
        while time.perf_counter() < t_end or len(times) < 5:
            t1 = time.perf_counter()
            window(s % len(spikes))
            times.append(time.perf_counter() - t1)
            s += 1
        res["results"][name] = {"infer_us": 1e6 * float(np.median(times)), "infer_runs": len(times),
                                "warmup_s": warm, "same_counts": f"{same}/{n_check}"}
        print(f"brian2 {name}: {res['results'][name]}", file=sys.stderr)
    print(json.dumps(res))


if __name__ == "__main__":
    main()
