"""Assignment "marching-squares" (lesson 03): case indices, edge vertices, the
asymptotic decider and a whole marching-squares isoline extractor.

Unit spacing and origin 0; a grid point is positive when its value is
``>= level``.
"""

from __future__ import annotations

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


ASSIGNMENT = Assignment(
    "marching-squares",
    title="Marching squares: cases, edge vertices, saddles and isolines",
    lesson="03",
    tasks=[
        Task(
            "ms_case_index(image, level)",
            reference=_case_index,
            dtype=False,
            cases=[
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
            ],
            compare=compare.arrays(rtol=0.0, atol=0.0),
            hint="bit 0: corner (i, j), bit 1: (i+1, j), bit 2: (i+1, j+1), bit 3: "
                 "(i, j+1); a corner is positive when its value is >= level",
        ),
        Task(
            "ms_edge_vertex(p0, p1, f0, f1, level)",
            reference=_edge_vertex,
            cases=[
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
            ],
            compare=compare.arrays(rtol=1e-12, atol=1e-12),
            hint="t = (level - f0) / (f1 - f0), vertex p0 + t (p1 - p0) for every row",
        ),
        Task(
            "asymptotic_decider(f00, f10, f11, f01, level)",
            reference=_asymptotic_decider,
            dtype=False,
            cases=[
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
            ],
            compare=compare.arrays(rtol=0.0, atol=0.0),
            hint="saddle = (f00 f11 - f01 f10) / (f00 + f11 - f01 - f10); connected "
                 "when saddle >= level",
        ),
        Task(
            "marching_squares(image, level)",
            reference=_marching_squares,
            points=3.0,
            time_limit=60.0,
            dtype=False,
            cases=[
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
            ],
            compare=compare.polylines(atol=1e-9),
            hint="one vertex per bipolar edge; join segments through shared edges; "
                 "resolve cases 5 and 10 with the asymptotic decider; close loops by "
                 "repeating the first point",
        ),
    ],
)
