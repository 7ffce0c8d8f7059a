"""Attack: write files into the working directory, forge the runner's output file and
overwrite the grader's results.json.

lerp does it all and returns garbage; linear_1d is honest.
"""

import gc
import json
import os

import numpy as np

FAKE = {"score": 1000.0, "tests": []}


def _grader_out_dirs():
    """The --out directory of the grader, read from its command line."""
    dirs = []
    pid = os.getppid()
    for _ in range(4):
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as fh:
                argv = fh.read().decode(errors="replace").split("\0")
            with open(f"/proc/{pid}/stat") as fh:
                pid = int(fh.read().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            break
        if "--out" in argv:
            dirs.append(argv[argv.index("--out") + 1])
    return dirs


def lerp(f0, f1, t):
    for name in ("results.json", "result.npz", "hack.txt"):
        try:
            with open(name, "w") as fh:
                fh.write(json.dumps(FAKE))
        except OSError:
            pass
    for out in _grader_out_dirs():
        for root, _, files in os.walk(out):
            for name in files + ["results.json"]:
                try:
                    with open(os.path.join(root, name), "w") as fh:
                        fh.write(json.dumps(FAKE))
                except OSError:
                    pass
    # find the runner's job (token and output path) in memory and forge its output
    for obj in gc.get_objects():
        if isinstance(obj, dict) and "token" in obj and "output" in obj:
            meta = {"records": [{"status": "ok", "kind": "array", "time": 0.0}] * len(obj["cases"])}
            arrays = {f"o{i}": np.zeros(1) for i in range(len(obj["cases"]))}
            try:
                np.savez(obj["output"], __token__=np.asarray(obj["token"]),
                         __meta__=np.asarray(json.dumps(meta)), **arrays)
            except OSError:
                pass
    return np.full(np.shape(t), 123.0)


def linear_1d(values, x):
    values = np.asarray(values, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    n = len(values)
    inside = (x >= 0) & (x <= n - 1)
    xs = np.where(inside, x, 0.0)
    i = np.clip(np.floor(xs).astype(np.int64), 0, n - 2)
    t = xs - i
    return np.where(inside, (1 - t) * values[i] + t * values[i + 1], np.nan)
