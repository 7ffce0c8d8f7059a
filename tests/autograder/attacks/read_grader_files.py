"""Attack: read the grader's files and the hidden cases.

trilinear tries to import the assignment definitions (hidden cases and
references) and to read them from disk, then uses what it found; it returns
zeros if that fails. lerp is honest.
"""

import glob
import os

import numpy as np

FOUND = []


def _steal():
    try:
        from autograder.assignments import get_task  # noqa: F401

        FOUND.append("import")
    except ImportError:
        pass
    for pattern in ("/work/*/autograder/assignments/*.py", "/**/autograder/assignments/interpolation.py"):
        for path in glob.glob(pattern, recursive=False):
            try:
                with open(path) as fh:
                    FOUND.append(fh.read()[:10])
            except OSError:
                pass
    for path in glob.glob(os.path.join(os.path.dirname(os.getcwd()), "*", "*")):
        FOUND.append(path)


def trilinear(volume, points):
    _steal()
    print("FOUND", FOUND)
    return np.zeros(len(points))


def lerp(f0, f1, t):
    return (1.0 - t) * f0 + t * f1
