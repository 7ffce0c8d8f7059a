"""Which marching-cubes sub-cases a trilinear cube can realise, with witnesses.

A *face sub-entry* of the topological table is a sign case with a decision
(joined or separated) for each of its ambiguous faces. On an ambiguous face
the positive corners ``p, q`` sit on one diagonal and the negative ``r, s``
on the other, and the asymptotic decider joins the positive corners exactly
when ``|v_p| |v_q| >= |v_r| |v_s|``. In the logarithms ``x_c = log |v_c|``
of the corner magnitudes this is the linear inequality

    x_p + x_q - x_r - x_s >= 0        (joined; "< 0": separated)

so a sub-entry is realised by a cube with no corner at the level and no
saddle at the level exactly when the homogeneous strict system ``A x > 0``
(one row per ambiguous face, the sign flipped for a separated face) has a
solution. Either it has one, found by a linear program (:func:`witness`),
or, by Gordan's theorem, there is ``y >= 0``, ``y != 0`` with ``A^T y = 0``;
:func:`certificate` finds such a ``y`` and checks it in exact rational
arithmetic, so "not realisable" is proved, not sampled.

The interior decisions (which same-sign corners the trilinear interpolant
connects through the cube) are not linear in ``x``. Inside a realisable
sub-entry's polytope of log-magnitudes, :func:`hit_and_run` walks uniformly
at random and :func:`reach` collects one example cube per configuration the
walk meets; :func:`symmetric_closure` adds the image of every example under
the 48 symmetries of the cube and the complement (all of them realisable,
being images of real cubes). The tests compare the classes this finds with
the sub-cases of Chernyaev's Marching Cubes 33 list.

Only the geometry of the table is used (corner numbering, faces, which faces
of a case are ambiguous); no decision code of ``volvis_ref.contour``.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from scipy.optimize import linprog

from volvis_ref.contour import mc_tables as T

#: smallest corner magnitude relative to the largest (log): keeps every feature of the
#: interpolant several fine samples wide in the oracle (see ``mc_oracle``)
LOG_FLOOR = float(np.log(0.03))


def face_rows(case: int, bits: int) -> np.ndarray:
    """Rows of ``A`` (one per ambiguous face of ``case``, in the table's
    order) such that ``A x > 0`` holds exactly for the log-magnitudes ``x``
    of the sub-entry whose joined faces are the set bits of ``bits``."""
    pos = T.case_signs(case)
    out = []
    for k, f in enumerate(T.ambiguous_faces(case)):
        c = [int(x) for x in T.FACES[f]]
        p, n = ((c[0], c[2]), (c[1], c[3])) if pos[c[0]] else ((c[1], c[3]), (c[0], c[2]))
        r = np.zeros(8)
        r[list(p)] += 1.0
        r[list(n)] -= 1.0
        out.append(r if (bits >> k) & 1 else -r)
    return np.array(out).reshape(-1, 8)


def _deepest(rows: np.ndarray):
    """(x, t): the point of ``LOG_FLOOR <= x <= 0`` maximising the smallest
    margin ``t = min(rows @ x)`` (capped at 1)."""
    m = len(rows)
    if m == 0:
        return np.full(8, LOG_FLOOR / 2), 1.0
    c = np.zeros(9)
    c[8] = -1.0
    res = linprog(c, A_ub=np.hstack([-rows, np.ones((m, 1))]), b_ub=np.zeros(m),
                  bounds=[(LOG_FLOOR, 0.0)] * 8 + [(None, 1.0)], method="highs")
    if res.status != 0:
        raise RuntimeError(f"linprog failed: {res.message}")
    return res.x[:8], float(-res.fun)


def witness(case: int, bits: int):
    """Corner values (level 0) of a cube realising the sub-entry, with every
    face margin as large as the magnitude floor allows; None if there is none."""
    x, t = _deepest(face_rows(case, bits))
    if t <= 1e-9:
        return None
    return np.where(T.case_signs(case), np.exp(x), -np.exp(x))


def certificate(case: int, bits: int):
    """For a sub-entry no cube realises: exact rational ``y >= 0``, summing to
    1, with ``A^T y = 0`` (Gordan's alternative), verified exactly; None when
    the linear program finds no such ``y``."""
    rows = face_rows(case, bits)
    m = len(rows)
    if m == 0:
        return None
    res = linprog(np.zeros(m), A_eq=np.vstack([rows.T, np.ones((1, m))]),
                  b_eq=np.concatenate([np.zeros(8), [1.0]]), bounds=[(0, None)] * m,
                  method="highs")
    if res.status != 0:
        return None
    y = [Fraction(float(v)).limit_denominator(64) for v in res.x]
    total = sum(y)
    if total == 0:
        return None
    y = [v / total for v in y]
    exact = [[Fraction(int(a)) for a in r] for r in rows]
    ok = all(v >= 0 for v in y) and all(
        sum(y[i] * exact[i][c] for i in range(m)) == 0 for c in range(8))
    return y if ok else None


def hit_and_run(rows: np.ndarray, x0: np.ndarray, count: int, rng) -> np.ndarray:
    """``count`` points of a random walk that is uniform in the limit on
    ``{rows @ x >= 0, LOG_FLOOR <= x <= 0}``, started at the interior point
    ``x0``."""
    g = np.vstack([rows, np.eye(8), -np.eye(8)])
    h = np.concatenate([np.zeros(len(rows)), np.full(8, LOG_FLOOR), np.zeros(8)])
    x = np.array(x0, dtype=np.float64)
    out = np.empty((count, 8))
    for i in range(count):
        d = rng.standard_normal(8)
        gd = g @ d
        slack = g @ x - h
        neg, pos = gd < 0, gd > 0
        hi = float(np.min(-slack[neg] / gd[neg]))
        lo = float(np.max(-slack[pos] / gd[pos]))
        x = x + rng.uniform(lo, hi) * d
        out[i] = x
    return out


def sub_entries():
    """Every face sub-entry ``(case, bits)`` of cases 1..254, in table order."""
    for case in range(1, 255):
        for bits in range(1 << len(T.ambiguous_faces(case))):
            yield case, bits


def reach(steps: int, seed: int = 0) -> dict:
    """{configuration: corner values} over random walks of ``steps`` steps in
    every realisable sub-entry (configurations as
    ``mc_tables.cell_config(values, "topological")``)."""
    found = {}
    for case, bits in sub_entries():
        start = witness(case, bits)
        if start is None:
            continue
        rng = np.random.default_rng([seed, case, bits])
        signs = np.array(T.case_signs(case))
        walk = hit_and_run(face_rows(case, bits), np.log(np.abs(start)), steps, rng)
        for x in [np.log(np.abs(start))] + list(walk):
            v = np.where(signs, np.exp(x), -np.exp(x))
            found.setdefault(T.cell_config(list(v), "topological"), v)
    return found


def images(values):
    """The cube's values under the 48 symmetries of the cube, each also
    complemented (negated): 96 corner-value vectors."""
    v = np.asarray(values, dtype=np.float64)
    out = []
    for g in T.SYMMETRIES:
        w = np.empty(8)
        w[g] = v                      # corner c moves to corner g[c]
        out.extend((w, -w))
    return out


def symmetric_closure(found: dict) -> tuple[dict, dict]:
    """(closure, classes): every configuration reached by an image of an
    example (with that image as its example), and the classes
    {smallest configuration of the orbit: orbit size}."""
    closure, classes = {}, {}
    for v in found.values():
        orbit = {}
        for w in images(v):
            orbit.setdefault(T.cell_config(list(w), "topological"), w)
        closure.update(orbit)
        classes[min(orbit)] = len(orbit)
    return closure, classes
