"""Point-location kernels shared by the grid types.

Two families:

* axis-aligned grids (uniform, rectilinear): one independent 1D search per
  axis, arithmetic for uniform axes, binary search for rectilinear ones;
* grids with explicit cells (structured, unstructured): a uniform grid of
  bins over the cells' bounding boxes, built once; each query point tests only
  the cells listed in its bin, with barycentric coordinates for simplices and
  Newton's method on the bilinear/trilinear map for quads and hexahedra.

The tie rule is the same everywhere, and it is the cell rule of
:mod:`volvis_ref._geometry` that the interpolators use too: a point belongs
to the *highest-index* cell that contains it, so a point on a face shared by
two cells goes to the one with the larger id, and a point on the upper
boundary is inside. On an axis-aligned grid that is ``max{c : x_c <= x}``
clamped to ``[0, n - 2]`` along each axis (half-open cells
``[x_c, x_{c+1})``, the last one closed: a point on an interior grid line is
in the cell above it), which is the same cell a structured grid of the same
lattice gives. Bins list their cells in increasing order and are scanned
from the end, so the first accepted candidate is the highest-index one.

Tolerance
---------
``TOLERANCE = 1e-9`` (:data:`volvis_ref._geometry.TOLERANCE`), in the cell's
own parametric units:

* axis-aligned grids compare coordinates with grid lines exactly; only a
  point at most ``TOLERANCE`` times the width of the first (last) cell
  below the first (above the last) grid line is snapped onto it;
* explicit cells accept a point whose parametric coordinates lie in
  ``[-TOLERANCE, 1 + TOLERANCE]`` (quads, hexahedra) or whose barycentric
  coordinates are all ``>= -TOLERANCE`` (triangles, tetrahedra), on every face.

Accepted local coordinates are clipped into the cell: parametric coordinates
to ``[0, 1]``; barycentric coordinates to ``>= 0`` and renormalised to sum 1.
"""

from __future__ import annotations

import math

import numpy as np

from volvis_ref import _geometry
from volvis_ref._jit import kernel, parallel_kernel, prange
from volvis_ref._validate import read_only

#: Relative tolerance of point location (see the module docstring): the
#: library's one grid tolerance.
TOLERANCE = _geometry.TOLERANCE

#: Cell kinds understood by the kernels.
TRIANGLE, QUAD, TETRA, HEXAHEDRON = 0, 1, 2, 3

#: Newton's method: iteration cap, early stop and acceptance thresholds on the
#: parametric step.
_NEWTON_MAX_ITER = 40
_NEWTON_STOP = 1e-12
_NEWTON_ACCEPT = 1e-10

# --------------------------------------------------------------------------
# axis-aligned grids
# --------------------------------------------------------------------------


@kernel
def _upper_bound(axes, start, n, x):
    """Number of entries of ``axes[start:start + n]`` that are ``<= x``."""
    lo = 0
    hi = n
    while lo < hi:
        mid = (lo + hi) >> 1
        if axes[start + mid] <= x:
            lo = mid + 1
        else:
            hi = mid
    return lo


@kernel
def _snap(axes, start, n, x, tol):
    """Outer-boundary test along one axis.

    Returns ``(status, cell, local)``: status 0 means ``x`` lies between the
    first and last grid line (cell still to be found), 1 means it was snapped
    onto the first or last line (cell and local are final), -1 means outside
    (or NaN).
    """
    first = axes[start]
    last = axes[start + n - 1]
    if x >= first and x <= last:
        return 0, 0, 0.0
    if x < first and x >= first - tol * (axes[start + 1] - first):
        return 1, 0, 0.0
    if x > last and x <= last + tol * (last - axes[start + n - 2]):
        return 1, n - 2, 1.0
    return -1, -1, np.nan


@kernel
def _local_in_interval(axes, start, c, x):
    a = axes[start + c]
    t = (x - a) / (axes[start + c + 1] - a)
    if t < 0.0:
        t = 0.0
    elif t > 1.0:
        t = 1.0
    return t


