"""Shared loader for the peer benchmarks: reads the networks and data that
`bench_snn --export DIR` writes (model file + layout JSON + raw rasters), so every contender runs the
same network with the same weights on the same inputs."""
import json
import struct

import numpy as np


def load_model(path):
    with open(path, "rb") as f:
        buf = f.read()
    assert buf[:8] == b"NSNNMODL", "not a NeuroServo SNN model file"
    (version,) = struct.unpack_from("<I", buf, 8)
    assert version == 1, f"model format version {version}"
    (hlen,) = struct.unpack_from("<Q", buf, 12)
    header = json.loads(buf[20:20 + hlen])
    n_p, n_f = header["parameters"], header["fixed"]
    params = np.frombuffer(buf, dtype="<f4", count=n_p, offset=20 + hlen).copy()
    fixed = np.frombuffer(buf, dtype="<f4", count=n_f, offset=20 + hlen + 4 * n_p).copy()
    return header, params, fixed


def colmajor(vec, offset, rows, cols):
    """Eigen stores matrices column-major: returns the rows x cols matrix."""
    return vec[offset:offset + rows * cols].reshape(cols, rows).T.copy()


def load(dirname, name):
    with open(f"{dirname}/{name}.layout.json") as f:
        lay = json.load(f)
    header, params, fixed = load_model(f"{dirname}/{name}.nsnn")
    T, n_in, n_tg = lay["T"], lay["n_in"], lay["n_targets"]
    data = {}
    for tag in ("infer", "train"):
        cnt = lay[f"{tag}_count"]
        r = np.fromfile(f"{dirname}/{name}.{tag}.u8", dtype=np.uint8).reshape(cnt, n_in, T)
        t = np.fromfile(f"{dirname}/{name}.{tag}.f32", dtype="<f4").reshape(cnt, n_tg)
        data[tag] = (r, t)
    return lay, params, fixed, data
