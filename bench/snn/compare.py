"""Prints the NeuroServo / Brian2 / PyTorch comparison table from one run of run_peers.sh.
Usage: /usr/bin/python3 bench/snn/compare.py DIR  (DIR has neuroservo.json, torch.json, brian2.json)."""
import json
import os
import sys

d = sys.argv[1]


def load(name):
    p = os.path.join(d, name)
    return json.load(open(p)) if os.path.exists(p) and os.path.getsize(p) > 0 else None


ns = load("neuroservo.json")
th = load("torch.json")
br = load("brian2.json")
ours = {}
for b in ns["benchmarks"]:
    kind, net = b["name"].split("/")[:2]
    unit = {"us": 1.0, "ms": 1e3, "ns": 1e-3, "s": 1e6}[b["time_unit"]]
    if kind == "BM_Infer":
        ours.setdefault(net, {})["infer_us"] = b["real_time"] * unit
    else:
        ours.setdefault(net, {})["train_sps"] = b["items_per_second"]

print(f"machine: {ns['context'].get('num_cpus')} CPUs, load avg {ns['context'].get('load_avg')}")
print("threads: NeuroServo inference 1 (batch-1 event-driven path), training 2; "
      f"PyTorch {th['threads'] if th else '-'} (torch {th['version'] if th else '-'}); "
      f"Brian2 {br['version'] if br else '-'} runtime, target {br['target'] if br else '-'}, 1 thread")
print("T = 50; inference batch 1 (median wall time per window); training: STBP minibatch of 32, Adam")
print()
hdr = (f"{'network':22s} {'NS infer':>10s} {'Brian2':>10s} {'x Brian2':>9s} {'PyTorch':>10s} "
       f"{'x PyTorch':>9s} | {'NS train':>10s} {'PyTorch':>10s} {'x PyTorch':>9s} | same counts (brian2, torch)")
print(hdr)
print("-" * len(hdr))
for net, o in ours.items():
    b = br["results"].get(net) if br else None
    t = th["results"].get(net) if th else None
    fmt_us = lambda v: f"{v / 1000:8.2f}ms" if v is not None else f"{'-':>10s}"
    ratio = lambda a, c: f"{c / a:8.1f}x" if a and c else f"{'-':>9s}"
    bi = b["infer_us"] if b else None
    ti = t["infer_us"] if t else None
    tt = t["train_samples_per_s"] if t else None
    tr = f"{o['train_sps'] / tt:8.1f}x" if tt else f"{'-':>9s}"
    tts = f"{tt:8.1f}/s" if tt else f"{'-':>10s}"
    print(f"{net:22s} {fmt_us(o['infer_us'])} {fmt_us(bi)} {ratio(o['infer_us'], bi)} {fmt_us(ti)} "
          f"{ratio(o['infer_us'], ti)} | {o['train_sps']:8.0f}/s {tts} {tr} | "
          f"{b['same_counts'] if b else '-'}, {t['same_counts'] if t else '-'}")
print()
print("targets: inference >= 10x Brian2 and >= 3x PyTorch; training >= 1.5x PyTorch")
