"""Assignment "dual-contouring" (lesson 05): the QEF vertex, the crossings of a
cell, the surface-nets vertex and the quads of a sign grid.

Unit cells and spacing; a grid point is positive when its value is
``>= level``. The 12 edges of a cell are numbered by axis, then by the
position of their lower end in C order: edge ``e`` runs along axis ``e // 4``
from the corner whose two other offsets (in increasing axis order) are
``((e % 4) // 2, e % 2)``:

====  ==========  ====  ==========  ====  ==========
edge  lower end   edge  lower end   edge  lower end
====  ==========  ====  ==========  ====  ==========
0     (0, 0, 0)   4     (0, 0, 0)   8     (0, 0, 0)
1     (0, 0, 1)   5     (0, 0, 1)   9     (0, 1, 0)
2     (0, 1, 0)   6     (1, 0, 0)   10    (1, 0, 0)
3     (0, 1, 1)   7     (1, 0, 1)   11    (1, 1, 0)
====  ==========  ====  ==========  ====  ==========
"""

from __future__ import annotations

import numpy as np

import volvis_ref as vr
from autograder import compare
from autograder.assignments import Assignment, Task, case, hidden_case, random_case
from volvis_ref.contour.mc_tables import EDGE_AXIS, EDGE_ORIGIN


def _qef_vertex(points, normals):
    return vr.contour.qef_vertex(np.asarray(points, dtype=np.float64),
                                 np.asarray(normals, dtype=np.float64), svd_tol=0.1)


def _cell_crossings(corner_values, level):
    hermite = vr.contour.edge_crossings(np.asarray(corner_values, dtype=np.float64),
                                        float(level))
    crossing = {(tuple(lower), axis): point for lower, axis, point in
                zip(hermite.lower.tolist(), hermite.axis.tolist(), hermite.points)}
    out = np.full((12, 3), np.nan)
    for e in range(12):
        key = (tuple(EDGE_ORIGIN[e].tolist()), int(EDGE_AXIS[e]))
        if key in crossing:
            out[e] = crossing[key]
    return out


def _surface_nets_vertex(corner_values, level):
    mesh = vr.contour.surface_nets(np.asarray(corner_values, dtype=np.float64), level)
    return mesh.vertices[0].copy() if mesh.n_vertices else np.full(3, np.nan)


def _dc_quads(signs):
    s = np.asarray(signs, dtype=bool)
    _, quads = vr.contour.dual_contouring(s.astype(np.float64), 0.5, return_quads=True)
    corners = np.stack([s[i:s.shape[0] - 1 + i, j:s.shape[1] - 1 + j, k:s.shape[2] - 1 + k]
                        for i in (0, 1) for j in (0, 1) for k in (0, 1)]).sum(0)
    cells = np.argwhere((corners > 0) & (corners < 8)).astype(np.int64)
    return cells[quads].reshape(-1, 4, 3)


def _around_the_median(rng):
    values = rng.normal(size=(2, 2, 2))
    return dict(corner_values=values, level=float(np.median(values)))


