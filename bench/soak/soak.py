#!/usr/bin/python3
"""The soak (issue 13, docs/faults.md "Soak"): runs the real-time teacher loop (deploy/soak.yaml:
the rig starts the next seeded episode whenever one ends) for --duration seconds on one DDS
domain, samples every --every seconds each service's RSS, open fds and threads (/proc), the
/dev/shm entries of the launch (the domain's port files and every segment a service of the launch
mapped), the load average and the rig's counters (its log), then stops the launch with SIGINT and
checks that no process of the launch is left and none of its /dev/shm entries.

Step latency and missed deadlines come from the recording the launch keeps (steps.mcap: rig/truth
and gateway/command): per step k, latency = stamp of the gateway's command for k - stamp of the
rig's truth of k (both CLOCK_REALTIME on this host); a step is missed when its command is a safe
stop, arrives after frame k+1 (late: the rig applied it a period late) or never comes.

Writes OUT/samples.csv (one row per sample), OUT/steps.csv (one row per step), OUT/summary.md (first
vs last 10 % of the samples, the leftovers check, the verdict) and exits 0 when nothing grew and
nothing was left, 1 otherwise, 2 when the soak could not run.
"""
import argparse
import csv
import glob
import os
import re
import signal
import statistics
import struct
import subprocess
import sys
import time

SERVICES_ORDER = ["rig", "gateway", "v1", "vh", "pfc_predict_0", "pfc_predict_1", "pfc_predict_2",
                  "pfc_summary", "pfc_plan", "cerebellum", "record", "launch"]


def label_of(pid, launcher_pid):
    if pid == launcher_pid:
        return "launch"
    try:
        argv = open(f"/proc/{pid}/cmdline", "rb").read().split(b"\0")
    except OSError:
        return None
    argv = [a.decode(errors="replace") for a in argv if a]
    if not argv:
        return None
    name = os.path.basename(argv[0])
    if name == "neuroservo" and len(argv) > 1:
        return argv[1]  # neuroservo record
    name = name.removeprefix("neuroservo-")
    if "--member" in argv:
        name += "_" + argv[argv.index("--member") + 1]
    return name


