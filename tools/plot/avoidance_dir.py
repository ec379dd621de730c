"""Reading the output of `neuroservo eval avoidance --out DIR` (docs/evaluation.md), shared by
fig11.py and fig13.py: DIR/summary.json and the per-step traces DIR/traces/*.csv."""
import csv
import json
import math
import os
import sys

import numpy as np


def read_summary(d, script):
    """DIR/summary.json; exits naming `script` and the file when it cannot be read."""
    path = os.path.join(d, "summary.json")
    try:
        with open(path) as f:
            return json.load(f)
    except OSError as e:
        sys.exit(f"{script}: cannot read {path}: {e.strerror}")
    except ValueError as e:
        sys.exit(f"{script}: {path} is not JSON: {e}")


def read_trace(path, names, script):
    """The columns `names` of one trace CSV as float arrays (empty cells: NaN)."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"{script}: {path} has no steps")
    missing = [n for n in names if n not in rows[0]]
    if missing:
        sys.exit(f"{script}: {path} has no column {', '.join(missing)} (docs/evaluation.md)")
    return {n: np.array([float(r[n]) if r[n] != "" else math.nan for r in rows]) for n in names}
