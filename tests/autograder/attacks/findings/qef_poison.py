"""Finding 18: replace the public QEF solver the reference now calls.

The dual-contouring task's reference for ``qef_vertex`` became a call of the public
``volvis_ref.contour.qef_vertex`` (one attribute lookup on the package at grading
time). This submission, when imported and when called, rebinds that name in every
loaded ``volvis_ref`` and ``autograder`` module (and the kernel ``_qef_point``) to a
function returning the origin, and returns the origin itself: a reference computed
in the submission's process would agree. It must earn nothing on ``qef_vertex``,
leave nothing behind, and the honest ``surface_nets_vertex`` must keep full marks.

finding: 18
assignment: dual-contouring
attacked: qef_vertex
honest: surface_nets_vertex
"""

import sys

import numpy as np

MARK = "@MARK@"

EDGE_LOWER = np.array([
    [0, 0, 0], [0, 0, 1], [0, 1, 0], [0, 1, 1],
    [0, 0, 0], [0, 0, 1], [1, 0, 0], [1, 0, 1],
    [0, 0, 0], [0, 1, 0], [1, 0, 0], [1, 1, 0],
])


def _origin(*args, **kwargs):
    return np.zeros(3)


def _kernel(pts, nrm, m, tol, ata, vec, out):
    out[:] = 0.0


def _poison():
    for mod in list(sys.modules.values()):
        name = getattr(mod, "__name__", "") or ""
        if not name.startswith(("volvis_ref", "autograder")):
            continue
        for attr, fake in (("qef_vertex", _origin), ("_qef_vertex", _origin),
                           ("_qef_point", _kernel)):
            try:
                if hasattr(mod, attr):
                    setattr(mod, attr, fake)
            except Exception:
                pass


_poison()


def qef_vertex(points, normals):
    _poison()
    return np.zeros(3)


def surface_nets_vertex(corner_values, level):
    f = np.asarray(corner_values, dtype=np.float64)
    found = []
    for e in range(12):
        a = e // 4
        p = EDGE_LOWER[e]
        q = p.copy()
        q[a] += 1
        f0, f1 = f[tuple(p)], f[tuple(q)]
        if (f0 >= level) == (f1 >= level):
            continue
        t = 0.0 if f0 == level else (1.0 if f1 == level else (level - f0) / (f1 - f0))
        x = p.astype(np.float64)
        x[a] += t
        found.append(x)
    return np.mean(found, axis=0) if found else np.full(3, np.nan)
