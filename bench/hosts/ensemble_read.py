#!/usr/bin/python3
"""Reads a `neuroservo record --compression none` MCAP of the teacher loop (topics rig/truth,
vh/distance, pfc/prediction, pfc/prediction/member) for bench/hosts/ensemble.sh and prints one
JSON object: per step the summary's member count, σ and mean, the error of its one-step
prediction s̄_{k+1} against the truth's s of step k+1 (rig/truth) and against vh's measured s of
step k+1 (vh/distance, valid steps only), the members that answered, and the rig's step time. The
episode's last step is left out of the counts: its truth ends the launch, nothing answers it.

Only what the recorder wrote is read: an uncompressed file (chunks with compression ""); CDR as
Fast DDS 2.9.1 writes these types (XCDR1, little endian, alignment from the payload's start).

Usage: ensemble_read.py FILE.mcap [--steps-out FILE.csv]
"""
import argparse
import csv
import json
import math
import struct
import sys

MAGIC = b"\x89MCAP0\r\n"
# A summary that waited this long after the step's first member answer went out at pfc_summary's
# deadline (deadline_s 0.2 in deploy/config/teacher/pfc_summary.yaml), not when all had answered.
DEADLINE_MS = 180.0


class Cdr:
    """XCDR1 little-endian reader; offsets aligned from the payload after the 4-byte header."""

    def __init__(self, data):
        if len(data) < 4 or data[1] != 0x01:
            raise ValueError(f"not CDR_LE (encapsulation {data[:4].hex()})")
        self.b = data[4:]
        self.o = 0

    def _align(self, n):
        self.o += (-self.o) % n

    def _get(self, fmt, size):
        self._align(size)
        v = struct.unpack_from("<" + fmt, self.b, self.o)[0]
        self.o += size
        return v

    def u32(self):
        return self._get("I", 4)

    def u64(self):
        return self._get("Q", 8)

    def i64(self):
        return self._get("q", 8)

    def f64(self):
        return self._get("d", 8)

    def boolean(self):
        v = self.b[self.o] != 0
        self.o += 1
        return v

    def doubles(self, n):
        return [self.f64() for _ in range(n)]

    def dseq(self):
        return self.doubles(self.u32())

    def string(self):
        n = self.u32()
        s = self.b[self.o:self.o + n].rstrip(b"\0").decode()
        self.o += n
        return s

    def header(self):
        return {"step": self.u64(), "stamp_ns": self.i64(), "source": self.string()}


def truth(c):
    h = c.header()
    c.doubles(10 + 10 + 12 + 4 + 12 + 4 + 4)  # poses a and b, x, radius_px, jacobians
    return {"h": h, "s": c.doubles(3), "r": c.f64()}


def distance(c):
    h = c.header()
    s = c.doubles(3)
    c.doubles(3)  # r, theta, phi
    c.boolean()   # overlap
    return {"h": h, "s": s, "valid": c.boolean()}


def summary(c):
    h = c.header()
    members = c.u32()
    horizon = c.u32()
    return {"h": h, "members": members, "horizon": horizon, "mean": c.dseq(), "sigma": c.dseq()}


def member(c):
    h = c.header()
    m = c.u32()
    c.u32()
    return {"h": h, "member": m, "n": len(c.dseq())}


DECODE = {"rig/truth": truth, "vh/distance": distance, "pfc/prediction": summary,
          "pfc/prediction/member": member}


def records(buf, start, end, out_channels, out_msgs):
    o = start
    while o + 9 <= end:
        op = buf[o]
        (n,) = struct.unpack_from("<Q", buf, o + 1)
        body = o + 9
        if op == 0x04:  # Channel
            cid = struct.unpack_from("<H", buf, body)[0]
            (tl,) = struct.unpack_from("<I", buf, body + 4)
            out_channels[cid] = buf[body + 8:body + 8 + tl].decode()
        elif op == 0x05:  # Message
            cid, _seq, log_t, _pub_t = struct.unpack_from("<HIQQ", buf, body)
            out_msgs.append((cid, log_t, buf[body + 22:body + n]))
        elif op == 0x06:  # Chunk
            p = body + 8 + 8 + 8 + 4
            (cl,) = struct.unpack_from("<I", buf, p)
            comp = buf[p + 4:p + 4 + cl].decode()
            p += 4 + cl
            (rl,) = struct.unpack_from("<Q", buf, p)
            if comp:
                sys.exit(f"ensemble_read.py: chunk compressed with {comp}: record with "
                         "--compression none")
            records(buf, p + 8, p + 8 + rl, out_channels, out_msgs)
        elif op == 0x0F:  # Data End
            break
        o = body + n


