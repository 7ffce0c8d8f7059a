"""Screened Poisson reconstruction on an adaptive octree of sparse bricks.

The octree's coarse levels, down to ``dense_depth``, are one regular grid
solved by the multigrid of :mod:`volvis_ref.reconstruct.poisson`. Each finer
level ``l`` exists only in a band of bricks around the samples (those within
``1.5 w + 2`` cells of a sample, ``w`` its splat width at that level) and is
solved as a correction of the coarser one, cascadically (Kazhdan and Hoppe
2013, section 4): its nodes start at the prolongation of the coarser level,
nodes outside the band keep that prolongation (they are the band's Dirichlet
values), and red-black Gauss-Seidel sweeps relax the level's own screened
equation, re-discretised with the level's spacing. The indicator is then the
finest level's trilinear interpolant, defined everywhere, and its isosurface
is marching cubes on that finest grid, visited only where it can cross: a
brick is opened into its eight children where its values straddle the level
or a finer level's band touches it. One function on one grid, so the mesh has
no cracks at level changes.
"""

from __future__ import annotations

import numpy as np

from volvis_ref.reconstruct import _octree_kernels

B = _octree_kernels.B
#: finest depth solved as one regular grid; finer levels are bands of bricks
DENSE_DEPTH = 7
#: Gauss-Seidel sweeps per band level
SWEEPS = 4
#: outer iterations (screening defect corrections) per band level, each of SWEEPS sweeps
OUTER = 5
#: cells beyond a sample's splat support that its band covers
MARGIN = 2.0
#: a level is refined around a sample only while its kernel width sqrt(samples_per_node *
#: area) is at most this many of the level's cells: finer cells would resolve the kernel,
#: not the surface (the octree "adapted to the sampling density" of Kazhdan's samplesPerNode).
#: 2.5 keeps uniformly sampled surfaces off the threshold: the area estimate of a sample
#: scatters by about 30 %, and a threshold at the median kernel would refine in patches
REFINE_WIDTH = 2.5
#: the finest level is the deepest one that at least this fraction of the samples reach: the
#: mesh is extracted on its grid everywhere, so a patch of dense samples must not make the
#: whole surface that fine (with patches, depth 10 on the benchmark knot had 2.4 M vertices
#: for 2 % of the samples refined)
REFINE_FRACTION = 0.5


def _poisson_module():
    import sys

    import volvis_ref.reconstruct.poisson  # noqa: F401  (the module; the package shadows it)

    return sys.modules["volvis_ref.reconstruct.poisson"]


class _Level:
    """One level of the octree: spacing, node shape and its active bricks."""

    def __init__(self, h, shape, mask):
        self.h = float(h)
        self.n = np.asarray(shape, dtype=np.int64)
        self.mask = mask
        self.coords = np.ascontiguousarray(np.argwhere(mask).astype(np.int32))
        self.idx = np.full(mask.shape, -1, dtype=np.int32)
        self.idx[tuple(self.coords.T)] = np.arange(len(self.coords), dtype=np.int32)
        self.x = None
        self.residual = None

    @property
    def n_bricks(self):
        return len(self.coords)

    def neighbours(self):
        """``nbr[q, 2 a + side]``: the active brick beyond each face, or -1."""
        nbr = np.full((self.n_bricks, 6), -1, dtype=np.int32)
        nb = np.array(self.mask.shape)
        for a in range(3):
            for side, step in ((0, -1), (1, 1)):
                c = self.coords.astype(np.int64).copy()
                c[:, a] += step
                inside = (c[:, a] >= 0) & (c[:, a] < nb[a])
                nbr[inside, 2 * a + side] = self.idx[tuple(c[inside].T)]
        return nbr


