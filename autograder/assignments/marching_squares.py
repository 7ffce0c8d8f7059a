"""Assignment "marching-squares" (lesson 03): case indices, edge vertices, the
asymptotic decider and a whole marching-squares isoline extractor, and
:func:`wenger_properties`, the check of Wenger's properties 1-4 that lesson 03
runs on the student's isolines.

Unit spacing and origin 0; a grid point is positive when its value is
``>= level``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import volvis_ref as vr
from autograder import compare
from autograder.assignments import Assignment, Task, case, hidden_case, random_case


def _case_index(image, level):
    return vr.contour.tables.case_indices(image, level)


def _edge_vertex(p0, p1, f0, f1, level):
    p0 = np.asarray(p0, dtype=np.float64)
    p1 = np.asarray(p1, dtype=np.float64)
    t = (level - np.asarray(f0, dtype=np.float64)) / (np.asarray(f1, dtype=np.float64) - f0)
    return p0 + t[:, None] * (p1 - p0)


def _asymptotic_decider(f00, f10, f11, f01, level):
    """The bilinear saddle value >= level (Nielson & Hamann 1991)."""
    f00, f10, f11, f01 = (np.asarray(v, dtype=np.float64) for v in (f00, f10, f11, f01))
    saddle = (f00 * f11 - f01 * f10) / (f00 + f11 - f01 - f10)
    return saddle >= level


def _marching_squares(image, level):
    return vr.contour.marching_squares(image, level, decider="asymptotic")


def _saddles(rng, n, *, diagonal, level=1.0):
    """``n`` saddle cells: (f00, f11) >= level > (f10, f01) or the other way round."""
    hi = level + rng.random((n, 2))
    lo = level - 1.0 + rng.random((n, 2))
    if diagonal == "00-11":
        return dict(f00=hi[:, 0], f11=hi[:, 1], f10=lo[:, 0], f01=lo[:, 1], level=level)
    return dict(f10=hi[:, 0], f01=hi[:, 1], f00=lo[:, 0], f11=lo[:, 1], level=level)


def _many_saddles(rng):
    """Saddles on either diagonal, with at least one that the midpoint rule gets wrong."""
    while True:
        out = _saddles(rng, int(rng.integers(200, 400)),
                       diagonal="00-11" if rng.random() < 0.5 else "10-01",
                       level=float(rng.uniform(-2.0, 2.0)))
        f00, f10, f11, f01 = (out[k] for k in ("f00", "f10", "f11", "f01"))
        if np.any(_rules_disagree(f00, f10, f11, f01, out["level"])):
            return out


def _saddles_at_the_level(rng):
    """Saddles whose saddle value is exactly the level (binary fractions, exact arithmetic).

    With shifted values ``g = f - level`` of ``p, -p, q, -q`` around the cell
    the saddle value ``level + (g00 g11 - g01 g10) / (g00 + g11 - g01 - g10)``
    is exactly ``level`` (and so is the mean of the four corners).
    """
    n = int(rng.integers(4, 20))
    level = rng.integers(-32, 33) / 8.0
    p, q = rng.integers(1, 33, (2, n)) / 8.0
    first = rng.random(n) < 0.5  # positives on (0,0)-(1,1), else on (1,0)-(0,1)
    g00, g11 = np.where(first, p, -p), np.where(first, q, -q)
    g10, g01 = np.where(first, -p, p), np.where(first, -q, q)
    return dict(f00=level + g00, f10=level + g10, f11=level + g11, f01=level + g01,
                level=float(level))


def _rules_disagree(f00, f10, f11, f01, level):
    """Where the midpoint rule and the saddle value decide a saddle cell differently."""
    with np.errstate(divide="ignore", invalid="ignore"):
        saddle = (f00 * f11 - f01 * f10) / (f00 + f11 - f01 - f10)
    return (saddle >= level) != ((f00 + f10 + f11 + f01) / 4.0 >= level)


def _ambiguous_disagreements(image, level) -> int:
    """Saddle cells (cases 5 and 10) of ``image`` that the midpoint rule decides wrongly."""
    f = np.asarray(image, dtype=np.float64)
    f00, f10, f11, f01 = f[:-1, :-1], f[1:, :-1], f[1:, 1:], f[:-1, 1:]
    pos = [v >= level for v in (f00, f10, f11, f01)]
    saddle = ((pos[0] == pos[2]) & (pos[1] == pos[3]) & (pos[0] != pos[1]))
    return int(np.count_nonzero(saddle & _rules_disagree(f00, f10, f11, f01, level)))


def _bumps_image(rng):
    """Smooth bumps whose saddle cells (if any) every decider resolves alike."""
    while True:
        image = _bumps(rng, (int(rng.integers(25, 36)), int(rng.integers(20, 31))))
        level = float(rng.uniform(0.1, 0.4))
        if _ambiguous_disagreements(image, level) == 0:
            return dict(image=image, level=level)


def _noise_with_saddles(rng):
    """Noise with saddle cells, at least one decided wrongly by the midpoint rule."""
    while True:
        image = rng.random((int(rng.integers(12, 19)), int(rng.integers(12, 19))))
        if _ambiguous_disagreements(image, 0.5) > 0:
            return dict(image=image, level=0.5)


def _on_level_image(rng):
    """A border below the level and interior values below, above or exactly at it."""
    while True:
        level = float(rng.uniform(-2.0, 2.0))
        shape = (int(rng.integers(5, 9)), int(rng.integers(5, 9)))
        image = level - rng.uniform(0.2, 1.0, shape)
        inner = (shape[0] - 2, shape[1] - 2)
        image[1:-1, 1:-1] = level + rng.choice([-1.0, 0.0, 1.0], inner, p=[0.3, 0.4, 0.3]) \
            * rng.uniform(0.2, 1.0, inner)
        if np.any(image == level) and _ambiguous_disagreements(image, level) == 0:
            return dict(image=image, level=level)


def _on_level_values(rng):
    level = float(rng.uniform(-2.0, 2.0))
    shape = (int(rng.integers(4, 10)), int(rng.integers(4, 10)))
    image = level + rng.choice([-1.0, 0.0, 1.0], shape) * rng.uniform(0.1, 2.0, shape)
    return dict(image=image, level=level)


def _isolated_on_level(rng):
    """Below-level noise with a few isolated grid points exactly at the level (their
    vertices collapse onto the point: lines with fewer than two distinct points, dropped)
    and a bump above it, on a non-square grid."""
    while True:
        level = float(rng.uniform(-2.0, 2.0))
        ni, nj = int(rng.integers(6, 10)), int(rng.integers(6, 10))
        if ni == nj:
            nj += 1
        image = level - rng.uniform(0.2, 1.0, (ni, nj))
        for _ in range(int(rng.integers(1, 4))):
            i, j = int(rng.integers(1, ni - 1)), int(rng.integers(1, nj - 1))
            if np.all(image[i - 1:i + 2, j - 1:j + 2] < level):
                image[i, j] = level
        i, j = int(rng.integers(1, ni - 2)), int(rng.integers(1, nj - 2))
        if np.all(image[i - 1:i + 3, j - 1:j + 3] < level):
            image[i:i + 2, j:j + 2] = level + rng.uniform(0.2, 1.0, (2, 2))
        if np.any(image == level) and _ambiguous_disagreements(image, level) == 0:
            return dict(image=image, level=level)


def _decreasing_and_on_level(rng):
    """Edges with f0 > f1, f0 at the level and f1 at the level, mixed."""
    n = int(rng.integers(6, 20))
    level = float(rng.uniform(-2.0, 2.0))
    f0 = level + rng.uniform(0.01, 2.0, n)
    f1 = level - rng.uniform(0.01, 2.0, n)
    up = rng.random(n) < 0.3
    f0[up], f1[up] = f1[up], f0[up]
    f0[0], f1[1] = level, level
    order = rng.permutation(n)
    return dict(p0=rng.normal(size=(n, 2)), p1=rng.normal(size=(n, 2)), f0=f0[order],
                f1=f1[order], level=level)


def _f0_at_the_level(rng):
    n = int(rng.integers(2, 12))
    level = float(rng.uniform(-2.0, 2.0))
    return dict(p0=rng.normal(size=(n, 2)), p1=rng.normal(size=(n, 2)), f0=np.full(n, level),
                f1=level + rng.uniform(0.1, 3.0, n) * rng.choice([-1.0, 1.0], n), level=level)


def _bumps(rng, shape, n=5):
    i, j = np.meshgrid(np.linspace(0, 1, shape[0]), np.linspace(0, 1, shape[1]),
                       indexing="ij")
    out = np.zeros(shape)
    for _ in range(n):
        ci, cj = rng.random(2)
        out += rng.choice([-1.0, 1.0]) * np.exp(-((i - ci) ** 2 + (j - cj) ** 2) / 0.05)
    return out


_TOPO = vr.datasets.topography(shape=(24, 24), rng=3).values
_BLOB = np.array([[0.0, 0.0, 0.0, 0.0],
                  [0.0, 2.0, 3.0, 0.0],
                  [0.0, 1.0, 2.0, 0.0],
                  [0.0, 0.0, 0.0, 0.0]])
# two peaks meeting diagonally: a saddle cell between (1, 1) and (2, 2)
_SADDLE_JOINED = np.array([[0.0, 0.0, 0.0, 0.0],
                           [0.0, 3.0, 0.5, 0.0],
                           [0.0, 0.5, 3.0, 0.0],
                           [0.0, 0.0, 0.0, 0.0]])
# non-square and not symmetric under transposition, so a transposed result shows
_ON_LEVEL = np.array([[0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                      [0.0, 0.5, 0.9, 0.5, 0.2, 0.0],
                      [0.0, 0.1, 0.5, 0.7, 0.5, 0.0],
                      [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]])
# an isolated grid point exactly at the level (its line collapses to a point: dropped),
# a bump above it and two bump corners at the level
_ISOLATED_ON_LEVEL = np.array([[0.0, 0.0, 0.0, 0.0, 0.0],
                               [0.0, 1.0, 0.0, 0.0, 0.0],
                               [0.0, 0.0, 0.0, 2.0, 1.0],
                               [0.0, 0.0, 0.0, 1.0, 0.0]])
# saddle cells whose saddle value is exactly the level (connected), on a 3 x 5 grid
_SADDLE_AT_LEVEL = np.array([[0.0, 0.0, 0.0, 0.0, 0.0],
                             [0.0, 1.5, 0.5, 0.75, 0.0],
                             [0.0, 0.5, 1.5, 1.25, 0.0],
                             [0.0, 0.0, 0.0, 0.0, 0.0]])
_SADDLE_SEPARATED = np.array([[0.0, 0.0, 0.0, 0.0],
                              [0.0, 1.5, 0.0, 0.0],
                              [0.0, 0.0, 1.5, 0.0],
                              [0.0, 0.0, 0.0, 0.0]])


# --------------------------------------------------------------------------- #
# Wenger's properties of a marching-squares isoline                          #
# --------------------------------------------------------------------------- #

#: Properties 1-4 of Wenger, *Isosurfaces* (2013), section 2.2, in the words of
#: lesson 03. "Negative" edge: both ends < level; "strictly positive": both > level.
WENGER_PROPERTIES = {
    1: "the isoline is piecewise linear: straight segments, each inside one grid square, "
       "meeting only at their end points",
    2: "the vertices of the isoline lie on grid edges",
    3: "the isoline intersects every bipolar grid edge at exactly one point",
    4: "the isoline does not intersect any negative or strictly positive grid edge",
}


@dataclass(frozen=True)
class PropertyCheck:
    """The verdict on one of Wenger's properties.

    Attributes
    ----------
    number : int
        1 to 4, the key in :data:`WENGER_PROPERTIES`.
    statement : str
        The property, in words.
    passed : bool
        Whether the isoline has it.
    detail : str
        What was counted, and the first offending edge, segment or point.
    """

    number: int
    statement: str
    passed: bool
    detail: str

    def __str__(self) -> str:
        verdict = "holds" if self.passed else "FAILS"
        return f"Property {self.number} {verdict}: {self.statement}. {self.detail}"


def _edge_hits(coord, across, n_along, n_across, atol):
    """Grid edges that points lie on, for edges along one axis.

    ``coord`` is the coordinate along the edges' axis (``n_along`` grid points),
    ``across`` the other one (``n_across`` grid points). Returns (point, c, r)
    with the point on the edge from (c, r) to (c + 1, r) in these axes.
    """
    r = np.rint(across)
    on_line = (np.abs(across - r) <= atol) & (r >= 0) & (r <= n_across - 1)
    point, c = [], []
    base = np.floor(coord).astype(np.int64)
    for shift in (-1, 0, 1):
        cand = base + shift
        ok = (on_line & (cand >= 0) & (cand <= n_along - 2)
              & (coord >= cand - atol) & (coord <= cand + 1 + atol))
        point.append(np.flatnonzero(ok))
        c.append(cand[ok])
    point = np.concatenate(point)
    return point, np.concatenate(c), r[point].astype(np.int64)


def _segments_cross(p, q, a, b, atol):
    """Whether segments pq and ab share a point that is not an end point of both."""
    def cross(o, u, v):
        return (u[0] - o[0]) * (v[1] - o[1]) - (u[1] - o[1]) * (v[0] - o[0])

    def near_segment(x, s, t):  # x within atol of segment st
        d = t - s
        w = float(d @ d)
        u = 0.0 if w == 0.0 else min(1.0, max(0.0, float((x - s) @ d) / w))
        return float(np.hypot(*(s + u * d - x))) <= atol

    def is_end(x, s, t):
        return min(np.hypot(*(x - s)), np.hypot(*(x - t))) <= atol

    # an end point of one touching the other anywhere but at its end points
    for x, (s, t) in ((p, (a, b)), (q, (a, b)), (a, (p, q)), (b, (p, q))):
        if near_segment(x, s, t) and not is_end(x, s, t):
            return True
    d1, d2 = cross(a, b, p), cross(a, b, q)
    d3, d4 = cross(p, q, a), cross(p, q, b)
    scale = atol * (np.hypot(*(b - a)) + np.hypot(*(q - p)))
    proper = ((d1 > scale and d2 < -scale) or (d1 < -scale and d2 > scale)) and \
             ((d3 > scale and d4 < -scale) or (d3 < -scale and d4 > scale))
    if proper:
        return True
    # the same segment twice (or reversed): they overlap along their whole length
    return bool(is_end(p, a, b) and is_end(q, a, b) and np.hypot(*(p - q)) > atol)


def wenger_properties(lines, image, level, *, atol=1e-9):
    """Check Wenger's properties 1-4 on a marching-squares isoline.

    Parameters
    ----------
    lines : sequence of (n, 2) array_like of float
        The isoline as polylines of ``[i, j]`` points in index coordinates
        (unit spacing, origin 0), what lesson 03's ``marching_squares`` returns.
    image : (ni, nj) array_like of float
        The samples, ``image[i, j]`` at the point ``(i, j)``; finite, at least 2 x 2.
    level : float
        The isovalue; a grid point is positive when its value is ``>= level``.
    atol : float, optional, keyword-only
        Distance within which a point counts as lying on an edge and two
        points as the same point.

    Returns
    -------
    list of PropertyCheck
        Properties 1, 2, 3 and 4 (:data:`WENGER_PROPERTIES`), each with a
        verdict and what was counted. Malformed lines (not an ``(n, 2)``
        array of finite numbers with ``n >= 2``) fail every property.

    Notes
    -----
    An edge is *bipolar* when one end is positive and the other negative,
    *negative* when both ends are ``< level`` and *strictly positive* when
    both are ``> level``. The isoline meets an edge at the vertices on it and
    along any segment lying on it (then at infinitely many points). An edge
    with an end exactly at the level is neither negative nor strictly
    positive: the isoline may touch it at that end. A grid point whose value
    is exactly the level belongs to the isoline (``f = level`` there) even
    where no line is left through it (a line that collapses onto one such
    point is dropped by the lesson's convention). Properties 3 and 4 are
    counted on the vertices, which is complete once property 1 holds (a
    segment inside one grid square meets the square's edges only at its end
    points, unless it lies on one).

    References
    ----------
    R. Wenger, *Isosurfaces: Geometry, Topology, and Algorithms*, CRC Press,
    2013, section 2.2, properties 1-4. :DOI:`10.1201/b15025`
    """
    f = np.asarray(image)
    if f.ndim != 2 or min(f.shape) < 2 or f.dtype.kind not in "biuf":
        raise ValueError(f"image must be a 2D numeric array of at least 2 x 2, got "
                         f"shape {f.shape} and dtype {f.dtype}")
    f = f.astype(np.float64)
    if not np.all(np.isfinite(f)):
        raise ValueError("image must be finite (no NaN or infinity)")
    if isinstance(level, (bool, np.bool_)) or not np.isfinite(np.float64(level)):
        raise ValueError(f"level must be a finite number, got {level!r}")
    level = float(level)
    if isinstance(atol, (bool, np.bool_)) or not (np.isfinite(atol) and atol >= 0):
        raise ValueError(f"atol must be a finite number >= 0, got {atol!r}")
    ni, nj = f.shape

    def verdicts(ok, details):
        return [PropertyCheck(k, WENGER_PROPERTIES[k], bool(o), d)
                for k, o, d in zip((1, 2, 3, 4), ok, details)]

    arrays = []
    for k, line in enumerate(lines):
        try:
            arr = np.asarray(line, dtype=np.float64)
        except (TypeError, ValueError):
            arr = None
        if arr is None or arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] < 2 \
                or not np.all(np.isfinite(arr)):
            what = f"line {k} is not an (n, 2) array of n >= 2 finite numbers"
            return verdicts([False] * 4, [what] * 4)
        arrays.append(arr)
    points = np.concatenate(arrays) if arrays else np.zeros((0, 2))
    seg_p = np.concatenate([a[:-1] for a in arrays]) if arrays else np.zeros((0, 2))
    seg_q = np.concatenate([a[1:] for a in arrays]) if arrays else np.zeros((0, 2))
    n_seg = len(seg_p)

    # property 1: straight segments, each in one grid square, meeting only at end points
    problems = []
    length = np.hypot(*(seg_q - seg_p).T)
    if np.any(length <= atol):
        s = int(np.argmax(length <= atol))
        problems.append(f"segment {s} at {seg_p[s].tolist()} has length 0")
    lo, hi = np.minimum(seg_p, seg_q), np.maximum(seg_p, seg_q)
    square = np.clip(np.floor(lo + atol).astype(np.int64), 0, [ni - 2, nj - 2])
    inside = np.all((lo >= square - atol) & (hi <= square + 1 + atol), axis=1)
    if not np.all(inside):
        s = int(np.argmin(inside))
        problems.append(f"segment {s} from {seg_p[s].tolist()} to {seg_q[s].tolist()} "
                        f"is not inside one grid square")
    by_square: dict = {}
    for s in np.flatnonzero(inside):
        by_square.setdefault((int(square[s, 0]), int(square[s, 1])), []).append(int(s))
    def on_level_edge(s):
        # a grid edge whose two ends are at the level is part of the level set; the two
        # squares that share it may both contribute it (Wenger's degenerate case)
        ends = np.rint([seg_p[s], seg_q[s]])
        if np.abs(ends - [seg_p[s], seg_q[s]]).max() > atol \
                or np.abs(ends[0] - ends[1]).sum() != 1 \
                or np.any(ends < 0) or np.any(ends > [ni - 1, nj - 1]):
            return False
        (a, b), (c, d) = ends.astype(np.int64)
        return f[a, b] == level and f[c, d] == level

    crossing = None
    for members in by_square.values():
        for x, s in enumerate(members):
            for t in members[x + 1:]:
                if crossing is None and _segments_cross(seg_p[s], seg_q[s], seg_p[t],
                                                        seg_q[t], atol) \
                        and not (on_level_edge(s) and on_level_edge(t)):
                    crossing = (s, t)
    if crossing is not None:
        problems.append(f"segments {crossing[0]} and {crossing[1]} meet at a point that is "
                        f"not an end point of both")
    p1 = (not problems, "; ".join(problems) if problems else
          f"{len(arrays)} line(s), {n_seg} segment(s), each inside one grid square")

    # property 2: every vertex on a grid edge
    hits_i = _edge_hits(points[:, 0], points[:, 1], ni, nj, atol)   # edges along i
    hits_j = _edge_hits(points[:, 1], points[:, 0], nj, ni, atol)   # edges along j
    on_edge = np.zeros(len(points), dtype=bool)
    on_edge[hits_i[0]] = True
    on_edge[hits_j[0]] = True
    if np.all(on_edge):
        p2 = (True, f"all {len(points)} vertices lie on grid edges")
    else:
        v = int(np.argmin(on_edge))
        p2 = (False, f"{int(np.count_nonzero(~on_edge))} vertex(es) off the grid edges, "
                     f"e.g. {points[v].tolist()}")

    # distinct points of the isoline on every edge, and segments lying on an edge; a grid
    # point at the level is on the isoline (f = level there) even where no line is left
    at_level = np.argwhere(f == level).astype(np.float64)
    known = np.concatenate([points, at_level])
    hits_i = _edge_hits(known[:, 0], known[:, 1], ni, nj, atol)
    hits_j = _edge_hits(known[:, 1], known[:, 0], nj, ni, atol)
    count = {}
    for axis, (pt, c, r) in enumerate((hits_i, hits_j)):
        param = known[pt, axis]
        for key, x in zip(zip(c.tolist(), r.tolist()), param.tolist()):
            count.setdefault((axis, key), []).append(x)
    for key, xs in count.items():
        xs.sort()
        count[key] = 1 + sum(1 for a, b in zip(xs, xs[1:]) if b - a > atol)
    for s in range(n_seg):
        for axis in (0, 1):
            other = 1 - axis
            r = round(seg_p[s, other])
            if abs(seg_p[s, other] - r) <= atol and abs(seg_q[s, other] - r) <= atol:
                a, b = sorted((seg_p[s, axis], seg_q[s, axis]))
                n_along = (ni, nj)[axis]
                for c in range(max(int(np.floor(a + atol)), 0),
                               min(int(np.ceil(b - atol)), n_along - 1)):
                    count[(axis, (c, r))] = np.inf     # the segment runs along the edge

    def ends(axis, c, r):
        return (f[c, r], f[c + 1, r]) if axis == 0 else (f[r, c], f[r, c + 1])

    def name(axis, c, r):
        a, b = ((c, r), (c + 1, r)) if axis == 0 else ((r, c), (r, c + 1))
        return f"edge {a}-{b}"

    edges = [(0, c, r) for c in range(ni - 1) for r in range(nj)] + \
            [(1, c, r) for c in range(nj - 1) for r in range(ni)]
    bipolar, wrong3, wrong4, quiet = 0, [], [], 0
    for axis, c, r in edges:
        f0, f1 = ends(axis, c, r)
        hits = count.get((axis, (c, r)), 0)
        if (f0 >= level) != (f1 >= level):
            bipolar += 1
            if hits != 1:
                wrong3.append((name(axis, c, r), hits))
        elif (f0 < level and f1 < level) or (f0 > level and f1 > level):
            quiet += 1
            if hits:
                wrong4.append((name(axis, c, r), hits))

    def describe(wrong):
        e, h = wrong[0]
        h = "infinitely many" if h == np.inf else str(h)
        return f"{len(wrong)} wrong, e.g. {e} met at {h} point(s)"

    p3 = (not wrong3, f"{bipolar} bipolar edge(s), each met once" if not wrong3
          else f"{bipolar} bipolar edge(s), {describe(wrong3)}")
    p4 = (not wrong4, f"{quiet} negative or strictly positive edge(s), none met" if not wrong4
          else f"{quiet} negative or strictly positive edge(s), {describe(wrong4)}")
    return verdicts(*zip(p1, p2, p3, p4))


ASSIGNMENT = Assignment(
    "marching-squares", lesson="03",
    title="Marching squares: cases, edge vertices, saddles and isolines", tasks=[
        Task("ms_case_index(image, level)", reference=_case_index, compare=compare.EXACT,
             dtype=False, cases=[
            case("one positive corner", image=[[1.0, 0.0], [0.0, 0.0]], level=0.5),
            case("every corner alone", image=[[0.0, 1.0, 0.0], [1.0, 0.0, 1.0],
                                             [0.0, 1.0, 0.0]], level=0.5),
            random_case("random", seed=50, make=lambda rng: dict(
                image=rng.random((6, 8)), level=0.5)),
            case("values equal to the level are positive", image=_ON_LEVEL, level=0.5),
            case("integer image", image=np.array([[0, 2, 1, 3], [1, 1, 0, 2], [3, 0, 2, 1]]),
                 level=1.0),
            hidden_case("values exactly at the level are positive", make=_on_level_values),
            hidden_case("integers", make=lambda rng: dict(
                image=rng.integers(0, 4, size=(int(rng.integers(5, 12)),
                                           int(rng.integers(5, 12)))).astype(np.float64),
                level=float(rng.integers(1, 3)))),
        ], hint="bit 0: corner (i, j), bit 1: (i+1, j), bit 2: (i+1, j+1), bit 3: "
                "(i, j+1); a corner is positive when its value is >= level"),
        Task("ms_edge_vertex(p0, p1, f0, f1, level)", reference=_edge_vertex,
             compare=compare.ROUNDING, cases=[
            case("midpoint", p0=[[0.0, 0.0]], p1=[[1.0, 0.0]], f0=[0.0], f1=[2.0],
                 level=1.0),
            random_case("random edges", seed=52, make=lambda rng: dict(
                p0=rng.random((20, 2)), p1=rng.random((20, 2)),
                f0=rng.random(20), f1=1.0 + rng.random(20), level=1.0)),
            case("f0 > f1 and values at the level",
                 p0=[[0.0, 0.0], [2.0, 1.0], [1.0, 3.0], [0.0, 1.0]],
                 p1=[[1.0, 0.0], [2.0, 2.0], [0.0, 3.0], [1.0, 1.0]],
                 f0=[3.0, 1.0, 2.5, 0.0], f1=[0.0, 0.0, 1.0, 1.0], level=1.0),
            hidden_case("f0 exactly at the level", make=_f0_at_the_level),
            hidden_case("f0 > f1, f0 or f1 at the level", make=_decreasing_and_on_level),
            hidden_case("decreasing values", make=lambda rng: (lambda level: dict(
                p0=rng.normal(size=(30, 2)), p1=rng.normal(size=(30, 2)),
                f0=level + 0.01 + rng.random(30), f1=level - 0.01 - rng.random(30),
                level=level))(float(rng.uniform(-2.0, 2.0)))),
        ], hint="t = (level - f0) / (f1 - f0), vertex p0 + t (p1 - p0) for every row"),
        Task("asymptotic_decider(f00, f10, f11, f01, level)", reference=_asymptotic_decider,
             compare=compare.EXACT, dtype=False, cases=[
            case("connected and not", f00=[3.0, 1.5], f10=[0.5, 0.0], f11=[3.0, 1.5],
                 f01=[0.5, 0.0], level=1.0),
            random_case("random, positives on (0,0)-(1,1)", seed=54,
                        make=lambda rng: _saddles(rng, 40, diagonal="00-11")),
            random_case("random, positives on (1,0)-(0,1)", seed=55,
                        make=lambda rng: _saddles(rng, 40, diagonal="10-01")),
            case("saddle value equal to the level: connected",
                 f00=[1.5, 0.5, 1.25, 0.75], f10=[0.5, 1.5, 0.75, 1.25],
                 f11=[1.5, 0.5, 1.25, 0.75], f01=[0.5, 1.5, 0.75, 1.25], level=1.0),
            hidden_case("saddle exactly at the level is connected",
                        make=_saddles_at_the_level),
            hidden_case("many saddles", make=_many_saddles),
        ], hint="write the bilinear interpolant as a + b u + c v + d u v, find the point "
                "where both partial derivatives vanish and evaluate it there; connected "
                "when that saddle value is >= level"),
        Task("marching_squares(image, level)", reference=_marching_squares,
             compare=compare.polylines(atol=1e-9), points=3.0, dtype=False, time_limit=60.0, cases=[
            case("one blob", image=_BLOB, level=1.5),
            case("border crossings (open lines)", image=np.add.outer(
                np.arange(5.0), np.arange(4.0)), level=3.5),
            case("saddle, connected", image=_SADDLE_JOINED, level=1.0),
            case("saddle, separated", image=_SADDLE_SEPARATED, level=1.0),
            case("topography", image=_TOPO, level=0.0),
            case("grid values equal to the level", image=_ON_LEVEL, level=0.5),
            case("an isolated grid point at the level", image=_ISOLATED_ON_LEVEL,
                 level=1.0),
            case("saddles at the level, non-square", image=_SADDLE_AT_LEVEL, level=1.0),
            case("saddle, separated, transposed", image=_SADDLE_SEPARATED[:, ::-1][:3],
                 level=1.0),
            hidden_case("random bumps", make=_bumps_image),
            hidden_case("noise, many saddles", make=_noise_with_saddles),
            hidden_case("grid values exactly at the level", make=_on_level_image),
            hidden_case("isolated grid points at the level", make=_isolated_on_level),
        ], hint="one vertex per bipolar edge; join segments through shared edges; "
                "resolve cases 5 and 10 with the asymptotic decider; close loops by "
                "repeating the first point"),
    ],
)
