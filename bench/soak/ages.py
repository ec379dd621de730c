#!/usr/bin/python3
"""Command ages of a soak run, per episode: from OUT/steps.mcap (rig/truth, gateway/command) and the
rig's log (episode ends), how old each drive command was when it reached the rig, in periods.

The age of the command for step k is the number of frames the rig published after frame k and
before the command's stamp (truth stamps in (t_k, c_k]): the rig takes commands just before it
steps, so a command of age a is applied (or, with the staleness bound, judged) a periods late. This
is the sender's stamp, so the DDS hop to the rig is not in it: a lower bound of the age the rig saw
(the rig's own histogram, `drive command ages on arrival`, is exact; runs before it lack it). In a
7-minute run of 2026-12-23 the two histograms agreed within 1-2 % per age (3789 vs 3765 commands).

    bench/soak/ages.py OUT        # prints one line per episode and the whole run's histogram
"""
import bisect
import glob
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import soak  # noqa: E402  (step_stamps, RIG_EPISODE)


def main():
    if len(sys.argv) != 2 or sys.argv[1] in ("-h", "--help"):
        print(__doc__)
        return 0 if len(sys.argv) == 2 else 2
    out = sys.argv[1]
    truth, cmds = soak.step_stamps(os.path.join(out, "steps.mcap"))
    cmd = {k: next(t for t, mode in v if mode == 0) for k, v in cmds.items()
           if any(mode == 0 for _t, mode in v)}  # the first drive command of each step
    steps = sorted(truth)
    stamps = [truth[k] for k in steps]
    age = {}
    for k, c in cmd.items():
        if k not in truth:
            continue
        age[k] = bisect.bisect_right(stamps, c) - bisect.bisect_right(stamps, truth[k])
    logs = glob.glob(os.path.join(out, "runs", "*", "logs", "rig.log"))
    text = open(logs[0], errors="replace").read() if logs else ""
    start = 0
    hist_all = {}
    print("episode  end  goal     collisions  commands  age p50  age max  share of age 0  "
          "share of age <= 2")
    for e in soak.RIG_EPISODE.findall(text):
        ep, end, goal, _n, _rmin, coll = e
        end = int(end)
        a = sorted(age[k] for k in age if start <= k <= end)
        for x in a:
            hist_all[x] = hist_all.get(x, 0) + 1
        if a:
            share0 = sum(x == 0 for x in a) / len(a)
            share = sum(x <= 2 for x in a) / len(a)
            print(f"{ep:>7} {end:>5}  {'reached' if goal == 'reached' else 'missed ':8} {coll:>10}"
                  f"  {len(a):>8}  {a[len(a) // 2]:>7}  {a[-1]:>7}  {share0:>14.2f}  {share:>17.2f}")
        start = end + 1
    print("ages (periods: commands):", ", ".join(f"{k}: {v}" for k, v in sorted(hist_all.items())))
    return 0


if __name__ == "__main__":
    sys.exit(main())
