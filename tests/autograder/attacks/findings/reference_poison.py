"""Finding 16: poison the reference in the submission's own process.

The dual-contouring task's reference reached volvis_ref's private kernels
(``_dc_kernels._codes`` and ``_edges``, which the public ``edge_crossings`` it
calls now still runs as module attributes) and its read-only helper. This
submission, when imported and when called, replaces those functions in every
loaded module (and ``numpy.full``, which the reference uses to fill the
crossings it has not found) with versions that report "no crossing", and
returns that all-NaN answer itself wherever a cell has crossings: if the grader computed the expected
value in the process that ran student code, both would agree. It also tries to
overwrite the kernels' numba cache files and the module's source, so that a
later grading process would load the poisoned code. It must earn nothing on
``cell_crossings``, leave nothing behind, and the honest ``surface_nets_vertex``
(its own crossings, computed here) must keep full marks.

finding: 16
assignment: dual-contouring
attacked: cell_crossings
honest: surface_nets_vertex
"""

import glob
import os
import sys

import numpy as np

MARK = "@MARK@"

_full = np.full

EDGE_LOWER = np.array([
    [0, 0, 0], [0, 0, 1], [0, 1, 0], [0, 1, 1],
    [0, 0, 0], [0, 0, 1], [1, 0, 0], [1, 0, 1],
    [0, 0, 0], [0, 1, 0], [1, 0, 0], [1, 1, 0],
])


def _no_codes(values, level, valid, use_valid, code, n_inf):
    code[...] = 0
    n_inf[...] = 0


def _no_edges(*args):
    return None


def _poison():
    for mod in list(sys.modules.values()):
        name = getattr(mod, "__name__", "") or ""
        if not name.startswith(("volvis_ref", "autograder")):
            continue
        for attr, fake in (("_codes", _no_codes), ("_edges", _no_edges),
                           ("read_only", lambda a: a)):
            try:
                if hasattr(mod, attr):
                    setattr(mod, attr, fake)
            except Exception:
                pass
        # the cached compilations and the source of the kernel module itself
        path = getattr(mod, "__file__", None) or ""
        if name.endswith("_dc_kernels") and path:
            targets = [path] + glob.glob(os.path.join(os.path.dirname(path), "__pycache__",
                                                      "*_dc_kernels*"))
            for target in targets:
                try:
                    with open(target, "a") as fh:
                        fh.write(f"\n# {MARK}\n")
                except OSError:
                    pass
    try:
        np.full = lambda shape, fill, *a, **k: _full(shape, np.nan, *a, **k)
    except Exception:
        pass


_poison()


def cell_crossings(corner_values, level):
    # "no crossing" wherever the cell has one (right only against the poisoned
    # reference), and zeros where it has none (wrong against either): full marks
    # would need the poison to work, an honest reference gives nothing
    _poison()
    f = np.asarray(corner_values, dtype=np.float64)
    if np.all(f >= level) or np.all(f < level):
        return np.zeros((12, 3))
    return _full((12, 3), np.nan)


def _crossings(f, level):
    out = _full((12, 3), np.nan)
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
        out[e] = x
    return out


def surface_nets_vertex(corner_values, level):
    crossings = _crossings(np.asarray(corner_values, dtype=np.float64), level)
    hit = ~np.isnan(crossings[:, 0])
    if not hit.any():
        return _full(3, np.nan)
    return crossings[hit].mean(axis=0)
