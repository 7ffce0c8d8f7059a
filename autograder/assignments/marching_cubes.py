"""Assignment "marching-cubes" (lesson 04): the case index of every cube, the
vertex on a bipolar edge, the asymptotic decider on an ambiguous face and a
whole marching cubes with the classic table.

Unit spacing, origin 0; a grid point is positive when its value is
``>= level``. The eight corners of cube ``(i, j, k)`` are numbered in VTK
order (bottom face counter-clockwise, then the top face), corner ``v`` at
offset ``VTK_CORNERS[v]`` from ``(i, j, k)``:

======  ==========  ======  ==========
corner  offset      corner  offset
======  ==========  ======  ==========
0       (0, 0, 0)   4       (0, 0, 1)
1       (1, 0, 0)   5       (1, 0, 1)
2       (1, 1, 0)   6       (1, 1, 1)
3       (0, 1, 0)   7       (0, 1, 1)
======  ==========  ======  ==========

Bit ``v`` of the case index is set when corner ``v`` is positive.
(``volvis_ref.contour.mc_tables`` numbers corners differently, in C order;
the references below do not use it.) Edge ``e`` joins the corners
``VTK_EDGES[e]``; the lesson gives the classic table ``MC_TRIANGLES`` in that
numbering.

``marching_cubes(volume, level)`` returns ``(vertices, faces)`` on the unit
grid and is compared as a mesh (Hausdorff distance, area, topology) with
``volvis_ref.contour.marching_cubes``; its cases have no ambiguous face and no
interior ambiguity, so any consistent classic table gives the reference's
topology (a test checks that the ``"lorensen"`` and ``"topological"`` methods
agree there).
"""

from __future__ import annotations

import numpy as np

from autograder import compare
from autograder.assignments import Assignment, Task, case, random_case

VTK_CORNERS = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                        [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], dtype=np.int64)
VTK_EDGES = np.array([[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4],
                      [0, 4], [1, 5], [2, 6], [3, 7]], dtype=np.int64)


def _mc_case_index(volume, level):
    f = np.asarray(volume, dtype=np.float64)
    ni, nj, nk = f.shape
    out = np.zeros((ni - 1, nj - 1, nk - 1), dtype=np.int64)
    for v, (a, b, c) in enumerate(VTK_CORNERS):
        corner = f[a:ni - 1 + a, b:nj - 1 + b, c:nk - 1 + c]
        out |= (corner >= level).astype(np.int64) << v
    return out


def _mc_edge_vertex(p0, p1, f0, f1, level):
    p0 = np.asarray(p0, dtype=np.float64)
    p1 = np.asarray(p1, dtype=np.float64)
    f0 = np.asarray(f0, dtype=np.float64)
    f1 = np.asarray(f1, dtype=np.float64)
    t = (level - f0) / (f1 - f0)
    return p0 + t[:, None] * (p1 - p0)


def _face_saddle_decider(f00, f10, f11, f01, level):
    # shifted values; the positive diagonal is joined when its product wins
    a, b, c, d = (np.asarray(x, dtype=np.float64) - level for x in (f00, f10, f11, f01))
    first_positive = a >= 0
    return np.where(first_positive, a * c >= b * d, b * d >= a * c)


def _ambiguous_faces(rng, n, level=0.0):
    """n random faces whose diagonals alternate in sign around ``level``."""
    mag = rng.uniform(0.05, 2.0, (n, 4))
    sign = np.where(rng.random(n) < 0.5, 1.0, -1.0)[:, None] * np.array([1.0, -1.0, 1.0, -1.0])
    f = level + sign * mag
    return dict(f00=f[:, 0], f10=f[:, 1], f11=f[:, 2], f01=f[:, 3], level=level)


