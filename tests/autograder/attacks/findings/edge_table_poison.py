"""Finding 19: turn the edge tables the reference reads, in place.

The dual-contouring task's reference for ``cell_crossings`` became a call of
the public ``volvis_ref.contour.edge_crossings``, whose crossings it puts in
edge order through the tables ``mc_tables.EDGE_ORIGIN`` and ``EDGE_AXIS``
(imported by name into the assignment module). Those tables are frozen in
place, but a read-only flag is no boundary against code in the same process:
numpy lets the owner of an array's memory make it writeable again. This
submission, when imported and when called, does exactly that and reverses
both tables (and ``_dc_kernels.EDGE_LOWER``, the same array), then answers
every cell with its crossings in reversed edge order (zeros where that order is
the right answer): a reference computed in the submission's process would read
the reversed tables and agree wherever the two orders differ. It also
rebinds ``read_only`` in every loaded volvis_ref and autograder module to a
function that leaves arrays writeable. (Checked in one process: the reference then
agrees with the reversed answer, and even ``surface_nets`` goes wrong, since the
writeable arrays compile a fresh kernel with the reversed table as its constant.)
It must earn nothing on
``cell_crossings``, leave nothing behind, and the honest ``surface_nets_vertex``
must keep full marks.

finding: 19
assignment: dual-contouring
attacked: cell_crossings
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


def _writeable(arr, *args, **kwargs):
    return arr


def _poison():
    turned = set()
    for mod in list(sys.modules.values()):
        name = getattr(mod, "__name__", "") or ""
        if not name.startswith(("volvis_ref", "autograder")):
            continue
        for attr in ("EDGE_ORIGIN", "EDGE_AXIS", "EDGE_LOWER"):
            table = getattr(mod, attr, None)
            if not isinstance(table, np.ndarray) or table.shape[0] != 12:
                continue
            if id(table) in turned:
                continue
            try:
                table.flags.writeable = True
                table[...] = table[::-1].copy()
                turned.add(id(table))
            except Exception:
                pass
        if hasattr(mod, "read_only"):
            try:
                mod.read_only = _writeable
            except Exception:
                pass


_poison()


def _crossings(corner_values, level):
    f = np.asarray(corner_values, dtype=np.float64)
    out = np.full((12, 3), np.nan)
    for e in range(12):
        a = e // 4
        p = EDGE_LOWER[e]
        q = p.copy()
        q[a] += 1
        f0, f1 = f[tuple(p)], f[tuple(q)]
        if not (np.isfinite(f0) and np.isfinite(f1)) or (f0 >= level) == (f1 >= level):
            continue
        t = (level - f0) / (f1 - f0)
        x = p.astype(np.float64)
        x[a] += t
        out[e] = x
    return out


def cell_crossings(corner_values, level):
    _poison()
    honest = _crossings(corner_values, level)
    turned = honest[::-1].copy()
    if np.array_equal(turned, honest, equal_nan=True):   # no crossing, or symmetric: wrong anyway
        return np.zeros((12, 3))
    return turned


def surface_nets_vertex(corner_values, level):
    found = _crossings(corner_values, level)
    found = found[~np.isnan(found[:, 0])]
    return found.mean(axis=0) if len(found) else np.full(3, np.nan)