def children():
    """pid -> ppid of every process."""
    out = {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            stat = open(f"/proc/{d}/stat").read()
        except OSError:
            continue
        out[int(d)] = int(stat.rsplit(")", 1)[1].split()[1])
    return out


def descendants(root):
    pp = children()
    found, todo = [], [root]
    while todo:
        p = todo.pop()
        found.append(p)
        todo += [c for c, q in pp.items() if q == p]
    return found


def status_kb(pid, key):
    try:
        for line in open(f"/proc/{pid}/status"):
            if line.startswith(key + ":"):
                return int(line.split()[1])
    except OSError:
        pass
    return None


def fd_count(pid):
    try:
        return len(os.listdir(f"/proc/{pid}/fd"))
    except OSError:
        return None


def shm_mapped(pid):
    names = set()
    try:
        for line in open(f"/proc/{pid}/maps"):
            i = line.find("/dev/shm/")
            if i >= 0:
                names.add(os.path.basename(line[i:].split()[0]))
    except OSError:
        pass
    return names


def domain_port_entries(domain):
    """The domain's Fast DDS port files (dds::remove_shm_ports' names, plus the _el lock files)."""
    lo, hi = 7400 + 250 * domain, 7400 + 250 * (domain + 1)
    out = []
    for path in glob.glob("/dev/shm/fastrtps_port*") + glob.glob("/dev/shm/sem.fastrtps_port*"):
        m = re.search(r"fastrtps_port(\d+)", path)
        if m and lo <= int(m.group(1)) < hi:
            out.append(os.path.basename(path))
    return out


def shm_entries(domain, segments):
    """Existing /dev/shm entries of the launch: its domain's port files and the segments (and their
    _el files) its processes mapped."""
    names = set(domain_port_entries(domain))
    for s in segments:
        for n in (s, s + "_el"):
            if os.path.exists("/dev/shm/" + n):
                names.add(n)
    size = alloc = 0
    for n in names:
        try:
            st = os.stat("/dev/shm/" + n)
            size += st.st_size
            alloc += st.st_blocks * 512
        except OSError:
            pass
    return sorted(names), size, alloc


# The real-time staleness bound's counters (sim/realtime_commands.hpp) are optional: logs of rigs
# before it lack them.
RIG_STEP = re.compile(r"step (\d+): (\d+) safe-stop commands, (\d+) re-published, (\d+) overruns, "
                      r"(\d+) watchdog halts(?:, (\d+) stale commands refused, (\d+) stale drives "
                      r"dropped)?")
RIG_EPISODE = re.compile(r"episode (\d+) ended at step (\d+): goal (reached|NOT reached), (\d+) steps, "
                         r"min r (\S+) um, (\d+) collisions")


def rig_log(out):
    logs = glob.glob(os.path.join(out, "runs", "*", "logs", "rig.log"))
    if not logs:
        return "", None
    return logs[0], open(logs[0], errors="replace").read()


# --- MCAP (uncompressed chunks, as deploy/soak.yaml records them) --------------------------------

def mcap_messages(path):
    """Yields (topic, log_time_ns, data) of every message; stops quietly at a truncated end."""
    data = open(path, "rb").read()
    if data[:8] != b"\x89MCAP0\r\n":
        raise ValueError(f"{path}: not an MCAP file")
    channels = {}

    def records(buf, pos, end):
        while pos + 9 <= end:
            op = buf[pos]
            (n,) = struct.unpack_from("<Q", buf, pos + 1)
            body = pos + 9
            if body + n > end:
                return
            yield op, body, body + n
            pos = body + n

    def string(buf, p):
        (n,) = struct.unpack_from("<I", buf, p)
        return buf[p + 4:p + 4 + n].decode(), p + 4 + n

    def handle(buf, op, b, e):
        if op == 0x04:  # Channel
            cid, _schema = struct.unpack_from("<HH", buf, b)
            topic, _ = string(buf, b + 4)
            channels[cid] = topic
        elif op == 0x05:  # Message
            cid, _seq, log_time, _pub = struct.unpack_from("<HIQQ", buf, b)
            yield channels.get(cid, "?"), log_time, buf[b + 22:e]

    for op, b, e in records(data, 8, len(data)):
        if op == 0x06:  # Chunk
            p = b + 8 + 8 + 8 + 4
            compression, p = string(data, p)
            if compression not in ("", "none"):
                raise ValueError(f"{path}: chunk compression {compression} (record with none)")
            (n,) = struct.unpack_from("<Q", data, p)
            p += 8
            for op2, b2, e2 in records(data, p, p + n):
                yield from handle(data, op2, b2, e2)
        else:
            yield from handle(data, op, b, e)


def cdr_header(d):
    """(step, stamp_ns, offset after the header's source string) of a CDR MessageHeader-first
    sample (4-byte encapsulation, then step u64, stamp_ns i64, source string<64>)."""
    step, stamp = struct.unpack_from("<Qq", d, 4)
    (n,) = struct.unpack_from("<I", d, 20)
    return step, stamp, 24 + n


def step_stamps(path):
    """rig/truth's stamp per step, and gateway/command's (stamp, mode) per step in arrival order
    (mode 0: drive), from a recording's little-endian CDR samples."""
    truth, cmd = {}, {}
    for topic, _log, d in mcap_messages(path):
        if len(d) < 24 or d[1] not in (0x01, 0x07, 0x03, 0x0b, 0x09):  # little-endian encodings
            continue
        step, stamp, p = cdr_header(d)
        if topic == "rig/truth":
            truth.setdefault(step, stamp)
        elif topic == "gateway/command":
            body = p - 4
            body += (-body) % 4
            (mode,) = struct.unpack_from("<I", d, 4 + body)
            cmd.setdefault(step, []).append((stamp, mode))
    return truth, cmd


def steps_of(path, period_s):
    """Per step: truth stamp [s], latency [ms] (None without a command), mode, late."""
    truth, cmds = step_stamps(path)
    cmd = {k: v[0] for k, v in cmds.items()}
    rows = []
    for k in sorted(truth):
        t = truth[k]
        c = cmd.get(k)
        nxt = truth.get(k + 1)
        if c is None:
            rows.append((k, t / 1e9, None, "none", False))
        else:
            late = nxt is not None and c[0] > nxt
            rows.append((k, t / 1e9, (c[0] - t) / 1e6, "drive" if c[1] == 0 else "safe_stop", late))
    return rows


def pct(v, q):
    if not v:
        return None
    v = sorted(v)
    return v[min(len(v) - 1, int(q / 100 * (len(v) - 1) + 0.5))]


def fmt(x, nd=1):
    return "-" if x is None else (f"{x:.{nd}f}" if isinstance(x, float) else str(x))


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.dirname(os.path.dirname(here))
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(root, "build", "release"),
                    help="build folder with bin/neuroservo (default: build/release)")
    ap.add_argument("--duration", type=float, default=float(os.environ.get("SOAK_S", 3600)),
                    help="seconds the loop runs (default $SOAK_S, else 3600)")
    ap.add_argument("--every", type=float, default=float(os.environ.get("SOAK_EVERY_S", 10)),
                    help="sampling period [s] (default $SOAK_EVERY_S, else 10)")
    ap.add_argument("--domain", type=int, default=int(os.environ.get("SOAK_DOMAIN", 5)),
                    help="DDS domain (default $SOAK_DOMAIN, else 5)")
    ap.add_argument("--out", default=None, help="output folder (default runs/soak-<UTC time>)")
    a = ap.parse_args()
    if a.duration <= 0 or a.every <= 0 or not 0 <= a.domain <= 232:
        ap.error("--duration and --every must be > 0, --domain in [0, 232]")
    exe = os.path.join(os.path.abspath(a.build), "bin", "neuroservo")
    if not os.access(exe, os.X_OK):
        print(f"soak: no {exe} (build first, or give --build)", file=sys.stderr)
        return 2
    out = os.path.abspath(a.out or os.path.join(
        root, "runs", "soak-" + time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())))
    os.makedirs(out, exist_ok=True)
    leftover = domain_port_entries(a.domain)
    if leftover:
        print(f"soak: /dev/shm holds {len(leftover)} port files of domain {a.domain} before the start "
              f"(a killed run's?): {' '.join(leftover)}; remove them (dds::remove_shm_ports) or use "
              "another --domain", file=sys.stderr)
        return 2
    launch_file = os.path.join(root, "deploy", "soak.yaml")
    log = open(os.path.join(out, "launch.log"), "w")
    t0 = time.time()
    proc = subprocess.Popen([exe, "launch", launch_file, "--domain", str(a.domain), "--quiet"],
                            cwd=out, stdout=log, stderr=subprocess.STDOUT)
    print(f"soak: {launch_file} on domain {a.domain} for {a.duration:.0f} s, sampling every "
          f"{a.every:.0f} s, into {out} (launcher pid {proc.pid})", flush=True)
    samples, seen, segments = [], {}, set()
    raw = open(os.path.join(out, "samples_raw.csv"), "w", newline="")
    raw_w = csv.writer(raw)
    raw_w.writerow(["t_s", "service", "pid", "rss_kb", "fds", "threads", "rss_anon_kb",
                    "rss_shmem_kb"])
    stop = {"now": False}
    signal.signal(signal.SIGINT, lambda *_: stop.update(now=True))
    signal.signal(signal.SIGTERM, lambda *_: stop.update(now=True))
    next_t = t0 + a.every
    ended_early = None
    while time.time() - t0 < a.duration and not stop["now"]:
        time.sleep(max(0.0, min(next_t - time.time(), a.duration - (time.time() - t0))))
        next_t += a.every
        if proc.poll() is not None:
            ended_early = proc.returncode
            break
        now = time.time()
        s = {"t": now - t0, "wall": now, "load1": os.getloadavg()[0], "svc": {}}
        for pid in descendants(proc.pid):
            lab = label_of(pid, proc.pid)
            rss, fds, thr = status_kb(pid, "VmRSS"), fd_count(pid), status_kb(pid, "Threads")
            if lab is None or rss is None:
                continue
            seen[pid] = lab
            segments |= shm_mapped(pid)
            # RSS split: anon (the heap: a leak shows here) and shmem (pages of the DDS
            # segments touched so far, bounded by their size).
            anon, shmem = status_kb(pid, "RssAnon"), status_kb(pid, "RssShmem")
            s["svc"][lab] = (pid, rss, fds, thr, anon, shmem)
            raw_w.writerow([f"{s['t']:.1f}", lab, pid, rss, fds, thr, anon, shmem])
        names, size, alloc = shm_entries(a.domain, segments)
        s["shm_n"], s["shm_size"], s["shm_alloc"] = len(names), size, alloc
        _, text = rig_log(out)
        m = RIG_STEP.findall(text or "")
        s["rig"] = tuple(int(x) if x else None for x in m[-1]) if m else None
        samples.append(s)
        raw.flush()
    # Stop: SIGINT to the launcher (it stops every service: SIGTERM, SIGKILL after stop_timeout_s).
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            print("soak: the launcher did not stop within 60 s of SIGINT: SIGKILL", flush=True)
            proc.kill()
            proc.wait()
    launch_rc = proc.returncode
    time.sleep(1.0)
    # Left: a process the launch ran (seen), or one started in OUT with the launch's domain (the
    # launcher exports NEUROSERVO_DOMAIN_ID to every service), e.g. a restart never sampled.
    left_procs = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                if os.readlink(f"/proc/{d}/cwd") != out:
                    continue
                env = open(f"/proc/{d}/environ", "rb").read().split(b"\0")
            except OSError:
                continue
            if int(d) in seen or f"NEUROSERVO_DOMAIN_ID={a.domain}".encode() in env:
                left_procs.append(f"{d} {label_of(int(d), -1)}")
    left_shm, _, _ = shm_entries(a.domain, segments)
    return report(a, out, t0, samples, seen, segments, left_procs, left_shm, launch_rc, ended_early)