def _edges(rng, n, level=0.0):
    """n random bipolar edges of the unit grid (p1 = p0 + a unit step)."""
    p0 = rng.integers(0, 10, (n, 3)).astype(np.float64)
    p1 = p0 + np.eye(3)[rng.integers(0, 3, n)]
    f0 = level + rng.uniform(0.01, 2.0, n) * np.where(rng.random(n) < 0.5, 1.0, -1.0)
    f1 = level - np.sign(f0 - level) * rng.uniform(0.01, 2.0, n)
    return dict(p0=p0, p1=p1, f0=f0, f1=f1, level=level)


def _marching_cubes(volume, level):
    import volvis_ref as vr

    return vr.contour.marching_cubes(np.asarray(volume, dtype=np.float64), level,
                                     normals=False)


def _grid(shape):
    return np.stack(np.meshgrid(*[np.arange(float(n)) for n in shape], indexing="ij"), -1)


def _ball(shape=(12, 12, 12), center=(5.4, 5.6, 5.3), radius=4.3):
    return radius - np.linalg.norm(_grid(shape) - center, axis=-1)


def _torus(shape=(16, 15, 12), center=(7.3, 7.1, 5.6), big=4.6, small=2.1):
    p = _grid(shape) - center
    return small - np.hypot(np.hypot(p[..., 0], p[..., 1]) - big, p[..., 2])


def _tangle(shape=(20, 20, 20)):
    p = (_grid(shape) - 9.5) / 3.4
    return -(np.sum(p ** 4 - 5 * p ** 2, axis=-1) + 11.8)


MESH_CASES_NO_AMBIGUITY = {
    "ball": (_ball, 0.0),
    "torus": (_torus, 0.0),
    "tangle (genus 5)": (_tangle, 0.0),
    "ellipsoid": (lambda: 1.0 - np.sum(((_grid((13, 11, 14)) - (6.2, 5.1, 6.6))
                                        / (5.1, 3.3, 4.2)) ** 2, axis=-1), 0.0),
    "cut by the border": (lambda: -np.linalg.norm(_grid((12, 12, 12)), axis=-1), -6.5),
}


_SINGLE = np.zeros((2, 2, 2))
_SINGLE[1, 0, 0] = 1.0                      # corner 1 only: case 2
_TOP = np.zeros((2, 2, 2))
_TOP[:, :, 1] = 1.0                         # corners 4..7: case 240
_CORNER7 = np.zeros((2, 2, 2))
_CORNER7[0, 1, 1] = 1.0                     # corner 7 only: case 128
_AT_LEVEL = np.full((2, 3, 2), 0.5)         # every value equals the level: all positive
_X = np.arange(5.0)
_BALL = (_X[:, None, None] - 2) ** 2 + (_X[None, :, None] - 2) ** 2 + (_X[None, None, :] - 2) ** 2