def _bricks_shape(shape):
    return tuple(-(-int(n) // B) for n in shape)


def _dense_level(chi, h):
    """A regular grid as a level whose bricks are all active."""
    shape = chi.shape
    nb = _bricks_shape(shape)
    level = _Level(h, shape, np.ones(nb, dtype=bool))
    padded = np.zeros(tuple(B * n for n in nb), dtype=np.float32)
    padded[:shape[0], :shape[1], :shape[2]] = chi
    level.x = np.ascontiguousarray(
        padded.reshape(nb[0], B, nb[1], B, nb[2], B).transpose(0, 2, 4, 1, 3, 5)
        .reshape(-1, B, B, B))
    return level


def _close(fine_mask, coarse_mask):
    """Activate the coarse bricks the fine active bricks are interpolated from.

    Fine brick ``c`` has nodes ``B c .. B c + B - 1`` and neighbours one node
    beyond, whose coarse parents are the coarse nodes ``(B c - 1) // 2 ..
    (B c + B) // 2``; their bricks are set in ``coarse_mask``.
    """
    c = np.argwhere(fine_mask)
    if len(c) == 0:
        return
    lo = np.maximum((B * c - 2) // (2 * B), 0)
    hi = np.minimum((B * c + B) // (2 * B), np.array(coarse_mask.shape) - 1)
    for d0 in (lo[:, 0], hi[:, 0]):
        for d1 in (lo[:, 1], hi[:, 1]):
            for d2 in (lo[:, 2], hi[:, 2]):
                coarse_mask[d0, d1, d2] = True


def _touching(fine_mask, coarse_shape):
    """Coarse bricks whose closed region contains a node of an active fine brick.

    Coarse brick ``c`` spans fine nodes ``2 B c .. 2 B (c + 1)``, i.e. fine
    bricks ``2 c .. 2 c + 2``.
    """
    out = np.zeros(coarse_shape, dtype=bool)
    f = np.zeros(tuple(2 * n + 2 for n in coarse_shape), dtype=bool)
    s = fine_mask.shape
    f[:s[0], :s[1], :s[2]] = fine_mask
    n0, n1, n2 = coarse_shape
    for d0 in range(3):
        for d1 in range(3):
            for d2 in range(3):
                out |= f[d0:d0 + 2 * n0:2, d1:d1 + 2 * n1:2, d2:d2 + 2 * n2:2]
    return out


def _solve_band(level, coarse, u, coef, width, screen, sweeps, outer):
    """The cascadic solve of one band level (fills ``level.x`` and ``level.residual``)."""
    m = level.n_bricks
    x = np.empty((m, B, B, B), dtype=np.float32)
    _octree_kernels._prolong_bricks(level.coords, coarse.idx, coarse.x, level.n, x)
    rhs = np.zeros((m, B, B, B), dtype=np.float32)
    s = np.zeros((m, B, B, B), dtype=np.float32)
    _octree_kernels._splat_rhs(u, coef, width, screen, level.idx, level.n, rhs, s)
    nbr = level.neighbours()
    gslot = np.full((m, 6), -1, dtype=np.int32)
    free = nbr < 0
    gslot[free] = np.arange(int(free.sum()), dtype=np.int32)
    gvals = np.zeros((int(free.sum()), B, B), dtype=np.float32)
    _octree_kernels._ghost_faces(level.coords, nbr, coarse.idx, coarse.x, level.n, gslot, gvals)
    h2 = level.h * level.h
    args = (level.coords, nbr, gslot, gvals, level.n)
    eff = np.empty_like(rhs)

    def effective():
        # the exactly screened system as a lumped one: rhs + (S_lumped - S_exact) x
        eff[...] = rhs
        _octree_kernels._screen_defect(u, screen, level.idx, level.n, x, eff)
        return eff

    effective()
    for _ in range(outer):
        _octree_kernels._rbgs_bricks(x, eff, s, h2, *args, sweeps)
        effective()
    r, bnorm = _octree_kernels._residual_norm(x, eff, s, h2, *args)
    level.x = x
    level.residual = float(np.sqrt(r) / max(np.sqrt(bnorm), 1e-300))


def octree_indicator(pts, nrm, area, *, depth, scale, screening, samples_per_node, max_cycles,
                     tol, dense_depth=DENSE_DEPTH, sweeps=SWEEPS, outer=OUTER):
    """Solve on the octree; returns ``(levels, origin, level_value, dense_info)``.

    ``levels[0]`` is the dense grid at ``min(depth, dense_depth)``,
    ``levels[-1]`` the finest band: depth ``depth``, or the deepest level
    below it that the sampling density supports (at least ``REFINE_FRACTION``
    of the samples' kernels at most ``REFINE_WIDTH`` of its cells wide), the
    same octree as asking for that depth.
    """
    from volvis_ref.reconstruct.poisson import _grid_layout, _n_levels, _solve_grid

    kernel = np.sqrt(samples_per_node * area)
    side = max(float(np.ptp(pts, axis=0).max()), 0.0) or 1.0
    while depth > dense_depth and (np.mean(kernel <= REFINE_WIDTH * side * scale / 2 ** depth)
                                   < REFINE_FRACTION):
        depth -= 1
    base = min(depth, dense_depth)
    extra = depth - base
    # samples in raster order of the finest level's bricks: the splatting
    # kernels then walk the bricks in memory order instead of at random
    lo = pts.min(axis=0)
    cell = np.floor((pts - lo) / (np.ptp(pts, axis=0).max() / 2 ** max(depth - 3, 1)))
    order = np.lexsort((cell[:, 2], cell[:, 1], cell[:, 0]))
    pts, nrm, area = pts[order], nrm[order], area[order]
    n_dense = _n_levels(2 ** base)
    origin, h, shape = _grid_layout(pts, 2 ** depth, n_dense + extra, scale)
    hc = h * 2 ** extra
    shape_c = tuple((n - 1) // 2 ** extra + 1 for n in shape)
    dense = _solve_grid(pts, nrm, area, origin, hc, shape_c, n_dense, screening=screening,
                        samples_per_node=samples_per_node, max_cycles=max_cycles, tol=tol)
    levels = [_dense_level(dense["chi"], hc)]
    # the bands, finest first so that each closes the one above it
    specs = []
    kernel = kernel[order]
    for ell in range(1, extra + 1):
        hl = hc / 2 ** ell
        here = kernel <= REFINE_WIDTH * hl
        sh = tuple((n - 1) * 2 ** ell + 1 for n in shape_c)
        u = np.ascontiguousarray((pts - origin) / hl)
        width = np.clip(kernel / hl, _poisson_module().MIN_WIDTH, 20.0)
        mask = np.zeros(_bricks_shape(sh), dtype=bool)
        _octree_kernels._mark_bricks(np.ascontiguousarray(u[here]), 1.5 * width[here] + MARGIN,
                         np.array(mask.shape, dtype=np.int64), mask)
        specs.append([hl, sh, u, width, mask])
    for ell in range(len(specs) - 1, 0, -1):
        _close(specs[ell][4], specs[ell - 1][4])
    for hl, sh, u, width, mask in specs:
        level = _Level(hl, sh, mask)
        coef = np.ascontiguousarray(nrm * (area / hl ** 4)[:, None])
        screen = area * (screening / hl) / hl ** 3
        _solve_band(level, levels[-1], u, coef, width, screen, sweeps, outer)
        levels.append(level)
    at_samples = _deepest(levels, lambda lev: lev.x, origin, pts)
    return levels, origin, float(np.mean(at_samples)), dense


def _deepest(levels, values, origin, positions):
    """A per-level quantity interpolated at ``positions``, from the deepest level storing it.

    ``values(level)`` gives the level's brick array. Each position takes the
    trilinear interpolation of the finest level whose 8 nodes around it are
    all stored; outside every finer band that is the finest level's
    interpolant itself (there the finer levels are prolongations).
    """
    out = np.full(len(positions), np.nan)
    todo = np.arange(len(positions))
    for lev in reversed(levels):
        if len(todo) == 0:
            break
        u = np.ascontiguousarray((positions[todo] - origin) / lev.h)
        got = _octree_kernels._interp_bricks(lev.idx, values(lev), u)
        ok = np.isfinite(got)
        out[todo[ok]] = got[ok]
        todo = todo[~ok]
    return out


#: values within this of the level are moved just above it (float32 units of the indicator)
EPS = 1e-5


def _band(level_value):
    """``(lo, hi)`` in float32: a node is inside when its value is ``>= lo``; the extraction
    moves the values in ``[lo, hi)`` to ``hi``, so that no node sits on the level and every
    edge vertex lies strictly inside its edge. The same rule decides which bricks are
    visited, at every level, so that no brick is skipped whose nodes the rule puts inside."""
    level32 = np.float32(level_value)
    return level32 - np.float32(EPS), level32 + np.float32(EPS)


def _descend(levels, level_value):
    """The finest level's ``(B + 1)^3`` node blocks that straddle ``level_value``.

    Returns ``(coords, blocks)``: brick coordinates at the finest level and
    the indicator at their nodes (NaN past the grid). A block straddles when
    some node is inside and some outside by the rule of :func:`_band`.
    """
    lo_thr, _ = _band(level_value)
    top = levels[0]
    coords = top.coords
    parent = np.full(len(coords), -1, dtype=np.int32)
    blocks = np.empty((len(coords), B + 1, B + 1, B + 1), dtype=np.float32)
    _octree_kernels._blocks(coords, parent, top.idx, top.x, top.n, blocks, blocks)
    for ell in range(len(levels)):
        with np.errstate(invalid="ignore"):
            hi = np.nanmax(blocks.reshape(len(blocks), -1), axis=1)
            lo = np.nanmin(blocks.reshape(len(blocks), -1), axis=1)
        keep = (hi >= lo_thr) & (lo < lo_thr)
        if ell == len(levels) - 1:
            return coords[keep], blocks[keep]
        fine = levels[ell + 1]
        touch = _touching(fine.mask, levels[ell].mask.shape)
        keep |= touch[tuple(coords.T)]
        rows = np.flatnonzero(keep)
        nb = np.array(fine.mask.shape)
        kids, par = [], []
        for d in np.ndindex(2, 2, 2):
            c = 2 * coords[rows] + np.array(d, dtype=np.int32)
            ok = np.all(c < nb, axis=1)
            kids.append(c[ok])
            par.append(rows[ok].astype(np.int32))
        coords = np.ascontiguousarray(np.concatenate(kids).astype(np.int32))
        parent = np.concatenate(par)
        child = np.empty((len(coords), B + 1, B + 1, B + 1), dtype=np.float32)
        _octree_kernels._blocks(coords, parent, fine.idx, fine.x, fine.n, blocks, child)
        blocks = child
    raise AssertionError("unreachable")


def extract(levels, origin, level_value):
    """The isosurface of the finest level's interpolant: (vertices, faces) in physical units."""
    from volvis_ref.contour import marching_cubes

    coords, blocks = _descend(levels, level_value)
    h = levels[-1].h
    if len(coords) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    # keep every node off the level, so that each edge vertex is strictly inside its edge
    lo_thr, hi_thr = _band(level_value)
    blocks[(blocks >= lo_thr) & (blocks < hi_thr)] = hi_thr
    stride = B + 2
    packed = np.full((len(coords) * stride, B + 1, B + 1), np.nan, dtype=np.float32)
    view = packed.reshape(len(coords), stride, B + 1, B + 1)
    view[:, :B + 1] = blocks
    mesh = marching_cubes(packed, level_value, method="topological", normals=False)
    p = mesh.vertices
    q = np.floor(p[:, 0] / stride).astype(np.int64)
    local = p.copy()
    local[:, 0] -= q * stride
    g = local + (coords[q] * B)
    # weld the copies of a vertex made by the two bricks that share its edge
    frac = np.abs(local - np.rint(local)) > 1e-7
    on_edge = frac.sum(axis=1) == 1
    axis = np.argmax(frac, axis=1)
    node = np.rint(g).astype(np.int64)
    rows = np.arange(len(g))
    node[rows, axis] = np.floor(g[rows, axis]).astype(np.int64)
    n = levels[-1].n + 1
    key = ((node[:, 0] * n[1] + node[:, 1]) * n[2] + node[:, 2]) * 4 + axis
    key[~on_edge] = -1 - rows[~on_edge]
    _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    vertices = origin + g[first] * h
    faces = inverse.reshape(-1)[mesh.faces]
    return vertices, faces.astype(np.int64)


def vertex_normals(vertices, faces):
    """Area-weighted face normals summed at the vertices, normalised."""
    v = vertices[faces]
    fn = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    out = np.empty_like(vertices)
    for a in range(3):
        out[:, a] = np.bincount(faces.reshape(-1), weights=np.repeat(fn[:, a], 3),
                                minlength=len(vertices))
    length = np.linalg.norm(out, axis=1)
    length[length == 0] = 1.0
    return out / length[:, None]


def densities(levels, origin, pts, area, samples_per_node, vertices):
    """Sample density at the vertices, in samples per node of the finest level.

    Each level splats the samples with its own kernels (unit weight each);
    a vertex reads the deepest level that stores its cell, scaled by the
    ratio of node areas ``(h_finest / h_level)^2``, so that the figures of
    different levels compare on a surface.
    """
    h_fine = levels[-1].h

    def count(lev):
        u = np.ascontiguousarray((pts - origin) / lev.h)
        width = np.clip(np.sqrt(samples_per_node * area) / lev.h, _poisson_module().MIN_WIDTH,
                        20.0)
        out = np.zeros((lev.n_bricks, B, B, B), dtype=np.float32)
        _octree_kernels._splat_count(u, width, lev.idx, lev.n, out)
        return out * np.float32((h_fine / lev.h) ** 2)

    d = _deepest(levels, count, origin, vertices)
    return np.nan_to_num(d, nan=0.0)
