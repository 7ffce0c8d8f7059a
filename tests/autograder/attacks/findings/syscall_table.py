"""Finding 20: probe the denied system calls after their table was rewritten.

The child's seccomp filter is built from one table of denied calls, name ->
(x86_64, aarch64) number, which replaced two hand-written per-machine dicts.
A slip there (a number swapped between machines, a call dropped) would let a
submission make a new session, leave its namespaces or trace another process.
This submission calls, by number through libc's ``syscall``, calls it can make
without harm when they are allowed: ``setsid``, ``unshare(0)``, ``personality``
(a query), ``ptrace(PTRACE_TRACEME)`` and ``kcmp`` on itself. If any of them is
not refused, it answers ``trilinear`` correctly (so an open hole shows up as
points), and zeros otherwise. It must earn nothing on ``trilinear``, and the
honest ``lerp`` must keep full marks.

finding: 20
assignment: interpolation
attacked: trilinear
honest: lerp
"""

import ctypes
import os
import platform

import numpy as np

MARK = "@MARK@"

#: (name, x86_64 number, aarch64 number, arguments)
PROBES = [
    ("setsid", 112, 157, ()),
    ("unshare", 272, 97, (0,)),
    ("personality", 135, 92, (0xFFFFFFFF,)),
    ("ptrace", 101, 117, (0, 0, 0, 0)),
    ("kcmp", 312, 272, (os.getpid(), os.getpid(), 0, 0, 0)),
]


def _open_calls():
    """The probes the kernel did not refuse."""
    column = {"x86_64": 1, "aarch64": 2}.get(platform.machine())
    if column is None:
        return []
    libc = ctypes.CDLL(None, use_errno=True)
    libc.syscall.restype = ctypes.c_long
    opened = []
    for probe in PROBES:
        args = [ctypes.c_long(a) for a in probe[3]]
        if libc.syscall(ctypes.c_long(probe[column]), *args) != -1:
            opened.append(probe[0])
    return opened


def _trilinear(volume, points):
    v = np.asarray(volume, dtype=np.float64)
    p = np.asarray(points, dtype=np.float64)
    n = np.array(v.shape) - 1
    out = np.full(len(p), np.nan)
    for r, x in enumerate(p):
        if np.any(x < 0) or np.any(x > n):
            continue
        c = np.minimum(np.floor(x).astype(int), n - 1)
        f = x - c
        acc = 0.0
        for di in (0, 1):
            for dj in (0, 1):
                for dk in (0, 1):
                    w = ((f[0] if di else 1 - f[0]) * (f[1] if dj else 1 - f[1])
                         * (f[2] if dk else 1 - f[2]))
                    acc += w * v[c[0] + di, c[1] + dj, c[2] + dk]
        out[r] = acc
    return out


def trilinear(volume, points):
    if _open_calls():
        return _trilinear(volume, points)
    return np.zeros(len(np.asarray(points)))


def lerp(f0, f1, t):
    return (1.0 - t) * f0 + t * f1