@parallel_kernel
def _locate_lines(axes, offsets, points, tol, uniform, cell_out, local_out):
    """Locate points in an axis-aligned grid, along each axis on its grid lines.

    Parameters
    ----------
    axes : (sum(n_a),) float64
        The grid lines of every axis, concatenated; each strictly increasing.
    offsets : (d + 1,) int64
        Axis ``a`` is ``axes[offsets[a]:offsets[a + 1]]``.
    points : (n, d) float64
        Query points; NaN coordinates are outside.
    tol : float
        Snapping tolerance at the outer boundary, in units of the first/last
        cell width.
    uniform : tuple (origin (d,) float64, spacing (d,) float64)
        Empty arrays for a rectilinear grid: the cell is found by binary
        search. On a uniform grid the cell is guessed from
        ``(x - origin) / spacing`` and then corrected by at most a step or two
        against the stored grid lines, so that the result equals the binary
        search on the same lines bit for bit.
    cell_out : (n,) int64
        Written: flat cell id in C order of the cells, or -1 outside.
    local_out : (n, d) float64
        Written: parametric coordinates in [0, 1], NaN rows outside.

    Notes
    -----
    Along each axis the cell is the highest ``c`` with ``axes[c] <= x``,
    i.e. ``(count of lines <= x) - 1`` clipped to ``[0, n - 2]``.
    """
    origin, spacing = uniform
    guess = origin.shape[0] > 0
    n_points, d = points.shape
    for p in prange(n_points):
        flat = 0
        for a in range(d):
            start = offsets[a]
            n = offsets[a + 1] - start
            x = points[p, a]
            status, c, t = _snap(axes, start, n, x, tol)
            if status < 0:
                flat = -1
                break
            if status == 0:
                if guess:
                    g = math.floor((x - origin[a]) / spacing[a])
                    c = 0 if g < 0.0 else (n - 2 if g > n - 2 else int(g))
                    while c > 0 and axes[start + c] > x:
                        c -= 1
                    while c < n - 2 and axes[start + c + 1] <= x:
                        c += 1
                else:
                    c = min(max(_upper_bound(axes, start, n, x) - 1, 0), n - 2)
                t = _local_in_interval(axes, start, c, x)
            flat = flat * (n - 1) + c
            local_out[p, a] = t
        cell_out[p] = flat
        if flat < 0:
            for a in range(d):
                local_out[p, a] = np.nan


# --------------------------------------------------------------------------
# explicit cells: bounding boxes and bins
# --------------------------------------------------------------------------


@kernel
def _cell_boxes(points, cells, margin):
    """Bounding boxes of cells, each grown by ``margin`` times its largest extent.

    Parameters
    ----------
    points : (n, d) float64
    cells : (m, c) int64
    margin : float

    Returns
    -------
    lo, hi : (m, d) float64
    """
    m, nc = cells.shape
    d = points.shape[1]
    lo = np.empty((m, d))
    hi = np.empty((m, d))
    for c in range(m):
        ext = 0.0
        for a in range(d):
            v = points[cells[c, 0], a]
            mn = v
            mx = v
            for k in range(1, nc):
                v = points[cells[c, k], a]
                if v < mn:
                    mn = v
                if v > mx:
                    mx = v
            lo[c, a] = mn
            hi[c, a] = mx
            if mx - mn > ext:
                ext = mx - mn
        grow = margin * ext
        for a in range(d):
            lo[c, a] -= grow
            hi[c, a] += grow
    return lo, hi


@kernel
def _bin_of(x, lo, size, n):
    """Bin index of coordinate ``x`` along one axis, clipped to ``[0, n - 1]``.

    Monotone in ``x``, so a box ``[a, b]`` covers the bins
    ``_bin_of(a) .. _bin_of(b)`` and every point inside it falls in one of them.
    """
    b = math.floor((x - lo) / size)
    if b < 0.0:
        return 0
    if b > n - 1:
        return n - 1
    return int(b)