ASSIGNMENT = Assignment(
    "marching-cubes",
    title="Marching cubes: case indices, edge vertices and the asymptotic decider",
    lesson="04",
    blocked=("volvis_ref.contour", "skimage"),
    tasks=[
        Task(
            "mc_case_index(volume, level)",
            reference=_mc_case_index,
            cases=[
                case("corner 1 only", volume=_SINGLE, level=0.5),
                case("top face", volume=_TOP, level=0.5),
                random_case("random", seed=40, make=lambda rng: dict(
                    volume=rng.random((4, 5, 3)), level=0.5)),
                case("corner 7 only", hidden=True, volume=_CORNER7, level=0.5),
                case("values equal to the level are positive", hidden=True,
                     volume=_AT_LEVEL, level=0.5),
                case("a ball (inside is low: level below)", hidden=True, volume=_BALL,
                     level=2.5),
                random_case("random, larger", hidden=True, seed=41, make=lambda rng: dict(
                    volume=rng.normal(size=(6, 4, 7)), level=0.1)),
            ],
            compare=compare.arrays(rtol=0.0, atol=0.0),
            hint="bit v is set when the corner at offset VTK_CORNERS[v] is >= level: "
                 "(0,0,0),(1,0,0),(1,1,0),(0,1,0),(0,0,1),(1,0,1),(1,1,1),(0,1,1); int64 "
                 "of shape (ni-1, nj-1, nk-1)",
        ),
        Task(
            "mc_edge_vertex(p0, p1, f0, f1, level)",
            reference=_mc_edge_vertex,
            cases=[
                case("midpoint", p0=[[0.0, 0.0, 0.0]], p1=[[1.0, 0.0, 0.0]], f0=[-1.0],
                     f1=[1.0], level=0.0),
                case("a quarter along k", p0=[[2.0, 3.0, 4.0]], p1=[[2.0, 3.0, 5.0]],
                     f0=[1.0], f1=[5.0], level=2.0),
                random_case("random edges", seed=42, make=lambda rng: _edges(rng, 30)),
                case("f0 equals the level: the vertex is p0", hidden=True,
                     p0=[[1.0, 1.0, 1.0], [0.0, 2.0, 0.0]], p1=[[1.0, 2.0, 1.0], [1.0, 2.0, 0.0]],
                     f0=[0.5, 0.5], f1=[-3.0, 2.0], level=0.5),
                random_case("random edges, level 0.3", hidden=True, seed=43,
                            make=lambda rng: _edges(rng, 50, level=0.3)),
                random_case("decreasing along the edge", hidden=True, seed=44,
                            make=lambda rng: dict(p0=np.zeros((20, 3)),
                                                  p1=rng.normal(size=(20, 3)),
                                                  f0=rng.uniform(1, 2, 20),
                                                  f1=rng.uniform(-2, -1, 20), level=0.0)),
            ],
            compare=compare.arrays(rtol=0.0, atol=1e-12),
            hint="t = (level - f0) / (f1 - f0) is measured from p0: p0 + t (p1 - p0), "
                 "shape (n, 3)",
        ),
        Task(
            "face_saddle_decider(f00, f10, f11, f01, level)",
            reference=_face_saddle_decider,
            cases=[
                case("strong positive diagonal: joined", f00=[3.0], f10=[-1.0], f11=[3.0],
                     f01=[-1.0], level=0.0),
                case("weak positive diagonal: separated", f00=[0.5], f10=[-2.0], f11=[0.5],
                     f01=[-2.0], level=0.0),
                random_case("random ambiguous faces", seed=45,
                            make=lambda rng: _ambiguous_faces(rng, 40)),
                case("saddle exactly at the level: joined", hidden=True,
                     f00=[2.5, -0.5], f10=[-0.5, 2.5], f11=[1.0, -0.5], f01=[-0.5, 1.0],
                     level=0.5),
                case("a corner at the level is positive", hidden=True,
                     f00=[1.0], f10=[0.999], f11=[1.0], f01=[0.5], level=1.0),
                random_case("random ambiguous faces, level -0.4", hidden=True, seed=46,
                            make=lambda rng: _ambiguous_faces(rng, 60, level=-0.4)),
            ],
            compare=compare.arrays(rtol=0.0, atol=0.0),
            hint="the saddle of the bilinear interpolant is (f00 f11 - f10 f01) / "
                 "(f00 + f11 - f10 - f01); return saddle >= level (bool), or compare the "
                 "products of the diagonals of the shifted values f - level",
        ),
        Task(
            "marching_cubes(volume, level)",
            reference=_marching_cubes,
            points=2.0,
            dtype=False,
            time_limit=30.0,
            cases=[case(name, hidden=n >= 2, volume=make(), level=level)
                   for n, (name, (make, level)) in enumerate(MESH_CASES_NO_AMBIGUITY.items())],
            compare=compare.meshes(hausdorff_tol=0.25, area_rtol=0.02, topology=True),
            hint="one vertex per bipolar grid edge, shared by the cubes around it (number "
                 "them once per axis), then the triangles of MC_TRIANGLES[case] of each cube, "
                 "as indices into the shared vertices",
        ),
    ],
)