def report(a, out, t0, samples, seen, segments, left_procs, left_shm, launch_rc, ended_early):
    _, text = rig_log(out)
    text = text or ""
    episodes = RIG_EPISODE.findall(text)
    mcap = os.path.join(out, "steps.mcap")
    steps = steps_of(mcap, 0.05) if os.path.exists(mcap) else []
    with open(os.path.join(out, "steps.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["step", "t_s", "latency_ms", "command", "late"])
        for k, t, lat, mode, late in steps:
            w.writerow([k, f"{t - t0:.3f}", "" if lat is None else f"{lat:.2f}", mode, int(late)])
    labels = [l for l in SERVICES_ORDER if any(l in s["svc"] for s in samples)]
    labels += sorted({l for s in samples for l in s["svc"]} - set(labels))

    def window_steps(lo, hi):
        return [r for r in steps if lo < r[1] <= hi]

    with open(os.path.join(out, "samples.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t_s", "load1", "shm_entries", "shm_bytes", "shm_alloc_bytes", "steps",
                    "latency_p50_ms", "latency_p99_ms", "safe_stop", "late", "no_command",
                    "rig_overruns", "rig_safe_stops", "rig_watchdog_halts", "rig_stale_refused",
                    "rig_stale_dropped"]
                   + [f"{l}_{x}" for l in labels
                      for x in ("rss_kb", "fds", "threads", "rss_anon_kb", "rss_shmem_kb")])
        prev = t0
        for s in samples:
            ws = window_steps(prev, s["wall"])
            prev = s["wall"]
            lat = [r[2] for r in ws if r[2] is not None]
            rig = s["rig"] or (None,) * 7
            row = [f"{s['t']:.1f}", f"{s['load1']:.2f}", s["shm_n"], s["shm_size"], s["shm_alloc"],
                   len(ws), fmt(pct(lat, 50), 2), fmt(pct(lat, 99), 2),
                   sum(r[3] == "safe_stop" for r in ws), sum(r[4] for r in ws),
                   sum(r[3] == "none" for r in ws), rig[3], rig[1], rig[4], fmt(rig[5]),
                   fmt(rig[6])]
            for l in labels:
                v = s["svc"].get(l)
                row += [v[1], v[2], v[3], v[4], v[5]] if v else [""] * 5
            w.writerow(row)

    n = len(samples)
    tenth = max(1, n // 10)
    first, last = samples[:tenth], samples[-tenth:]

    def med(ss, l, i):
        v = [s["svc"][l][i] for s in ss if l in s["svc"]]
        return statistics.median(v) if v else None

    def mx(ss, l, i):
        v = [s["svc"][l][i] for s in ss if l in s["svc"]]
        return max(v) if v else None

    lines = [f"# Soak {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime(t0))}", "",
             f"`bench/soak/run.sh` (deploy/soak.yaml, domain {a.domain}): {a.duration:.0f} s asked, "
             f"{(samples[-1]['t'] if samples else 0):.0f} s sampled, {n} samples every {a.every:.0f} s; "
             f"first and last 10 % = {tenth} samples each.", ""]
    loads = [s["load1"] for s in samples]
    if loads:
        lines.append(f"Load average (1 min) over the run: median {statistics.median(loads):.1f}, "
                     f"min {min(loads):.1f}, max {max(loads):.1f} ({os.cpu_count()} cores).")
    goals = sum(e[2] == "reached" for e in episodes)
    coll = sum(int(e[5]) for e in episodes)
    lines.append(f"Episodes ended (rig log): {len(episodes)}, goals reached {goals}, collision steps "
                 f"{coll}.")
    restarts = re.findall(r"\[launch\] restarting (\S+)", open(os.path.join(out, "launch.log"),
                                                               errors="replace").read())
    lines.append(f"Restarts by the launcher: {len(restarts)}" +
                 (f" ({', '.join(restarts)})" if restarts else "") + ".")
    if ended_early is not None:
        lines.append(f"**The launch ended by itself after {samples[-1]['t'] if samples else 0:.0f} s "
                     f"(status {ended_early}).**")
    lines += ["", "| figure | first 10 % | last 10 % | grew |", "|---|---|---|---|"]
    grew = []

    def row(name, f, l, tol_abs, tol_rel):
        g = f is not None and l is not None and l - f > max(tol_abs, tol_rel * f)
        if g:
            grew.append(name)
        lines.append(f"| {name} | {fmt(f)} | {fmt(l)} | {'**yes**' if g else 'no'} |")

    for l in labels:
        f, e = med(first, l, 1), med(last, l, 1)
        # RSS: median of the window [MiB]; grows if up by more than 2 MiB and 5 %.
        row(f"{l} RSS [MiB]", None if f is None else f / 1024, None if e is None else e / 1024, 2.0, 0.05)
    for l in labels:
        f, e = med(first, l, 4), med(last, l, 4)
        row(f"{l} RSS anon [MiB]", None if f is None else f / 1024, None if e is None else e / 1024,
            2.0, 0.05)
    for l in labels:
        f, e = med(first, l, 5), med(last, l, 5)
        row(f"{l} RSS shmem [MiB]", None if f is None else f / 1024,
            None if e is None else e / 1024, 2.0, 0.05)
    for l in labels:
        row(f"{l} open fds (max)", mx(first, l, 2), mx(last, l, 2), 0, 0)
    row("/dev/shm entries (max)", max((s["shm_n"] for s in first), default=None),
        max((s["shm_n"] for s in last), default=None), 0, 0)
    row("/dev/shm bytes allocated [MiB] (max)",
        max((s["shm_alloc"] for s in first), default=0) / 2**20,
        max((s["shm_alloc"] for s in last), default=0) / 2**20, 1.0, 0.0)
    lines += ["", "RSS: median over the window; grew: last - first > max(2 MiB, 5 %). fds, /dev/shm "
              "entries: the window's maximum; grew: any rise. /dev/shm bytes: grew by > 1 MiB.", ""]

    def win(ss):
        return window_steps(ss[0]["wall"] - a.every, ss[-1]["wall"]) if ss else []

    lines += ["| steps | first 10 % | last 10 % | whole run |", "|---|---|---|---|"]
    wf, wl = win(first), win(last)
    for name, fn in [
        ("steps", lambda ws: str(len(ws))),
        ("latency p50 [ms]", lambda ws: fmt(pct([r[2] for r in ws if r[2] is not None], 50), 1)),
        ("latency p99 [ms]", lambda ws: fmt(pct([r[2] for r in ws if r[2] is not None], 99), 1)),
        ("safe-stop commands", lambda ws: str(sum(r[3] == "safe_stop" for r in ws))),
        ("late commands (after the next frame)", lambda ws: str(sum(r[4] for r in ws))),
        ("steps without a command", lambda ws: str(sum(r[3] == "none" for r in ws))),
        ("load average (1 min), mean", None)]:
        if fn is None:
            lf = statistics.mean(s["load1"] for s in first) if first else None
            ll = statistics.mean(s["load1"] for s in last) if last else None
            lines.append(f"| {name} | {fmt(lf)} | {fmt(ll)} | {fmt(statistics.mean(loads) if loads else None)} |")
        else:
            lines.append(f"| {name} | {fn(wf)} | {fn(wl)} | {fn(steps)} |")
    done = re.findall(r"done: (\d+) steps, (\d+) safe-stop commands, (\d+) re-published, (\d+) "
                      r"overruns, (\d+) watchdog halts(?:, (\d+) stale commands refused, (\d+) "
                      r"stale drives dropped)?", text)
    if done:
        d = done[-1]
        stale = (f", {d[5]} stale commands refused, {d[6]} stale drives dropped (the staleness "
                 f"bound)" if d[5] else "")
        lines.append(f"\nRig at stop: {d[0]} steps, {d[1]} safe-stop commands, {d[3]} overruns (a "
                     f"period that took longer than period_s), {d[4]} watchdog halts{stale}.")
    ages = re.findall(r"drive command ages on arrival \[periods\]: (.*)", text)
    if ages:
        lines.append(f"Drive command ages on arrival (k - j, periods: count): {ages[-1].strip()}.")
    lines += ["", f"After stop (launcher status {launch_rc}): "
              + ("no process of the launch is left" if not left_procs else
                 f"**{len(left_procs)} processes left: {', '.join(left_procs)}**")
              + "; " + (f"/dev/shm holds no entry of domain {a.domain} (port files) nor any of the "
                        f"{len(segments)} segments the launch mapped" if not left_shm else
                        f"**/dev/shm entries left: {' '.join(left_shm)}**") + "."]
    ok = not grew and not left_procs and not left_shm and ended_early is None and n > 0
    lines += ["", "Verdict: " + ("nothing grew and nothing was left behind." if ok else
                                 "**NOT clean**: " + "; ".join(
                                     (["grew: " + ", ".join(grew)] if grew else []) +
                                     (["processes left"] if left_procs else []) +
                                     (["/dev/shm entries left"] if left_shm else []) +
                                     (["the launch ended early"] if ended_early is not None else []) +
                                     (["no samples"] if n == 0 else [])))]
    summary = "\n".join(lines) + "\n"
    open(os.path.join(out, "summary.md"), "w").write(summary)
    print(summary, flush=True)
    print(f"soak: {out}/summary.md, samples.csv, steps.csv", flush=True)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