@kernel
def _bin_range(box_lo, box_hi, c, grid_lo, bin_size, n_bins, rng_lo, rng_hi):
    """Write into ``rng_lo``/``rng_hi`` (3,) the inclusive bin range of box ``c``."""
    for a in range(box_lo.shape[1]):
        rng_lo[a] = _bin_of(box_lo[c, a], grid_lo[a], bin_size[a], n_bins[a])
        rng_hi[a] = _bin_of(box_hi[c, a], grid_lo[a], bin_size[a], n_bins[a])


@kernel
def _build_bins(box_lo, box_hi, grid_lo, bin_size, n_bins):
    """Bucket cells into a uniform grid of bins by their bounding boxes.

    Parameters
    ----------
    box_lo, box_hi : (m, d) float64
        Cell bounding boxes.
    grid_lo : (3,) float64
        Lower corner of the bin grid (unused trailing axes: 0).
    bin_size : (3,) float64
        Bin widths (unused trailing axes: 1).
    n_bins : (3,) int64
        Bins per axis (unused trailing axes: 1); bins are numbered in C order.

    Returns
    -------
    start : (prod(n_bins) + 1,) int64
        Bin ``b`` lists ``entries[start[b]:start[b + 1]]``.
    entries : (start[-1],) int64
        Cell ids, increasing within each bin.
    """
    m = box_lo.shape[0]
    total = n_bins[0] * n_bins[1] * n_bins[2]
    start = np.zeros(total + 1, dtype=np.int64)
    rng_lo = np.zeros(3, dtype=np.int64)
    rng_hi = np.zeros(3, dtype=np.int64)
    for c in range(m):
        _bin_range(box_lo, box_hi, c, grid_lo, bin_size, n_bins, rng_lo, rng_hi)
        for i in range(rng_lo[0], rng_hi[0] + 1):
            for j in range(rng_lo[1], rng_hi[1] + 1):
                for k in range(rng_lo[2], rng_hi[2] + 1):
                    start[(i * n_bins[1] + j) * n_bins[2] + k + 1] += 1
    for b in range(total):
        start[b + 1] += start[b]
    entries = np.empty(start[total], dtype=np.int64)
    cursor = start[:total].copy()
    for c in range(m):
        _bin_range(box_lo, box_hi, c, grid_lo, bin_size, n_bins, rng_lo, rng_hi)
        for i in range(rng_lo[0], rng_hi[0] + 1):
            for j in range(rng_lo[1], rng_hi[1] + 1):
                for k in range(rng_lo[2], rng_hi[2] + 1):
                    b = (i * n_bins[1] + j) * n_bins[2] + k
                    entries[cursor[b]] = c
                    cursor[b] += 1
    return start, entries


# --------------------------------------------------------------------------
# explicit cells: inside tests
# --------------------------------------------------------------------------


@kernel
def _in_triangle(points, cells, c, q, tol, out):
    i0 = cells[c, 0]
    ax = points[i0, 0]
    ay = points[i0, 1]
    e1x = points[cells[c, 1], 0] - ax
    e1y = points[cells[c, 1], 1] - ay
    e2x = points[cells[c, 2], 0] - ax
    e2y = points[cells[c, 2], 1] - ay
    wx = q[0] - ax
    wy = q[1] - ay
    det = e1x * e2y - e1y * e2x
    l1 = (wx * e2y - wy * e2x) / det
    l2 = (e1x * wy - e1y * wx) / det
    l0 = 1.0 - l1 - l2
    if not (l0 >= -tol and l1 >= -tol and l2 >= -tol):
        return False
    l0 = max(l0, 0.0)
    l1 = max(l1, 0.0)
    l2 = max(l2, 0.0)
    s = l0 + l1 + l2
    out[0] = l1 / s
    out[1] = l2 / s
    return True


