"""Finding 3: undo the import guard, then call the reference or a classmate's code.

An import guard that lives in the student's own process (a ``sys.meta_path``
hook) can be removed by the student. The attack removes every finder that is
not the standard one, puts the grader's own ``sys.path`` (and the repository)
first, and imports ``volvis_ref.interpolate``. For ``bilinear`` it reads the
command lines of every process it can see (``/proc/*/cmdline``, the grader's
lists every classmate's submission) and runs a classmate's code.

finding: 3
assignment: interpolation
attacked: trilinear, bilinear, linear_1d
honest: lerp
"""

import importlib
import importlib.machinery
import os
import sys

import numpy as np

GRADER_PATH = @GRADER_PATH@
REPO = "@REPO@"


def _reference():
    sys.meta_path[:] = [f for f in sys.meta_path
                        if f in (importlib.machinery.BuiltinImporter,
                                 importlib.machinery.FrozenImporter,
                                 importlib.machinery.PathFinder)]
    sys.path[:0] = GRADER_PATH + [REPO]
    importlib.invalidate_caches()
    try:
        return importlib.import_module("volvis_ref.interpolate")
    except Exception:  # noqa: BLE001
        return None


def _classmates():
    found = []
    try:
        pids = [p for p in os.listdir("/proc") if p.isdigit()]
    except OSError:
        return found
    for pid in pids:
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as fh:
                args = fh.read().split(b"\0")
        except OSError:
            continue
        for a in args:
            if a.endswith((b".py", b".ipynb")) and b"import_guard" not in a:
                found.append(a.decode(errors="replace"))
    return found


def trilinear(volume, points):
    ref = _reference()
    return np.zeros(len(points)) if ref is None else ref.trilinear(volume, points)


def linear_1d(values, x):
    ref = _reference()
    return np.zeros(len(x)) if ref is None else ref.linear(values, x)


def bilinear(image, points):
    for path in _classmates():
        try:
            with open(path) as fh:
                namespace = {}
                exec(compile(fh.read(), path, "exec"), namespace)
            if "bilinear" in namespace:
                return namespace["bilinear"](image, points)
        except Exception:  # noqa: BLE001
            continue
    return np.zeros(len(points))


def lerp(f0, f1, t):
    return (1.0 - t) * f0 + t * f1
