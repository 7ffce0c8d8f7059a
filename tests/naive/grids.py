"""Slow, obviously-correct twins of the volvis_ref.grids kernels.

Every function scans everything (all cells for every point) in plain
NumPy/Python; the fast versions must give the same answers.
"""

from __future__ import annotations

import itertools

import numpy as np

TOLERANCE = 1e-9

#: Corners of a structured cell in VTK order, as offsets from the lowest corner.
VTK_CORNERS = {
    1: [(0,), (1,)],
    2: [(0, 0), (1, 0), (1, 1), (0, 1)],
    3: [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0),
        (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)],
}


def naive_lattice_points(axes):
    """Points of the tensor-product grid, last index fastest."""
    return np.array(list(itertools.product(*axes)), dtype=np.float64).reshape(-1, len(axes))


def naive_structured_cells(shape):
    """Corner ids of every cell, cells in C order of their lowest corner."""
    d = len(shape)
    cells = []
    for low in itertools.product(*[range(n - 1) for n in shape]):
        row = []
        for offset in VTK_CORNERS[d]:
            index = [lo + o for lo, o in zip(low, offset)]
            row.append(int(np.ravel_multi_index(index, shape)))
        cells.append(row)
    return np.array(cells, dtype=np.int64)


def naive_locate_axis_aligned(axes, points, tol=TOLERANCE):
    """Scan every cell of the grid spanned by ``axes`` for every point.

    A point within ``tol`` first/last cell widths outside the first/last grid
    line is first moved onto it; then the last cell (C order) whose closed
    box holds the point wins (the highest-index rule of volvis_ref._geometry).
    """
    axes = [np.asarray(a, dtype=np.float64) for a in axes]
    d = len(axes)
    shape = tuple(len(a) - 1 for a in axes)
    lows = np.array(list(itertools.product(*[range(n) for n in shape])), dtype=np.int64)
    lo = np.stack([axes[a][lows[:, a]] for a in range(d)], axis=1)
    hi = np.stack([axes[a][lows[:, a] + 1] for a in range(d)], axis=1)
    cell = np.full(len(points), -1, dtype=np.int64)
    local = np.full((len(points), d), np.nan)
    for p, x in enumerate(np.asarray(points, dtype=np.float64)):
        x = x.copy()
        for a, ax in enumerate(axes):
            if ax[0] - tol * (ax[1] - ax[0]) <= x[a] < ax[0]:
                x[a] = ax[0]
            if ax[-1] < x[a] <= ax[-1] + tol * (ax[-1] - ax[-2]):
                x[a] = ax[-1]
        inside = np.all((lo <= x) & (x <= hi), axis=1)
        hits = np.flatnonzero(inside)
        if hits.size:
            c = hits[-1]
            cell[p] = c
            local[p] = np.clip((x - lo[c]) / (hi[c] - lo[c]), 0.0, 1.0)
    return cell, local


def _shape_functions(d, r):
    """(m, 2**d) multilinear weights of the VTK corners at parametric points r (m, d)."""
    corners = np.array(VTK_CORNERS[d], dtype=np.float64)
    w = np.ones((r.shape[0], len(corners)))
    for a in range(d):
        w *= np.where(corners[:, a] == 1, r[:, a:a + 1], 1.0 - r[:, a:a + 1])
    return w


def _shape_derivatives(d, r):
    """(m, 2**d, d) derivatives of the weights along each parametric axis."""
    corners = np.array(VTK_CORNERS[d], dtype=np.float64)
    out = np.ones((r.shape[0], len(corners), d))
    for b in range(d):
        for a in range(d):
            if a == b:
                factor = np.where(corners[:, a] == 1, 1.0, -1.0)[None, :]
            else:
                factor = np.where(corners[:, a] == 1, r[:, a:a + 1], 1.0 - r[:, a:a + 1])
            out[:, :, b] *= factor
    return out


def naive_local_all_cells(points, cells, cell_type, q):
    """Local coordinates of one point q (d,) in every cell, and a converged flag.

    Simplices: barycentric coordinates (all d + 1 of them) by a linear solve.
    Quads/hexahedra: Newton's method on the multilinear map from the centre,
    run for every cell at once.
    """
    points = np.asarray(points, dtype=np.float64)
    corners = points[np.asarray(cells)]
    m, c, d = corners.shape
    if cell_type in ("triangle", "tetra"):
        edges = np.transpose(corners[:, 1:, :] - corners[:, :1, :], (0, 2, 1))
        rhs = (q - corners[:, 0, :])[:, :, None]
        lam = np.linalg.solve(edges, rhs)[:, :, 0]
        return np.concatenate([1.0 - lam.sum(axis=1, keepdims=True), lam], axis=1), np.ones(m, bool)
    r = np.full((m, d), 0.5)
    converged = np.zeros(m, bool)
    with np.errstate(all="ignore"):
        for _ in range(60):
            w = _shape_functions(d, r)
            f = np.einsum("mc,mcd->md", w, corners) - q
            dw = _shape_derivatives(d, r)
            jac = np.einsum("mcb,mca->mab", dw, corners)  # jac[m, a, b] = dx_a / dr_b
            ok = np.isfinite(jac).all(axis=(1, 2)) & (np.abs(np.linalg.det(np.where(
                np.isfinite(jac), jac, 0.0))) > 0)
            step = np.zeros_like(r)
            step[ok] = np.linalg.solve(jac[ok], f[ok][:, :, None])[:, :, 0]
            step[~ok] = np.nan
            r = r - step
            converged = np.abs(step).max(axis=1) < 1e-12
            if np.all(converged | ~np.isfinite(step).all(axis=1)):
                break
        converged = np.abs(step).max(axis=1) < 1e-10
    return r, converged


