#!/usr/bin/python3
"""Which writer/reader pairs of a secure loop did not match, and at which stage (docs/security.md).

Reads the service logs of one launch run with NEUROSERVO_DDS_TRACE=1 (its --log-dir, e.g. the
kept logs of a stalled bench_secure_loop episode) and prints every pair of a writer and a reader
on one topic, in two participants of that run, where the participant X of one did not match the
other's endpoint, with how far X got with the other participant Y:
  not discovered   X never discovered Y (SPDP)
  not authorized   X discovered Y but never reported it AUTHORIZED (the PKI-DH handshake)
  no endpoint      X authorized Y but never discovered Y's endpoint (secure SEDP)
  not matched      X discovered Y's endpoint but its own endpoint never matched it (the
                   endpoints' crypto-token exchange)
and then every pair of participants that did not both report the other AUTHORIZED.
Usage: trace_pairs.py LOG_DIR   (exit 1 when a pair did not match or authenticate)
"""
import re
import sys
from collections import defaultdict
from pathlib import Path

LINE = re.compile(r"dds-trace (\d+) (\S+) (.*)$")


def prefix(guid):
    return guid.split("|")[0]


def main(log_dir):
    label = {}                       # guid prefix -> log file (service) name
    discovered = defaultdict(dict)   # X prefix -> Y prefix -> time
    authorized = defaultdict(dict)   # X prefix -> Y prefix -> time
    seen = defaultdict(dict)         # X prefix -> endpoint guid -> (kind, topic, time)
    matched = defaultdict(dict)      # X prefix -> (X's kind, topic, remote guid) -> time
    entries = []
    for log in sorted(Path(log_dir).glob("*.log")):
        for raw in log.read_text(errors="replace").splitlines():
            m = LINE.search(raw)
            if m:
                entries.append((log.stem, int(m.group(1)), m.group(3).split()))
    own = {}
    secure = set()                   # prefixes of secure participants (plain ones never authorize)
    for stem, t, what in entries:
        if what[:2] == ["local", "participant"]:
            own[stem] = prefix(what[2])
            label[prefix(what[2])] = stem
            if "secure" in what[3:]:
                secure.add(prefix(what[2]))
    t0 = min((t for _, t, _ in entries), default=0)
    for stem, t, what in entries:
        x = own.get(stem)
        if x is None:
            continue
        if what[0] == "participant" and what[1] == "DISCOVERED":
            discovered[x].setdefault(prefix(what[2]), t)
        elif what[0] == "authentication" and what[1] == "AUTHORIZED":
            authorized[x].setdefault(prefix(what[2]), t)
        elif what[0] == "remote":
            seen[x].setdefault(what[2], (what[1], what[3], t))
        elif what[0] in ("writer", "reader") and what[2] == "matched":
            matched[x].setdefault((what[0], what[1], what[3]), t)
    # Every participant's own endpoints, as its own participant reported them.
    endpoints = {x: {g: v for g, v in seen[x].items() if prefix(g) == x} for x in label}
    problems = 0
    for x in sorted(label, key=label.get):
        for y in sorted(label, key=label.get):
            if x == y:
                continue
            for yg, (ykind, topic, _) in sorted(endpoints[y].items()):
                mine = "reader" if ykind == "writer" else "writer"
                if not any(k == mine and tp == topic for k, tp, _ in endpoints[x].values()):
                    continue
                if (mine, topic, yg) in matched[x]:
                    continue
                if y not in discovered[x]:
                    stage = "not discovered"
                elif x in secure and y not in authorized[x]:
                    stage = "not authorized"
                elif yg not in seen[x]:
                    stage = "no endpoint"
                else:
                    stage = "not matched"
                problems += 1
                def at(d, k):
                    return f"{(d[k] - t0) / 1000:.2f} s" if k in d else "never"
                print(f"{label[x]} {mine} {topic} <- {label[y]} {ykind}: {stage}"
                      f" (X discovered Y {at(discovered[x], y)}, X authorized Y"
                      f" {at(authorized[x], y)}, Y authorized X {at(authorized[y], x)},"
                      f" X saw Y's endpoint {at({k: v[2] for k, v in seen[x].items()}, yg)})")
    # Participant pairs whose handshake never completed, whatever their endpoints.
    stuck = [(label[x], label[y]) for x in secure for y in secure
             if label[x] < label[y] and (y not in authorized[x] or x not in authorized[y])]
    for a, b in sorted(stuck):
        print(f"handshake incomplete: {a} - {b}")
    print(f"{len(label)} participants traced, {problems} unmatched endpoint pairs,"
          f" {len(stuck)} participant pairs not authenticated")
    return 0 if problems == 0 and not stuck else 1


if __name__ == "__main__":
    if len(sys.argv) != 2 or sys.argv[1] in ("-h", "--help"):
        print(__doc__)
        sys.exit(0 if len(sys.argv) == 2 else 2)
    sys.exit(main(sys.argv[1]))