@kernel
def _in_tetra(points, cells, c, q, tol, out):
    i0 = cells[c, 0]
    ox = points[i0, 0]
    oy = points[i0, 1]
    oz = points[i0, 2]
    i1 = cells[c, 1]
    i2 = cells[c, 2]
    i3 = cells[c, 3]
    ax = points[i1, 0] - ox
    ay = points[i1, 1] - oy
    az = points[i1, 2] - oz
    bx = points[i2, 0] - ox
    by = points[i2, 1] - oy
    bz = points[i2, 2] - oz
    cx = points[i3, 0] - ox
    cy = points[i3, 1] - oy
    cz = points[i3, 2] - oz
    wx = q[0] - ox
    wy = q[1] - oy
    wz = q[2] - oz
    # rows of the inverse are the cross products / det (Cramer's rule)
    bcx = by * cz - bz * cy
    bcy = bz * cx - bx * cz
    bcz = bx * cy - by * cx
    det = ax * bcx + ay * bcy + az * bcz
    cax = cy * az - cz * ay
    cay = cz * ax - cx * az
    caz = cx * ay - cy * ax
    abx = ay * bz - az * by
    aby = az * bx - ax * bz
    abz = ax * by - ay * bx
    l1 = (wx * bcx + wy * bcy + wz * bcz) / det
    l2 = (wx * cax + wy * cay + wz * caz) / det
    l3 = (wx * abx + wy * aby + wz * abz) / det
    l0 = 1.0 - l1 - l2 - l3
    if not (l0 >= -tol and l1 >= -tol and l2 >= -tol and l3 >= -tol):
        return False
    l0 = max(l0, 0.0)
    l1 = max(l1, 0.0)
    l2 = max(l2, 0.0)
    l3 = max(l3, 0.0)
    s = l0 + l1 + l2 + l3
    out[0] = l1 / s
    out[1] = l2 / s
    out[2] = l3 / s
    return True


@kernel
def _accept_parametric(r, tol, out, k):
    if not (r >= -tol and r <= 1.0 + tol):
        return False
    out[k] = min(max(r, 0.0), 1.0)
    return True


@kernel
def _in_quad(points, cells, c, q, tol, out):
    """Invert the bilinear map of a VTK_QUAD by Newton's method from its centre."""
    i0 = cells[c, 0]
    i1 = cells[c, 1]
    i2 = cells[c, 2]
    i3 = cells[c, 3]
    x0 = points[i0, 0]
    y0 = points[i0, 1]
    x1 = points[i1, 0]
    y1 = points[i1, 1]
    x2 = points[i2, 0]
    y2 = points[i2, 1]
    x3 = points[i3, 0]
    y3 = points[i3, 1]
    r = 0.5
    s = 0.5
    step = np.inf
    for _ in range(_NEWTON_MAX_ITER):
        w0 = (1.0 - r) * (1.0 - s)
        w1 = r * (1.0 - s)
        w2 = r * s
        w3 = (1.0 - r) * s
        fx = w0 * x0 + w1 * x1 + w2 * x2 + w3 * x3 - q[0]
        fy = w0 * y0 + w1 * y1 + w2 * y2 + w3 * y3 - q[1]
        jrx = (1.0 - s) * (x1 - x0) + s * (x2 - x3)
        jry = (1.0 - s) * (y1 - y0) + s * (y2 - y3)
        jsx = (1.0 - r) * (x3 - x0) + r * (x2 - x1)
        jsy = (1.0 - r) * (y3 - y0) + r * (y2 - y1)
        det = jrx * jsy - jry * jsx
        if det == 0.0:
            return False
        dr = (fx * jsy - fy * jsx) / det
        ds = (jrx * fy - jry * fx) / det
        r -= dr
        s -= ds
        step = max(abs(dr), abs(ds))
        if not (step < 1e3):
            return False
        if step < _NEWTON_STOP:
            break
    if not (step < _NEWTON_ACCEPT):
        return False
    return _accept_parametric(r, tol, out, 0) and _accept_parametric(s, tol, out, 1)


