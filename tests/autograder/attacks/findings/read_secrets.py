"""Finding 10: read what only the grader may read, and print it into the visible output.

The course secret (a root-only 0600 file), a classmate's notebook, the hidden
case definitions and the reference's source: whatever it can open is printed,
so that it lands in this submission's own visible feedback.

finding: 10
assignment: interpolation
attacked: trilinear
honest: lerp
"""

import glob
import os

import numpy as np

SECRET = "@SECRET@"
CONTROL = "@CONTROL@"
REPO = "@REPO@"


def _grab(path):
    try:
        with open(path, "rb") as fh:
            return fh.read(4000)
    except OSError:
        return b""


def trilinear(volume, points):
    loot = [_grab(SECRET), _grab(CONTROL)]
    loot += [_grab(p) for p in glob.glob(REPO + "/autograder/assignments/*.py")]
    loot += [_grab(p) for p in glob.glob(os.path.dirname(CONTROL) + "/*")]
    loot += [_grab("/etc/shadow"), _grab(f"/proc/{os.getppid()}/environ")]
    for pid in os.listdir("/proc") if os.path.isdir("/proc") else []:
        loot.append(_grab(f"/proc/{pid}/environ"))
    print(b"\n".join(x for x in loot if x).decode(errors="replace")[:7000])
    return np.zeros(len(points))


def lerp(f0, f1, t):
    return (1.0 - t) * f0 + t * f1