def _planes_through(rng, corner, n_planes):
    """Points on ``n_planes`` random planes through ``corner``, with their normals."""
    normals = rng.normal(size=(n_planes, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    tangent = np.cross(normals, rng.normal(size=(n_planes, 3)))
    points = corner + 0.3 * tangent
    return dict(points=points, normals=normals)


def _corner_of_a_box(rng):
    """Three crossings on the three faces meeting at a box corner, normals axes."""
    corner = rng.random(3)
    normals = np.eye(3)[rng.permutation(3)] * rng.choice([-1.0, 1.0], (3, 1))
    points = corner + 0.2 * np.cross(normals, rng.normal(size=(3, 3)))
    return dict(points=points, normals=normals)


def _edge_of_a_box(rng, n=6):
    """Crossings of two perpendicular planes: the vertex is not fixed along their line."""
    half = n // 2
    points = np.zeros((n, 3))
    points[:half] = np.column_stack([np.full(half, 0.6), rng.random(half), rng.random(half)])
    points[half:] = np.column_stack([rng.random(n - half), np.full(n - half, 0.3),
                                     rng.random(n - half)])
    normals = np.zeros((n, 3))
    normals[:half, 0] = 1.0
    normals[half:, 1] = -2.0  # not unit: normalise first
    return dict(points=points, normals=normals)


def _random_plane(rng):
    normal = rng.normal(size=3)
    normal /= np.linalg.norm(normal)
    u = np.cross(normal, rng.normal(size=3))
    u /= np.linalg.norm(u)
    return normal, u, np.cross(normal, u)


def _nearly_flat_tilted(rng):
    """Crossings of one random plane, normals slightly perturbed (rank-deficient QEF)."""
    normal, u, v = _random_plane(rng)
    n = int(rng.integers(5, 10))
    a, b = rng.random((2, n))
    points = (rng.random(3) + a[:, None] * u + b[:, None] * v
              + 1e-3 * rng.normal(size=n)[:, None] * normal)
    normals = normal + 1e-3 * rng.normal(size=(n, 3))
    return dict(points=points, normals=normals)


def _one_plane(rng):
    """Points exactly on one plane, normals of any length: the QEF vertex is their mean."""
    normal, u, v = _random_plane(rng)
    n = int(rng.integers(3, 8))
    a, b = rng.random((2, n))
    points = rng.random(3) + a[:, None] * u + b[:, None] * v
    return dict(points=points, normals=np.tile(normal * rng.uniform(0.2, 5.0), (n, 1)))


def _many_planes(rng):
    """Random planes that fix the point well (no singular value is truncated)."""
    while True:
        n = int(rng.integers(8, 16))
        normals = rng.normal(size=(n, 3))
        s = np.linalg.svd(normals / np.linalg.norm(normals, axis=1, keepdims=True),
                          compute_uv=False)
        if s[-1] >= 0.3 * s[0]:
            return dict(points=rng.random((n, 3)), normals=normals)


def _corners_at_the_level(rng):
    """Corner values below, above or exactly at the level; some edge changes sign."""
    while True:
        level = float(rng.uniform(-1.0, 1.0))
        values = level + rng.choice([-1.0, 0.0, 1.0], (2, 2, 2)) * rng.uniform(0.1, 2.0, (2, 2, 2))
        positive = values >= level
        if np.any(values == level) and positive.any() and not positive.all():
            return dict(corner_values=values, level=level)


def _no_sign_change(rng):
    level = float(rng.uniform(-1.0, 1.0))
    side = 1.0 if rng.random() < 0.5 else -1.0
    return dict(corner_values=level + side * rng.uniform(0.01, 2.0, (2, 2, 2)), level=level)


def _opposite_corners(rng):
    """Two opposite corners above the level, the six others equally far below.

    The cell is symmetric about its centre, so the mean of its crossings is the centre.
    """
    level = float(rng.uniform(-1.0, 1.0))
    values = np.full((2, 2, 2), level - rng.uniform(0.2, 2.0))
    corner = rng.integers(0, 2, 3)
    high = level + rng.uniform(0.2, 2.0)
    values[tuple(corner)] = values[tuple(1 - corner)] = high
    return dict(corner_values=values, level=level)


def _one_negative_point(rng):
    """All points positive but one inside the grid."""
    shape = rng.integers(3, 10, 3)
    signs = np.ones(tuple(shape), dtype=bool)
    signs[tuple(rng.integers(1, shape - 1))] = False
    return dict(signs=signs)


def _border_edges_only(rng):
    """Sign changes on a grid two points thick along two axes: no edge has four cells around it."""
    shape = [2, 2, int(rng.integers(2, 13))]
    shape = tuple(np.array(shape)[rng.permutation(3)])
    while True:
        signs = rng.random(shape) < 0.5
        if signs.any() and not signs.all():
            return dict(signs=signs)


def _about_the_threshold(rng):
    """Noisy copies of one normal whose singular values straddle the truncation:
    ``s_1 / s_0`` in [0.13, 0.3] (kept), ``s_2 / s_0`` in [0.02, 0.075] (dropped), so
    another threshold (0.01, 0.3, none) gives another point."""
    while True:
        n = int(rng.integers(6, 11))
        normal, u, v = _random_plane(rng)
        sig_u, sig_v = rng.uniform(0.15, 0.5), rng.uniform(0.02, 0.12)
        a, b = rng.normal(size=(2, n))
        normals = normal + sig_u * a[:, None] * u + sig_v * b[:, None] * v
        unit = normals / np.linalg.norm(normals, axis=1, keepdims=True)
        s = np.linalg.svd(unit, compute_uv=False)
        if 0.13 <= s[1] / s[0] <= 0.3 and 0.02 <= s[2] / s[0] <= 0.075:
            scale = rng.uniform(0.5, 3.0, (n, 1))
            return dict(points=rng.random((n, 3)), normals=normals * scale)


def _with_zero_normals(rng):
    """Random planes, some of whose normals are zero rows (they stay zero: no plane,
    but their points still count for the mass point)."""
    case = _many_planes(rng)
    n = case["normals"].shape[0]
    case["normals"][rng.choice(n, int(rng.integers(1, n // 2)), replace=False)] = 0.0
    return case


def _no_normals(rng):
    n = int(rng.integers(2, 8))
    return dict(points=rng.random((n, 3)), normals=np.zeros((n, 3)))


def _integer_planes(rng):
    """Whole-number points and normals, in int64 (normalise in float64, not in place)."""
    n = int(rng.integers(4, 9))
    normals = rng.integers(-3, 4, (n, 3))
    normals[np.all(normals == 0, axis=1), 0] = 1
    return dict(points=rng.integers(-4, 5, (n, 3)), normals=normals)


def _float32_planes(rng):
    case = _many_planes(rng)
    return {k: v.astype(np.float32) for k, v in case.items()}


def _uint8_corners(rng):
    """uint8 corner values about a level between two whole numbers (f1 - f0 wraps around)."""
    while True:
        level = float(rng.integers(40, 210)) + 0.5
        values = rng.integers(0, 256, (2, 2, 2))
        positive = values >= level
        if positive.any() and not positive.all():
            return dict(corner_values=values.astype(np.uint8), level=level)


def _float32_corners(rng):
    while True:
        values = rng.normal(size=(2, 2, 2)).astype(np.float32)
        level = float(rng.uniform(-0.5, 0.5))
        positive = values >= level
        if positive.any() and not positive.all():
            return dict(corner_values=values, level=level)


_ONE_CORNER = np.zeros((2, 2, 2))
_ONE_CORNER[1, 1, 1] = 1.0
_DIAGONAL = np.zeros((2, 2, 2))
_DIAGONAL[0, 0, 0] = _DIAGONAL[1, 1, 1] = 2.0
_AT_THE_LEVEL = np.array([[[0.5, 0.0], [1.0, 0.5]], [[0.0, 0.5], [0.5, 0.2]]])  # level 0.5
_BALL = np.linalg.norm(np.stack(np.meshgrid(*[np.arange(5.0) - 2] * 3, indexing="ij")),
                       axis=0) < 1.5

ASSIGNMENT = Assignment(
    "dual-contouring", lesson="05",
    title="Dual contouring: the QEF vertex, cell crossings, surface nets and quads", tasks=[
        Task("qef_vertex(points, normals)", reference=_qef_vertex,
             compare=compare.arrays(rtol=0.0, atol=1e-9), cases=[
            case("three axis planes", points=[[0.3, 0.0, 0.0], [0.0, 0.7, 0.0],
                                              [0.0, 0.0, 0.2]],
                 normals=np.eye(3)),
            random_case("corner of a box", seed=60, make=_corner_of_a_box),
            random_case("four planes through a point", seed=61,
                        make=lambda rng: _planes_through(rng, rng.random(3), 4)),
            random_case("edge of a box (free along the edge)", seed=62,
                        make=_edge_of_a_box),
            random_case("one plane: the mass point", seed=63, make=_one_plane),
            random_case("nearly flat, tilted", seed=75, make=_nearly_flat_tilted),
            random_case("singular values about the threshold 0.1", seed=76,
                        make=_about_the_threshold),
            case("a zero normal stays zero", points=[[0.3, 0.1, 0.2], [0.1, 0.7, 0.4],
                                                     [0.5, 0.2, 0.9], [0.8, 0.8, 0.8]],
                 normals=[[2.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0],
                          [0.0, 0.0, 0.0]]),
            case("no normals at all: the mass point", points=[[0.2, 0.4, 0.6],
                                                              [0.8, 0.0, 0.1]],
                 normals=np.zeros((2, 3))),
            random_case("integer points and normals", seed=64, make=_integer_planes),
            random_case("float32 inputs", seed=66, make=_float32_planes),
            hidden_case("nearly flat (small singular values dropped)",
                        make=_nearly_flat_tilted),
            hidden_case("one plane: the mass point projected on it", make=_one_plane),
            hidden_case("many noisy planes", make=_many_planes),
            hidden_case("singular values about the threshold", make=_about_the_threshold),
            hidden_case("some zero normals", make=_with_zero_normals),
            hidden_case("zero normals only", make=_no_normals),
            hidden_case("integer inputs", make=_integer_planes),
            hidden_case("float32 planes", make=_float32_planes),
        ], hint="work in float64 on copies (inputs may be integers or float32); "
                "c = points.mean(0) over all points; normalise the normals (a zero row stays "
                "zero; no plane at all gives c); U, s, Vt = svd(N); keep "
                "s >= 0.1 * s[0]; x = c + Vt_k.T @ diag(1 / s_k) @ U_k.T @ (N (p - c) "
                "row-wise dot)"),
        Task("cell_crossings(corner_values, level)", reference=_cell_crossings,
             compare=compare.arrays(rtol=0.0, atol=1e-12), cases=[
            case("one positive corner", corner_values=_ONE_CORNER, level=0.5),
            case("opposite corners", corner_values=_DIAGONAL, level=1.0),
            random_case("random", seed=65, make=lambda rng: dict(
                corner_values=rng.random((2, 2, 2)), level=0.5)),
            case("corners exactly at the level", corner_values=_AT_THE_LEVEL, level=0.5),
            case("all corners at the level: no crossing, all NaN",
                 corner_values=np.full((2, 2, 2), 0.25), level=0.25),
            random_case("uint8 corner values", seed=70, make=_uint8_corners),
            random_case("float32 corner values", seed=71, make=_float32_corners),
            hidden_case("values exactly at the level", make=_corners_at_the_level),
            hidden_case("uint8 values", make=_uint8_corners),
            hidden_case("float32 values", make=_float32_corners),
            hidden_case("no sign change: all NaN", make=_no_sign_change),
            hidden_case("random, another level", make=lambda rng: dict(
                corner_values=rng.normal(size=(2, 2, 2)),
                level=float(rng.uniform(-0.5, 0.5)))),
        ], hint="convert to float64 first (uint8 values wrap around in f1 - f0); "
                "edge e runs along axis e // 4 from the corner EDGE_LOWER[e] (see the "
                "lesson); t = (level - f0) / (f1 - f0) from the lower end; NaN rows for "
                "edges without a sign change"),
        Task("surface_nets_vertex(corner_values, level)", reference=_surface_nets_vertex,
             compare=compare.arrays(rtol=0.0, atol=1e-12), cases=[
            case("one positive corner", corner_values=_ONE_CORNER, level=0.5),
            random_case("random", seed=67, make=lambda rng: dict(
                corner_values=rng.random((2, 2, 2)), level=0.5)),
            case("corners exactly at the level", corner_values=_AT_THE_LEVEL, level=0.5),
            case("all corners at the level: NaN", corner_values=np.full((2, 2, 2), 0.25),
                 level=0.25),
            random_case("uint8 corner values", seed=72, make=_uint8_corners),
            random_case("float32 corner values", seed=73, make=_float32_corners),
            hidden_case("opposite corners", make=_opposite_corners),
            hidden_case("values exactly at the level", make=_corners_at_the_level),
            hidden_case("uint8 values", make=_uint8_corners),
            hidden_case("no sign change: NaN", make=_no_sign_change),
            hidden_case("random normal values", make=_around_the_median),
        ], hint="convert to float64 first; a corner at the level is positive; "
                "the mean of the crossing points of the bipolar edges; (NaN, NaN, NaN) "
                "when the cell has none"),
        Task("dc_quads(signs)", reference=_dc_quads, compare=compare.EXACT, points=2.0, dtype=False,
             cases=[
            case("one positive point", signs=np.pad(np.ones((1, 1, 1), bool), 1)),
            case("a ball of points", signs=_BALL),
            random_case("random", seed=69, make=lambda rng: dict(
                signs=rng.random((4, 5, 3)) > 0.5)),
            case("no sign change: no quads", signs=np.ones((3, 4, 3), dtype=bool)),
            random_case("elongated grid (3, 8, 5)", seed=77, make=lambda rng: dict(
                signs=rng.random((3, 8, 5)) > 0.5)),
            random_case("one axis of two points: no quads", seed=74,
                        make=_border_edges_only),
            hidden_case("one negative point", make=_one_negative_point),
            hidden_case("random, larger", make=lambda rng: dict(
                signs=rng.random(tuple(rng.integers(5, 9, 3))) > rng.uniform(0.4, 0.7))),
            hidden_case("border edges only", make=_border_edges_only),
            hidden_case("elongated grid, three different sizes", make=lambda rng: dict(
                signs=rng.random(tuple(np.array([3, int(rng.integers(7, 10)),
                                                 int(rng.integers(4, 6))])[
                    rng.permutation(3)])) > 0.5)),
        ], hint="for each bipolar edge (lower end p in C order, then axis a) with four "
                "cells around it: cells p - e_b - e_c, p - e_c, p, p - e_b with b = (a+1)%3, "
                "c = (a+2)%3, reversed when signs[p] is False; shape (q, 4, 3)"),
    ],
)