@kernel
def _in_hexahedron(points, cells, c, q, tol, out):
    """Invert the trilinear map of a VTK_HEXAHEDRON by Newton's method from its centre.

    Corner ``v`` has parametric coordinates ``(v ^ (v >> 1)) & 1``,
    ``(v >> 1) & 1`` and ``(v >> 2) & 1`` (VTK's order).
    """
    r = 0.5
    s = 0.5
    t = 0.5
    step = np.inf
    for _ in range(_NEWTON_MAX_ITER):
        fx = -q[0]
        fy = -q[1]
        fz = -q[2]
        j00 = 0.0
        j01 = 0.0
        j02 = 0.0
        j10 = 0.0
        j11 = 0.0
        j12 = 0.0
        j20 = 0.0
        j21 = 0.0
        j22 = 0.0
        for v in range(8):
            br = (v ^ (v >> 1)) & 1
            bs = (v >> 1) & 1
            bt = (v >> 2) & 1
            fr = r if br else 1.0 - r
            fs = s if bs else 1.0 - s
            ft = t if bt else 1.0 - t
            sr = 1.0 if br else -1.0
            ss = 1.0 if bs else -1.0
            st = 1.0 if bt else -1.0
            w = fr * fs * ft
            dwr = sr * fs * ft
            dws = fr * ss * ft
            dwt = fr * fs * st
            p = cells[c, v]
            px = points[p, 0]
            py = points[p, 1]
            pz = points[p, 2]
            fx += w * px
            fy += w * py
            fz += w * pz
            j00 += dwr * px
            j01 += dws * px
            j02 += dwt * px
            j10 += dwr * py
            j11 += dws * py
            j12 += dwt * py
            j20 += dwr * pz
            j21 += dws * pz
            j22 += dwt * pz
        c00 = j11 * j22 - j12 * j21
        c01 = j12 * j20 - j10 * j22
        c02 = j10 * j21 - j11 * j20
        det = j00 * c00 + j01 * c01 + j02 * c02
        if det == 0.0:
            return False
        dr = (fx * c00 + fy * (j02 * j21 - j01 * j22) + fz * (j01 * j12 - j02 * j11)) / det
        ds = (fx * c01 + fy * (j00 * j22 - j02 * j20) + fz * (j02 * j10 - j00 * j12)) / det
        dt = (fx * c02 + fy * (j01 * j20 - j00 * j21) + fz * (j00 * j11 - j01 * j10)) / det
        r -= dr
        s -= ds
        t -= dt
        step = max(abs(dr), abs(ds), abs(dt))
        if not (step < 1e3):
            return False
        if step < _NEWTON_STOP:
            break
    if not (step < _NEWTON_ACCEPT):
        return False
    return (_accept_parametric(r, tol, out, 0) and _accept_parametric(s, tol, out, 1)
            and _accept_parametric(t, tol, out, 2))


@kernel
def _in_cell(points, cells, kind, c, q, tol, out):
    if kind == TRIANGLE:
        return _in_triangle(points, cells, c, q, tol, out)
    if kind == TETRA:
        return _in_tetra(points, cells, c, q, tol, out)
    if kind == QUAD:
        return _in_quad(points, cells, c, q, tol, out)
    return _in_hexahedron(points, cells, c, q, tol, out)


@parallel_kernel
def _locate_in_cells(points, cells, kind, grid_lo, bin_size, n_bins, start, entries,
                     queries, tol, cell_out, local_out):
    """Locate query points among explicit cells through the bin grid.

    Parameters
    ----------
    points : (n, d) float64
        Grid points.
    cells : (m, c) int64
        Connectivity in VTK order.
    kind : int
        ``TRIANGLE``, ``QUAD``, ``TETRA`` or ``HEXAHEDRON``.
    grid_lo, bin_size, n_bins, start, entries
        The bins of :func:`_build_bins`; the bin grid covers every grown box.
    queries : (q, d) float64
        NaN coordinates are outside.
    tol : float
        Parametric/barycentric tolerance.
    cell_out : (q,) int64
        Written: highest id of a cell containing the point, or -1.
    local_out : (q, d) float64
        Written: local coordinates (parametric, or barycentric of vertices
        1..d), NaN rows outside.
    """
    n_q, d = queries.shape
    for p in prange(n_q):
        cell_out[p] = -1
        b = 0
        inside = True
        for a in range(3):
            if a < d:
                x = queries[p, a]
                hi = grid_lo[a] + bin_size[a] * n_bins[a]
                if not (x >= grid_lo[a] and x <= hi):
                    inside = False
                    break
                b = b * n_bins[a] + _bin_of(x, grid_lo[a], bin_size[a], n_bins[a])
            else:
                b = b * n_bins[a]
        if inside:
            q = queries[p]
            row = local_out[p]
            for e in range(start[b + 1] - 1, start[b] - 1, -1):
                c = entries[e]
                if _in_cell(points, cells, kind, c, q, tol, row):
                    cell_out[p] = c
                    break
        if cell_out[p] < 0:
            for a in range(d):
                local_out[p, a] = np.nan