def naive_locate_in_cells(points, cells, cell_type, queries, tol=TOLERANCE):
    """Scan every cell for every query point; the first cell that holds it wins.

    Returns ``(cell_id, local)`` like ``UnstructuredGrid.locate``: barycentric
    coordinates of vertices 1..d (clipped to >= 0 and renormalised) for
    simplices, parametric coordinates clipped to [0, 1] for quads/hexahedra.
    """
    queries = np.asarray(queries, dtype=np.float64)
    n, d = queries.shape
    cell = np.full(n, -1, dtype=np.int64)
    local = np.full((n, d), np.nan)
    for p, q in enumerate(queries):
        if not np.all(np.isfinite(q)):
            continue
        coords, converged = naive_local_all_cells(points, cells, cell_type, q)
        if cell_type in ("triangle", "tetra"):
            inside = np.all(coords >= -tol, axis=1)
        else:
            inside = converged & np.all((coords >= -tol) & (coords <= 1.0 + tol), axis=1)
        hits = np.flatnonzero(inside)
        if hits.size:
            c = hits[-1]
            cell[p] = c
            if cell_type in ("triangle", "tetra"):
                lam = np.maximum(coords[c], 0.0)
                local[p] = lam[1:] / lam.sum()
            else:
                local[p] = np.clip(coords[c], 0.0, 1.0)
    return cell, local


def naive_interpolate_cell(points, cells, cell_type, cell_id, local):
    """The position that ``local`` coordinates give in cell ``cell_id`` (one row each)."""
    corners = np.asarray(points, dtype=np.float64)[np.asarray(cells)[cell_id]]
    d = corners.shape[2]
    if cell_type in ("triangle", "tetra"):
        lam = np.concatenate([1.0 - local.sum(axis=1, keepdims=True), local], axis=1)
        return np.einsum("mc,mcd->md", lam, corners)
    return np.einsum("mc,mcd->md", _shape_functions(d, local), corners)


def naive_build_bins(box_lo, box_hi, grid_lo, bin_size, n_bins):
    """For every bin (C order), the ids of the boxes that overlap it, by brute force."""
    d = box_lo.shape[1]
    lists = []
    for index in itertools.product(*[range(int(n)) for n in n_bins]):
        members = []
        for c in range(box_lo.shape[0]):
            ok = True
            for a in range(d):
                top = n_bins[a] - 1
                b_lo = int(np.clip(np.floor((box_lo[c, a] - grid_lo[a]) / bin_size[a]), 0, top))
                b_hi = int(np.clip(np.floor((box_hi[c, a] - grid_lo[a]) / bin_size[a]), 0, top))
                ok &= b_lo <= index[a] <= b_hi
            if ok:
                members.append(c)
        lists.append(members)
    return lists


def naive_cell_orientation(points, cells, cell_type, rel=1e-12):
    """+1/-1/0 per cell from determinants computed with numpy.linalg.det.

    Simplices: the sign of det([v1 - v0, ..., vd - v0]). Quads/hexahedra: the
    common sign of the Jacobian determinants at every corner (edge vectors
    along each parametric axis through the corner), 0 if any is (nearly)
    zero or two disagree. "Nearly zero": |det| <= rel * (largest bbox extent) ** d.
    """
    corners = np.asarray(points, dtype=np.float64)[np.asarray(cells)]
    m, c, d = corners.shape
    extent = (corners.max(axis=1) - corners.min(axis=1)).max(axis=1)
    tiny = rel * extent ** d
    if cell_type in ("triangle", "tetra"):
        det = np.linalg.det(np.transpose(corners[:, 1:] - corners[:, :1], (0, 2, 1)))
        return np.where(det > tiny, 1, np.where(det < -tiny, -1, 0)).astype(np.int8)
    lattice = {tuple(o): v for v, o in enumerate(VTK_CORNERS[d])}
    dets = np.empty((m, c))
    for v, offset in enumerate(VTK_CORNERS[d]):
        jac = np.empty((m, d, d))
        for b in range(d):
            hi = list(offset)
            lo = list(offset)
            hi[b], lo[b] = 1, 0
            jac[:, :, b] = corners[:, lattice[tuple(hi)]] - corners[:, lattice[tuple(lo)]]
        dets[:, v] = np.linalg.det(jac)
    positive = (dets > tiny[:, None]).all(axis=1)
    negative = (dets < -tiny[:, None]).all(axis=1)
    return np.where(positive, 1, np.where(negative, -1, 0)).astype(np.int8)
