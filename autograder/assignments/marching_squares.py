"""Assignment "marching-squares" (lesson 03): case indices, edge vertices, the
asymptotic decider and a whole marching-squares isoline extractor.

Unit spacing and origin 0; a grid point is positive when its value is
``>= level``.
"""

from __future__ import annotations

import numpy as np

import volvis_ref as vr
from autograder import compare
from autograder.assignments import Assignment, Task, case, random_case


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


def _saddles(rng, n, *, diagonal):
    """``n`` saddle cells: (f00, f11) >= level > (f10, f01) or the other way round."""
    hi = 1.0 + rng.random((n, 2))
    lo = rng.random((n, 2))
    if diagonal == "00-11":
        return dict(f00=hi[:, 0], f11=hi[:, 1], f10=lo[:, 0], f01=lo[:, 1], level=1.0)
    return dict(f10=hi[:, 0], f01=hi[:, 1], f00=lo[:, 0], f11=lo[:, 1], level=1.0)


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
_SADDLE_SEPARATED = np.array([[0.0, 0.0, 0.0, 0.0],
                              [0.0, 1.5, 0.0, 0.0],
                              [0.0, 0.0, 1.5, 0.0],
                              [0.0, 0.0, 0.0, 0.0]])
# values exactly at the level: grid points on the isoline
_ON_LEVEL = np.array([[0.0, 0.0, 0.0, 0.0, 0.0],
                      [0.0, 1.0, 2.0, 1.0, 0.0],
                      [0.0, 2.0, 1.0, 0.0, 0.0],
                      [0.0, 1.0, 0.0, 2.0, 0.0],
                      [0.0, 0.0, 0.0, 0.0, 0.0]])

ASSIGNMENT = Assignment(
    "marching-squares",
    title="Marching squares: cases, edge vertices, saddles and isolines",
    lesson="03",
    blocked=("volvis_ref.contour",),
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
                case("values exactly at the level are positive", hidden=True,
                     image=_ON_LEVEL, level=1.0),
                random_case("integers", hidden=True, seed=51, make=lambda rng: dict(
                    image=rng.integers(0, 3, size=(9, 7)).astype(np.float64), level=1.0)),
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
                case("f0 exactly at the level", hidden=True, p0=[[2.0, 3.0], [1.0, 1.0]],
                     p1=[[3.0, 3.0], [1.0, 2.0]], f0=[1.0, 1.0], f1=[0.0, 4.0], level=1.0),
                random_case("decreasing values", hidden=True, seed=53, make=lambda rng: dict(
                    p0=rng.normal(size=(30, 2)), p1=rng.normal(size=(30, 2)),
                    f0=2.0 + rng.random(30), f1=-rng.random(30), level=0.5)),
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
                case("saddle exactly at the level is connected", hidden=True,
                     f00=[2.0, 0.0], f10=[0.0, 2.0], f11=[2.0, 0.0], f01=[0.0, 2.0],
                     level=1.0),
                random_case("many saddles", hidden=True, seed=56,
                            make=lambda rng: _saddles(rng, 300, diagonal="10-01")),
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
                random_case("random bumps", hidden=True, seed=57, make=lambda rng: dict(
                    image=_bumps(rng, (30, 25)), level=0.2)),
                random_case("noise, many saddles", hidden=True, seed=58,
                            make=lambda rng: dict(image=rng.random((15, 15)), level=0.5)),
                case("grid values exactly at the level", hidden=True, image=_ON_LEVEL,
                     level=1.0),
            ],
            compare=compare.polylines(atol=1e-9),
            hint="one vertex per bipolar edge; join segments through shared edges; "
                 "resolve cases 5 and 10 with the asymptotic decider; close loops by "
                 "repeating the first point",
        ),
    ],
)