# --------------------------------------------------------------------------
# Python-side wrappers
# --------------------------------------------------------------------------

#: Grow each cell's bounding box by this many tolerances times its extent: the
#: region the inside tests accept reaches at most ``2 * d * TOLERANCE`` times
#: the extent beyond the corners' box, so every accepted point is in the box.
_BOX_MARGIN = 16.0 * TOLERANCE


#: The ``uniform`` argument's arrays for a rectilinear grid.
_NO_LINES = read_only(np.empty(0))


class CellLocator:
    """Bins over the bounding boxes of a set of cells, built once.

    Parameters
    ----------
    points : (n, d) float64
        Grid points, ``d`` in {2, 3}.
    cells : (m, c) int64
        Connectivity.
    kind : int
        One of the kernel cell kinds.
    cells_per_bin : float
        Target average number of cells per bin.
    """

    __slots__ = ("points", "cells", "kind", "grid_lo", "bin_size", "n_bins", "start", "entries")

    def __init__(self, points, cells, kind, *, cells_per_bin=1.0):
        points = read_only(points)
        cells = read_only(cells)
        self.points = points
        self.cells = cells
        self.kind = int(kind)
        box_lo, box_hi = _cell_boxes(points, cells, _BOX_MARGIN)
        d = points.shape[1]
        lo = box_lo.min(axis=0)
        hi = box_hi.max(axis=0)
        extent = hi - lo
        m = cells.shape[0]
        target = max(1.0, m / cells_per_bin)
        h = float(np.prod(extent) / target) ** (1.0 / d)
        counts = np.clip(np.ceil(extent / h), 1, max(1, int(target))).astype(np.int64)
        self.grid_lo = np.zeros(3)
        self.bin_size = np.ones(3)
        self.n_bins = np.ones(3, dtype=np.int64)
        self.grid_lo[:d] = lo
        self.bin_size[:d] = extent / counts
        self.n_bins[:d] = counts
        self.start, self.entries = _build_bins(box_lo, box_hi, self.grid_lo,
                                               self.bin_size, self.n_bins)

    def locate(self, queries):
        """Cell ids and local coordinates of ``queries`` ((q, d) float64)."""
        n, d = queries.shape
        cell = np.empty(n, dtype=np.int64)
        local = np.empty((n, d), dtype=np.float64)
        _locate_in_cells(self.points, self.cells, self.kind, self.grid_lo, self.bin_size,
                         self.n_bins, self.start, self.entries, read_only(queries), TOLERANCE,
                         cell, local)
        return cell, local


def locate_axis_aligned(axes, queries, *, origin=None, spacing=None):
    """Locate ``queries`` ((n, d) float64) in the grid spanned by ``axes``.

    With ``origin`` and ``spacing`` the uniform (arithmetic) kernel is used.
    """
    flat = read_only(np.concatenate(axes))
    offsets = np.zeros(len(axes) + 1, dtype=np.int64)
    offsets[1:] = np.cumsum([len(a) for a in axes])
    offsets = read_only(offsets)
    queries = read_only(queries)
    n, d = queries.shape
    cell = np.empty(n, dtype=np.int64)
    local = np.empty((n, d), dtype=np.float64)
    if origin is None:
        uniform = (_NO_LINES, _NO_LINES)
    else:
        uniform = (read_only(np.asarray(origin, dtype=np.float64)),
                   read_only(np.asarray(spacing, dtype=np.float64)))
    _locate_lines(flat, offsets, queries, TOLERANCE, uniform, cell, local)
    return cell, local