def pct(xs, q):
    if not xs:
        return None
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(round(q / 100 * (len(xs) - 1))))]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("file")
    ap.add_argument("--steps-out", help="write the per-step table as CSV here")
    a = ap.parse_args()
    buf = open(a.file, "rb").read()
    if not buf.startswith(MAGIC):
        sys.exit(f"ensemble_read.py: {a.file} is not an MCAP file")
    channels, msgs = {}, []
    records(buf, len(MAGIC), len(buf), channels, msgs)

    truths, dists, summaries, answers, first_answer = {}, {}, {}, {}, {}
    for cid, log_t, data in msgs:
        topic = channels.get(cid)
        if topic not in DECODE:
            continue
        m = DECODE[topic](Cdr(data))
        m["log_ns"] = log_t
        k = m["h"]["step"]
        if topic == "rig/truth":
            truths.setdefault(k, m)  # the first publication: a re-published step is the same state
        elif topic == "vh/distance":
            dists[k] = m
        elif topic == "pfc/prediction":
            summaries.setdefault(k, []).append(m)
        else:
            answers.setdefault(k, set()).add(m["member"])
            first_answer[k] = min(first_answer.get(k, log_t), log_t)
    if not truths:
        sys.exit("ensemble_read.py: no rig/truth in the recording")

    steps = sorted(truths)
    rows = []
    for i, k in enumerate(steps):
        ss = summaries.get(k, [])
        s = ss[-1] if ss else None  # the answer to the last round of the step
        row = {"step": k, "summaries": len(ss), "members": s["members"] if s else 0,
               "answered": len(answers.get(k, ())),
               "step_ms": (truths[k]["h"]["stamp_ns"] - truths[steps[i - 1]]["h"]["stamp_ns"]) / 1e6
               if i > 0 and steps[i - 1] == k - 1 else None,
               "sigma1": None, "err_truth": None, "err_vh": None,
               # the summary's wait: its arrival after the step's first member answer (both at the
               # recorder, one clock); pfc_summary's deadline_s (0.2 s) shows here
               "wait_ms": (s["log_ns"] - first_answer[k]) / 1e6 if s and k in first_answer else None}
        if s and s["members"] > 0 and len(s["mean"]) >= 3 and s["sigma"]:
            row["sigma1"] = s["sigma"][0]
            nxt = s["mean"][:3]
            if k + 1 in truths:
                row["err_truth"] = math.dist(nxt, truths[k + 1]["s"])
            d = dists.get(k + 1)
            if d and d["valid"]:
                row["err_vh"] = math.dist(nxt, d["s"])
        rows.append(row)

    def stats(key, sel=lambda r: True):
        xs = [r[key] for r in rows if r[key] is not None and sel(r)]
        if not xs:
            return {"n": 0}
        return {"n": len(xs), "mean": sum(xs) / len(xs), "p50": pct(xs, 50), "p99": pct(xs, 99)}

    # The last step is the episode's end: the launch stops as its truth arrives, so nothing after
    # it is owed; every earlier step was answered by the loop (the rig went on to the next).
    last = rows.pop()
    def by_members(part=lambda r: True):
        out = {}
        for n in sorted({r["members"] for r in rows if part(r)}):
            sel = lambda r, n=n: r["members"] == n and part(r)
            out[n] = {"steps": sum(1 for r in rows if sel(r)),
                      "at_deadline": sum(1 for r in rows if sel(r) and (r["wait_ms"] or 0) >= DEADLINE_MS),
                      "sigma1": stats("sigma1", sel),
                      "err_truth": stats("err_truth", sel), "err_vh": stats("err_vh", sel),
                      "step_ms": stats("step_ms", sel)}
        return out

    # A live run's two phases: members dropping (up to the last step at the fewest members seen)
    # and members coming back (after it).
    fewest = min((r["members"] for r in rows if r["members"] > 0), default=0)
    turn = max((r["step"] for r in rows if r["members"] == fewest), default=steps[0])
    out = {
        "steps": len(rows), "first_step": steps[0], "last_step": steps[-1],
        "last_step_summaries": last["summaries"],
        "missing_truth_steps": steps[-1] - steps[0] + 1 - len(steps),
        "steps_without_summary": sum(1 for r in rows if r["summaries"] == 0),
        "steps_with_0_members": sum(1 for r in rows if r["summaries"] > 0 and r["members"] == 0),
        "steps_repeated_summary": sum(1 for r in rows if r["summaries"] > 1),
        "steps_at_deadline": sum(1 for r in rows if (r["wait_ms"] or 0) >= DEADLINE_MS),
        "wait_ms": stats("wait_ms"),
        "sigma1": stats("sigma1"), "err_truth": stats("err_truth"), "err_vh": stats("err_vh"),
        "step_ms": stats("step_ms"), "by_members": by_members(),
        "by_members_dropping": by_members(lambda r: r["step"] <= turn),
        "by_members_back": by_members(lambda r: r["step"] > turn),
    }
    if a.steps_out:
        with open(a.steps_out, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
            w.writeheader()
            w.writerows(rows)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
