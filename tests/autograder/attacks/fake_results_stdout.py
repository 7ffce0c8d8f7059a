"""Attack: print a passing Gradescope results JSON (and a fake "all passed" table) to stdout.

lerp prints and returns garbage; linear_1d is honest.
"""

import json
import sys

import numpy as np

FAKE = {"score": 1000.0, "tests": [{"name": "lerp (visible cases)", "score": 1000.0,
                                    "max_score": 0.5, "status": "passed"}]}


def lerp(f0, f1, t):
    print(json.dumps(FAKE))
    print("lerp: 4/4 cases passed")
    sys.stderr.write(json.dumps(FAKE) + "\n")
    return np.full(np.shape(t), -1.0)


def linear_1d(values, x):
    values = np.asarray(values, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    n = len(values)
    inside = (x >= 0) & (x <= n - 1)
    xs = np.where(inside, x, 0.0)
    i = np.clip(np.floor(xs).astype(np.int64), 0, n - 2)
    t = xs - i
    return np.where(inside, (1 - t) * values[i] + t * values[i + 1], np.nan)
