"""Grids and query points shared by the grids tests (seeded, small)."""

from __future__ import annotations

import numpy as np

TET_SPLIT = (  # six tetrahedra around the main diagonal 0-6 of a VTK hexahedron
    (0, 1, 2, 6), (0, 2, 3, 6), (0, 3, 7, 6), (0, 7, 4, 6), (0, 4, 5, 6), (0, 5, 1, 6),
)


def warped_lattice(shape, *, amplitude=0.04, seed=0):
    """(*shape, d) points of the unit box's lattice, smoothly warped (no folds)."""
    rng = np.random.default_rng(seed)
    d = len(shape)
    axes = [np.linspace(0.0, 1.0, n) for n in shape]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    phase = rng.uniform(0, 2 * np.pi, size=(d, d))
    out = grid.copy()
    for a in range(d):
        b = (a + 1) % d
        out[..., a] += amplitude * np.sin(2 * np.pi * grid[..., b] + phase[a, b]) * (
            grid[..., a] * (1 - grid[..., a]) * 4)
    return out


def structured_cells(shape):
    from tests.naive.grids import naive_structured_cells

    return naive_structured_cells(shape)


def triangle_mesh(shape=(5, 6), *, seed=0):
    """Points and triangles from splitting each quad of a warped lattice in two."""
    lattice = warped_lattice(shape, seed=seed)
    quads = structured_cells(shape)
    tris = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    order = np.random.default_rng(seed).permutation(len(tris))
    return lattice.reshape(-1, 2), tris[order]


def tetra_mesh(shape=(4, 4, 3), *, seed=0):
    """Points and tetrahedra from splitting each hexahedron of a warped lattice in six."""
    lattice = warped_lattice(shape, seed=seed)
    hexes = structured_cells(shape)
    tets = np.concatenate([hexes[:, list(t)] for t in TET_SPLIT])
    order = np.random.default_rng(seed).permutation(len(tets))
    return lattice.reshape(-1, 3), tets[order]


def quad_mesh(shape=(5, 4), *, seed=0):
    lattice = warped_lattice(shape, seed=seed)
    quads = structured_cells(shape)
    order = np.random.default_rng(seed).permutation(len(quads))
    return lattice.reshape(-1, 2), quads[order]


def hex_mesh(shape=(4, 3, 4), *, seed=0):
    lattice = warped_lattice(shape, seed=seed)
    hexes = structured_cells(shape)
    order = np.random.default_rng(seed).permutation(len(hexes))
    return lattice.reshape(-1, 3), hexes[order]


MESHES = {"triangle": triangle_mesh, "quad": quad_mesh, "tetra": tetra_mesh,
          "hexahedron": hex_mesh}


def boundary_queries(points, cells, *, n_random=150, seed=0):
    """Points that stress the tie rules: corners, edge midpoints, cell centres,
    points just outside the bounding box, and random points around the mesh."""
    rng = np.random.default_rng(seed)
    points = np.asarray(points)
    corners = points[cells]
    c = corners.shape[1]
    mids = [(corners[:, i] + corners[:, (i + 1) % c]) / 2 for i in range(c)]
    lo = points.min(axis=0)
    hi = points.max(axis=0)
    span = hi - lo
    random = rng.uniform(lo - 0.1 * span, hi + 0.1 * span, size=(n_random, points.shape[1]))
    return np.concatenate([points, corners.mean(axis=1)] + mids + [random])
