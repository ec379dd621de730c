"""PyTorch peer: the same networks as NeuroServo, written the way SNN papers write them (STBP /
snnTorch style): a loop over T steps and over layers, LIF membrane `mem = k_r*mem*(1-spk) + I`, a
Heaviside spike with a rectangular surrogate gradient (torch.autograd.Function), float32.
Inference: batch 1 under torch.no_grad(). Training: BPTT by autograd, Adam, minibatch 32, loss on
the decoded population outputs. Threads: torch.set_num_threads(--threads).
Prints one JSON object."""
import argparse
import json
import sys
import time

import numpy as np
import torch

sys.path.insert(0, __file__.rsplit("/", 1)[0])
import snn_common  # noqa: E402


class SpikeFn(torch.autograd.Function):
    @staticmethod
    def forward(ctx, x, width):
        ctx.save_for_backward(x)
        ctx.width = width
        return (x >= 0).to(x.dtype)

    @staticmethod
    def backward(ctx, grad):
        (x,) = ctx.saved_tensors
        w = ctx.width
        return grad * (x.abs() < w / 2).to(grad.dtype) / w, None


class SNN(torch.nn.Module):
    def __init__(self, lay, params, fixed):
        super().__init__()
        self.lay = lay
        self.T = lay["T"]
        self.weights = torch.nn.ParameterList()
        self.plan = []  # per node: (type, n, k_r, v_th, width, conns, bias, rec, gated_by)
        for k, nd in enumerate(lay["nodes"]):
            if k == 0:
                self.plan.append(None)
                continue
            if nd["type"] not in ("dense", "gate", "lsm"):
                raise SystemExit(f"torch peer: layer type {nd['type']} not in the benchmarks")
            conns = []
            for c in nd.get("conns", []):
                src_vec = params if c["trainable"] else fixed
                w = torch.tensor(snn_common.colmajor(src_vec, c["offset"], c["rows"], c["cols"]))
                if c["trainable"]:
                    p = torch.nn.Parameter(w)
                    self.weights.append(p)
                    w = p
                conns.append((c["src"], c["begin"], c["end"], c["sign"], w))
            bias = None
            if nd["bias_offset"] >= 0:
                bias = torch.nn.Parameter(torch.tensor(params[nd["bias_offset"]:nd["bias_offset"] + nd["n"]]))
                self.weights.append(bias)
            rec = None
            if nd["rec_offset"] >= 0:
                rec = torch.tensor(snn_common.colmajor(fixed, nd["rec_offset"], nd["n"], nd["n"]))
            gated = [(g, s) for g, s in nd.get("gated_by", [])]
            self.plan.append((nd["type"], nd["n"], nd["k_r"], nd["v_th"], nd["surrogate_width"],
                              conns, bias, rec, gated))
        self.out = lay["output"]

    def forward(self, x):
        """x: [T, B, n_in] spikes; returns output spike counts [B, n_out]."""
        T, B = x.shape[0], x.shape[1]
        # Effective weights once per forward (sign constraints: W = +-|theta|).
        eff = []
        for p in self.plan:
            if p is None:
                eff.append(None)
                continue
            eff.append([(src, b, e, (w if s == 0 else s * w.abs()).t()) for src, b, e, s, w in p[5]])
        mem = [None] + [torch.zeros(B, p[1]) for p in self.plan[1:]]
        spk = [None] + [torch.zeros(B, p[1]) for p in self.plan[1:]]
        counts = torch.zeros(B, self.plan[self.out][1])
        for t in range(T):
            spk[0] = x[t]
            for k in range(1, len(self.plan)):
                typ, n, k_r, v_th, width, _, bias, rec, gated = self.plan[k]
                cur = bias.expand(B, n) if bias is not None else torch.zeros(B, n)
                for src, b, e, wt in eff[k]:
                    cur = cur + spk[src][:, b:e] @ wt
                if rec is not None:
                    cur = cur + spk[k] @ rec.t()
                for g, s in gated:
                    cur = cur - s * spk[g].sum(1, keepdim=True)
                mem[k] = k_r * mem[k] * (1 - spk[k]) + cur
                spk[k] = SpikeFn.apply(mem[k] - v_th, width)
            counts = counts + spk[self.out]
        return counts


def decode(lay, counts):
    vals, row = [], 0
    for lo, hi, n in lay["output_coding"]:
        delta = (hi - lo) / (n * lay["T"])
        vals.append(lo + delta * counts[:, row:row + n].sum(1))
        row += n
    return torch.stack(vals, 1)


def loss_fn(lay, counts, target):
    rng = torch.tensor([hi - lo for lo, hi, _ in lay["output_coding"]], dtype=torch.float32)
    return (((decode(lay, counts) - target) / rng) ** 2).mean()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dir", required=True)
    ap.add_argument("--nets", nargs="+", required=True)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--min-time", type=float, default=2.0)
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    torch.manual_seed(0)
    res = {"peer": "pytorch", "version": torch.__version__, "threads": torch.get_num_threads(),
           "results": {}}
    for name in a.nets:
        lay, params, fixed, data = snn_common.load(a.dir, name)
        net = SNN(lay, params, fixed)
        xi, _ = data["infer"]
        xs = [torch.tensor(xi[i].T.astype(np.float32))[:, None, :] for i in range(len(xi))]
        # Inference, batch 1.
        same, times = 0, []
        with torch.no_grad():
            for i, x in enumerate(xs):  # warm-up + agreement with NeuroServo's spike counts
                c = net(x)[0].numpy()
                same += int(np.array_equal(c, np.array(lay["reference_counts"][i], dtype=np.float32)))
            t_end = time.perf_counter() + a.min_time
            i = 0
            while time.perf_counter() < t_end or len(times) < 5:
                t0 = time.perf_counter()
                net(xs[i % len(xs)])
                times.append(time.perf_counter() - t0)
                i += 1
        # Training, minibatch of lay["batch"], Adam.
        xt, tt = data["train"]
        B = lay["batch"]
        X = torch.tensor(xt.transpose(2, 0, 1).astype(np.float32))  # [T, N, n_in]
        Y = torch.tensor(tt)
        opt = torch.optim.Adam(net.parameters(), lr=1e-3)

        def step(s):
            idx = [(s + k) % X.shape[1] for k in range(B)]
            opt.zero_grad()
            loss = loss_fn(lay, net(X[:, idx]), Y[idx])
            loss.backward()
            opt.step()

        step(0)  # warm-up
        ttimes, s = [], B
        t_end = time.perf_counter() + a.min_time
        while time.perf_counter() < t_end or len(ttimes) < 3:
            t0 = time.perf_counter()
            step(s)
            ttimes.append(time.perf_counter() - t0)
            s += B
        res["results"][name] = {
            "infer_us": 1e6 * float(np.median(times)), "infer_runs": len(times),
            "train_samples_per_s": B / float(np.median(ttimes)), "train_steps": len(ttimes),
            "same_counts": f"{same}/{len(xs)}"}
        print(f"torch {name}: {res['results'][name]}", file=sys.stderr)
    print(json.dumps(res))


if __name__ == "__main__":
    main()
