"""Screened Poisson surface reconstruction on a regular grid with a multigrid solver."""

from __future__ import annotations

import numpy as np

from volvis_ref._validate import as_choice, as_int, as_points, as_scalar
from volvis_ref.reconstruct import _poisson_kernels

__all__ = ["poisson", "poisson_indicator"]

#: deepest regular grid (2**10 cells along the longest side: about 4 GB of float32 arrays)
GRID_MAX_DEPTH = 10
#: deepest octree
OCTREE_MAX_DEPTH = 12
#: narrowest splat kernel, in cells: narrower kernels on samples denser than the grid leave
#: a rough right-hand side (on 200,000 knot points at depth 8 the mean error was 0.0042 % of
#: the diagonal at 1 cell, 0.0018 at 1.5, 0.0012 at 2; Open3D 0.0019)
MIN_WIDTH = 2.0


# --------------------------------------------------------------------- contouring
def _contour(values, level, *, spacing, origin):
    """Marching cubes of a node grid as a :class:`~volvis_ref.mesh.Mesh` (outward faces).

    ``values >= level`` is inside. The one place that picks the contouring
    implementation of this subpackage: :func:`volvis_ref.contour.marching_cubes`
    (topological method, closed and manifold away from the grid's border).
    """
    from volvis_ref.contour import marching_cubes
    from volvis_ref.mesh import Mesh

    if not (values.min() < level < values.max()):
        return Mesh(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64))
    return marching_cubes(values, level, spacing=spacing, origin=origin, method="topological",
                          normals=True)


# --------------------------------------------------------------------- the grid
def _grid_layout(points, cells_long, n_levels, scale):
    """Origin, spacing and node shape of the solver's grid around ``points``.

    The longest side of the bounding box, times ``scale``, gets ``cells_long``
    cells of size ``h``; the other sides get the same margin and the same
    ``h``, their cell counts rounded up to a multiple of ``2**(n_levels - 1)``
    (at least two coarse cells) so that every level of the multigrid
    hierarchy is a grid of whole cells. The box is centred on the points.
    """
    lo = points.min(axis=0)
    hi = points.max(axis=0)
    extent = hi - lo
    longest = float(extent.max())
    if longest <= 0.0:
        longest = 1.0
    side = longest * scale
    h = side / cells_long
    step = 2 ** (n_levels - 1)
    cells = np.empty(3, dtype=np.int64)
    for a in range(3):
        need = extent[a] + (side - longest)
        cells[a] = max(2, int(np.ceil(need / (h * step) - 1e-9))) * step
    cells[int(np.argmax(extent))] = cells_long
    centre = 0.5 * (lo + hi)
    origin = centre - 0.5 * cells * h
    return origin, h, tuple(int(c) + 1 for c in cells)


def _n_levels(cells_long):
    """Multigrid levels for ``cells_long`` cells: halve while even and >= 8."""
    levels = 1
    c = cells_long
    while c % 2 == 0 and c >= 8:
        c //= 2
        levels += 1
    return levels


def _sample_areas(points, k=10):
    """Surface area each sample stands for: ``pi r_k^2 / k`` (``r_k``: k-th neighbour).

    Clipped to ``[0.1, 10]`` times the median so isolated samples or
    duplicates cannot dominate.
    """
    from scipy.spatial import cKDTree

    n = points.shape[0]
    kk = min(k + 1, n)
    if kk < 2:
        return np.ones(n)
    dist, _ = cKDTree(points).query(points, k=kk, workers=-1)
    r = dist[:, -1]
    area = np.pi * r * r / (kk - 1)
    med = float(np.median(area))
    if med <= 0.0:
        return np.ones(n)
    return np.clip(area, 0.1 * med, 10.0 * med)


# --------------------------------------------------------------------- multigrid
#: Levels with fewer nodes than this run serial kernels: starting threads for
#: every half sweep costs more than the sweep there.
_PARALLEL_NODES = 1 << 17


class _Multigrid:
    """Multigrid for ``(-Lap_h + diag(s)) x = b`` with ``x = 0`` on the boundary.

    Level 0 is the finest. Right-hand side and screening of the coarser
    levels are full-weighting restrictions of the finer ones (for the
    diagonal ``s`` this is the row-sum lumping of the Galerkin product
    ``R diag(s) P``); the Laplacian is rediscretised with spacing ``2h``.
    """

    def __init__(self, b, s, h, n_levels, *, pre=2, post=2, coarse_sweeps=30):
        self.pre, self.post, self.coarse_sweeps = pre, post, coarse_sweeps
        self.b = [b]
        self.s = [s]
        self.h2 = [h * h]
        for _ in range(1, n_levels):
            shape = tuple((n - 1) // 2 + 1 for n in self.b[-1].shape)
            bc = np.empty(shape, dtype=b.dtype)
            sc = np.empty(shape, dtype=b.dtype)
            threads = self._threads(len(self.b) - 1)
            _poisson_kernels._restrict(self.b[-1], bc, threads)
            _poisson_kernels._restrict(self.s[-1], sc, threads)
            self.b.append(bc)
            self.s.append(sc)
            self.h2.append(self.h2[-1] * 4.0)
        self.dinv = [(1.0 / (6.0 + h2 * s)).astype(b.dtype) for h2, s in zip(self.h2, self.s)]
        self.r = [np.empty_like(x) for x in self.b]
        self.e = [np.empty_like(x) for x in self.b]
        self.rc = [None] + [np.empty_like(x) for x in self.b[1:]]

    def _threads(self, level) -> bool:
        """Whether the kernels of a level run on all threads (by the level's size)."""
        return self.b[level].size >= _PARALLEL_NODES

    def _vcycle(self, level, x, b):
        s, h2, dinv = self.s[level], self.h2[level], self.dinv[level]
        threads = self._threads(level)
        smooth = _poisson_kernels._rbgs
        if level == len(self.b) - 1:
            smooth(x, b, dinv, h2, self.coarse_sweeps, False, threads)
            smooth(x, b, dinv, h2, self.coarse_sweeps, True, threads)
            return
        smooth(x, b, dinv, h2, self.pre, False, threads)
        r = self.r[level]
        _poisson_kernels._residual(x, b, s, h2, r, threads)
        bc, ec = self.rc[level + 1], self.e[level + 1]
        _poisson_kernels._restrict(r, bc, threads)
        ec[...] = 0.0
        self._vcycle(level + 1, ec, bc)
        _poisson_kernels._prolong_add(ec, x, threads)
        smooth(x, b, dinv, h2, self.post, True, threads)

    def precondition(self, r):
        """One symmetric V-cycle from zero: an approximation of ``A^-1 r``.

        The result is a buffer of this object, overwritten by the next call.
        """
        z = self.e[0]
        z[...] = 0.0
        self._vcycle(0, z, r)
        return z

    def fmg(self, *, cycles_per_level=1):
        """Full multigrid: coarsest solve, then prolongation and V-cycles level by level."""
        top = len(self.b) - 1
        x = np.zeros_like(self.b[top])
        self._vcycle(top, x, self.b[top])
        for level in range(top - 1, -1, -1):
            fine = np.zeros_like(self.b[level])
            _poisson_kernels._prolong_add(x, fine, self._threads(level))
            x = fine
            for _ in range(cycles_per_level):
                self._vcycle(level, x, self.b[level])
        return x


def _pcg(mg, u, screen_weight, *, x0, max_iter, tol):
    """Conjugate gradients on the exactly screened system, preconditioned by ``mg``.

    The operator is ``A x = -Lap_h x + sum_s screen_weight[s] hat_s x(p_s)``
    (the screening not lumped: ``x(p_s)`` is the trilinear interpolation);
    the preconditioner is one symmetric V-cycle of the lumped system. Stops
    when ``|b - A x| <= tol |b|`` or after ``max_iter`` iterations.

    Returns ``(x, relative residual history)``.
    """
    b = mg.b[0]
    h2 = mg.h2[0]

    def apply(x, out):
        _poisson_kernels._laplacian(x, h2, out)
        at_samples = _poisson_kernels._interp_trilinear(x, u)
        _poisson_kernels._splat_trilinear_add(u, screen_weight * at_samples, out)
        return out

    x = x0
    b_norm = max(float(np.sqrt(_poisson_kernels._dot(b, b))), 1e-300)
    ap = np.empty_like(b)
    r = b - apply(x, ap)
    rr = float(_poisson_kernels._dot(r, r))
    history = [np.sqrt(rr) / b_norm]
    if history[-1] <= tol or max_iter == 0:
        return x, history
    p = mg.precondition(r).copy()
    z = p
    rz = float(_poisson_kernels._dot(r, z))
    for _ in range(max_iter):
        apply(p, ap)
        alpha = rz / float(_poisson_kernels._dot(p, ap))
        rr = _poisson_kernels._axpy_pair(x, r, p, ap, alpha)
        history.append(np.sqrt(rr) / b_norm)
        if history[-1] <= tol:
            break
        z = mg.precondition(r)
        rz_new = float(_poisson_kernels._dot(r, z))
        _poisson_kernels._xpby(z, rz_new / rz, p)
        rz = rz_new
    return x, history


# --------------------------------------------------------------------- public API
def _check_inputs(points, normals):
    pts = as_points(points, name="points", dim=3, min_points=4)
    nrm = as_points(normals, name="normals", dim=3)
    if nrm.shape[0] != pts.shape[0]:
        raise ValueError(f"normals must have one row per point ({pts.shape[0]}), "
                         f"got {nrm.shape[0]} rows")
    length = np.linalg.norm(nrm, axis=1)
    if np.any(length <= 0.0):
        raise ValueError(f"normals must be non-zero (row {int(np.argmin(length))} is zero)")
    if np.ptp(pts, axis=0).max() <= 0.0:
        raise ValueError("points must not all coincide")
    return pts, nrm / length[:, None]


def _options(screening, samples_per_node, scale, max_cycles, tol):
    """The solver options, checked (one place for both methods)."""
    return dict(screening=as_scalar(screening, name="screening", nonnegative=True),
                samples_per_node=as_scalar(samples_per_node, name="samples_per_node",
                                           nonnegative=True),
                scale=as_scalar(scale, name="scale", low=1.0, high=10.0),
                max_cycles=as_int(max_cycles, name="max_cycles", low=0),
                tol=as_scalar(tol, name="tol", positive=True))


def _indicator(pts, nrm, *, depth, resolution, screening, samples_per_node, scale, max_cycles,
               tol):
    """Everything of the regular-grid reconstruction up to the indicator grid (a dict)."""
    if resolution is None:
        depth = as_int(depth, name="depth", low=2, high=GRID_MAX_DEPTH)
        cells_long = 2 ** depth
    else:
        resolution = as_int(resolution, name="resolution", low=4, high=1024)
        cells_long = -(-resolution // 8) * 8
    opts = _options(screening, samples_per_node, scale, max_cycles, tol)
    scale = opts.pop("scale")
    n_levels = _n_levels(cells_long)
    origin, h, shape = _grid_layout(pts, cells_long, n_levels, scale)
    return _solve_grid(pts, nrm, _sample_areas(pts), origin, h, shape, n_levels, **opts)


def _solve_grid(pts, nrm, area, origin, h, shape, n_levels, *, screening, samples_per_node,
                max_cycles, tol):
    """The screened Poisson indicator on one regular node grid (a dict).

    ``area`` is each sample's area (:func:`_sample_areas`); the grid has
    ``shape`` nodes of spacing ``h`` from ``origin`` and ``n_levels``
    multigrid levels. Shared by the regular-grid method and the coarsest,
    dense level of the octree method.
    """
    u = np.ascontiguousarray((pts - origin) / h)
    width = np.clip(np.sqrt(samples_per_node * area) / h, MIN_WIDTH, 20.0)
    # staggered vector field and its divergence (the right-hand side)
    v = []
    for a in range(3):
        sh = np.array(shape, dtype=np.int64)
        sh[a] -= 1
        deposit = np.ascontiguousarray(nrm[:, a] * area) / h ** 3
        v.append(_poisson_kernels._splat_staggered(u, deposit, width, a, sh))
    div = np.empty(shape)
    _poisson_kernels._divergence(v[0], v[1], v[2], h, div)
    # lumped screening: beta * sum_s area_s hat_node(p_s) / h^3, beta = alpha / h
    beta = screening / h
    s = np.zeros(shape)
    _poisson_kernels._splat_trilinear_add(u, area * (beta / h ** 3), s)
    target = 0.5
    b = (div + s * target).astype(np.float32)
    mg = _Multigrid(b, s.astype(np.float32), h, n_levels)
    chi, history = _pcg(mg, u, area * (beta / h ** 3), x0=mg.fmg(),
                        max_iter=max_cycles, tol=tol)
    at_samples = _poisson_kernels._interp_trilinear(chi, u)
    return dict(chi=chi, h=h, origin=origin, shape=shape, u=u, area=area, field=v, width=width,
                level=float(at_samples.mean()), residuals=history, n_levels=n_levels)


def poisson_indicator(points, normals, *, depth: int = 8, resolution: int | None = None,
                      screening: float = 4.0, samples_per_node: float = 1.5,
                      scale: float = 1.1, max_cycles: int = 20,
                      tol: float = 1e-2):
    """The indicator function of screened Poisson reconstruction, as a Field.

    See :func:`poisson` for the method and the parameters. The field's
    ``level`` is the iso-level :func:`poisson` contours (the mean of the
    indicator at the samples); values above it are inside.

    Returns
    -------
    Field
        ``chi`` on the solver's grid (about 0 outside, 1 inside).
    """
    from volvis_ref.field import Field

    pts, nrm = _check_inputs(points, normals)
    out = _indicator(pts, nrm, depth=depth, resolution=resolution, screening=screening,
                     samples_per_node=samples_per_node, scale=scale, max_cycles=max_cycles, tol=tol)
    return Field(out["chi"], spacing=out["h"], origin=out["origin"], name="poisson indicator",
                 level=out["level"])


def poisson(points, normals, *, depth: int = 8, resolution: int | None = None,
            method: str = "octree", screening: float = 4.0, samples_per_node: float = 1.5,
            scale: float = 1.1, trim: float | None = None, max_cycles: int = 20, tol: float = 1e-2):
    """Screened Poisson surface reconstruction from oriented points.

    1. The oriented normals, each weighted by the surface area its sample
       stands for (``pi r^2 / k`` with ``r`` the distance to the 10th nearest
       neighbour), are splatted into a vector field ``V`` on the edges of a
       regular grid (staggered, so that the discrete divergence of a discrete
       gradient is the 7-point Laplacian). The kernel is a quadratic
       B-spline of width ``max(2 h, sqrt(samples_per_node * area))``: where the
       samples are sparser than the grid, they are spread wider (the role
       ``samples_per_node`` plays in the octree of the papers).
    2. The indicator function ``chi`` (1 inside, 0 outside, ``grad chi ~ -V``
       for outward normals) minimises
       ``int |grad chi + V|^2 + (alpha / h) sum_s area_s (chi(p_s) - 1/2)^2``,
       i.e. solves the screened Poisson equation
       ``-Lap chi + S (chi - 1/2) = div V`` with ``chi = 0`` on the box
       (``chi(p_s)``: trilinear interpolation). It is solved by conjugate
       gradients preconditioned with one multigrid V(2, 2)-cycle (red-black
       Gauss-Seidel, full weighting, trilinear prolongation, the screening
       lumped onto the nodes in the preconditioner only), started from a
       full-multigrid solution, until the relative residual is below ``tol``.
    3. The iso-level is the mean of ``chi`` at the samples (trilinear), and
       the surface is its marching-cubes isosurface
       (:func:`volvis_ref.contour.marching_cubes`, topological method).

    With ``method="octree"`` (the default), steps 1 and 2 are done on a grid
    of ``2**7`` cells along the longest side and then, level by level down to
    ``2**depth`` cells, only in a band of 8 x 8 x 8-node bricks around the
    samples (those within ``1.5 w + 2`` cells of a sample, ``w`` its splat
    width in that level's cells). A finer level starts from the trilinear
    prolongation of the coarser one, keeps it outside its band (the band's
    boundary values), and relaxes its own screened equation there by
    red-black Gauss-Seidel (5 rounds of 4 sweeps, the exact screening
    brought in by a defect correction of the lumped one after each round):
    the cascadic solve of Kazhdan and Hoppe (2013). Memory and time then
    grow with the surface's area, not the box's volume. The surface is
    marching cubes on the finest level's grid, visited only in the bricks
    where the indicator can cross the level, so it has no cracks where the
    octree changes level. Like the octree of the papers, it is adapted to
    the sampling density: a level exists around a sample only while the
    sample's kernel ``sqrt(samples_per_node * area)`` spans at most 2.5 of
    its cells, and ``depth`` is lowered to the deepest level that at least
    half of the samples reach (200,000 points on the benchmark knot stop at
    depth 9, as Open3D's octree does). The mesh has the cells of that level
    everywhere, also where the band is coarser. Lower ``samples_per_node``
    to refine deeper. ``method="grid"`` solves on the full regular grid
    (steps 1-3 as written; ``depth <= 10``), the version the lesson builds.

    Parameters
    ----------
    points : (n, 3) array_like of float
        Sample positions, ``n >= 4``, finite, not all equal.
    normals : (n, 3) array_like of float
        Oriented outward normals (any non-zero length; they are normalised).
    depth : int
        The longest side of the box gets ``2**depth`` cells at the finest
        level (``2 <= depth <= 12`` for the octree, ``<= 10`` for the grid);
        the other sides get cells of the same size. Ignored when
        ``resolution`` is given.
    resolution : int, optional
        With ``method="grid"`` only: cells along the longest side instead of
        ``2**depth``, rounded up to a multiple of 8.
    method : {"octree", "grid"}
        Adaptive octree (default) or one regular grid, see above.
    screening : float
        ``alpha >= 0``, the weight of the interpolation term relative to the
        gradient term at the scale of one cell (0: the unscreened 2006 method).
    samples_per_node : float
        ``>= 0``: the splat kernel of a sample is ``sqrt(samples_per_node *
        area)`` wide (at least two cells), and with the octree a level is
        refined around a sample only while that kernel spans at most 2.5 of
        its cells. Larger for noisy samples (smoother), smaller to refine
        deeper on sparse ones.
    scale : float
        The box is the points' bounding box enlarged so that its longest side
        is ``scale`` times the points' longest extent (``1 <= scale <= 10``);
        every side gets the same margin.
    trim : float, optional
        If given, in ``[0, 1)``: remove the vertices whose density is below
        this quantile of the vertex densities, with their faces (the mesh is
        then no longer closed).
    max_cycles : int
        Most conjugate-gradient iterations after the full-multigrid start
        (each costs one V-cycle); 0 keeps the full-multigrid solution of the
        lumped system.
    tol : float
        Relative residual ``|b - A chi| / |b|`` at which the iterations stop.
        The residual is dominated by the thin layer of samples; on the
        benchmark knot, 1e-2 moves the surface by less than 1e-3 cells from
        the converged one (mean error 0.0031 % vs 0.0029 % of the diagonal).

    Returns
    -------
    mesh : Mesh
        The isosurface, faces oriented outward. Closed when it does not
        reach the box and ``trim`` is None.
    densities : (n_vertices,) float64
        Sample density at each vertex: the samples splatted with the same
        kernels as the normals (unit weight each, so a number of samples per
        grid node), interpolated trilinearly.
        Low where the surface was extrapolated far from any sample.

    Raises
    ------
    ValueError, TypeError
        Bad shapes, NaN or infinity, mismatched lengths, zero normals, fewer
        than 4 points, bad options.

    Notes
    -----
    With ``method="grid"``, memory and time grow with the box's volume
    (float32 grids, about a dozen arrays of the grid's size; depth 8 on the
    50,000-point knot is 257 x 257 x 129 nodes). Shorter sides of the box get
    fewer cells of the same size, rounded up so that every multigrid level is
    a whole grid. The octree's band levels hold four float32 arrays of their
    bricks' nodes; on 200,000 points of the knot tube, depth 10 peaks at
    about 1 GB (see ``benchmarks/bench_poisson_octree.py``).

    The octree's vertex normals are the area-weighted normals of the faces
    around each vertex; its densities are the samples' splat count on the
    finest level (0 where the surface runs through cells with no sample
    within the band).

    References
    ----------
    Kazhdan, M., Bolitho, M., Hoppe, H. "Poisson surface reconstruction",
    *Symposium on Geometry Processing* 2006, 61-70,
    DOI 10.2312/SGP/SGP06/061-070.
    Kazhdan, M., Hoppe, H. "Screened Poisson surface reconstruction",
    *ACM Transactions on Graphics* 32(3), 2013, DOI 10.1145/2487228.2487237.
    """
    from volvis_ref.mesh import Mesh

    pts, nrm = _check_inputs(points, normals)
    if trim is not None:
        trim = as_scalar(trim, name="trim", low=0.0)
        if trim >= 1.0:
            raise ValueError(f"trim must be a quantile in [0, 1), got {trim}")
    method = as_choice(method, ("octree", "grid"), name="method")
    if method == "grid":
        mesh, densities = _poisson_grid(pts, nrm, depth=depth, resolution=resolution,
                                        screening=screening, samples_per_node=samples_per_node,
                                        scale=scale, max_cycles=max_cycles, tol=tol)
    else:
        if resolution is not None:
            raise ValueError("resolution is an option of method='grid' (the octree's finest "
                             "level has 2**depth cells along the longest side)")
        mesh, densities = _poisson_octree(pts, nrm, depth=depth, screening=screening,
                                          samples_per_node=samples_per_node, scale=scale,
                                          max_cycles=max_cycles, tol=tol)
    if mesh.n_vertices == 0:
        return mesh, np.zeros(0)
    if trim is not None:
        keep_vertex = densities >= np.quantile(densities, trim)
        keep_face = keep_vertex[mesh.faces].all(axis=1)
        used = np.zeros(mesh.n_vertices, dtype=bool)
        used[mesh.faces[keep_face].reshape(-1)] = True
        new_id = np.cumsum(used) - 1
        faces = new_id[mesh.faces[keep_face]]
        normals = None if mesh.normals is None else mesh.normals[used]
        mesh = Mesh(mesh.vertices[used], faces, normals=normals)
        densities = densities[used]
    return mesh, densities


def _poisson_grid(pts, nrm, *, depth, resolution, **options):
    """Mesh and vertex densities of the regular-grid method."""
    out = _indicator(pts, nrm, depth=depth, resolution=resolution, **options)
    h, origin = out["h"], out["origin"]
    mesh = _contour(out["chi"], out["level"], spacing=(h, h, h), origin=origin)
    if mesh.n_vertices == 0:
        return mesh, np.zeros(0)
    count = _poisson_kernels._splat_staggered(out["u"], np.ones(pts.shape[0]), out["width"], -1,
                                              np.array(out["shape"], dtype=np.int64))
    densities = _poisson_kernels._interp_trilinear(
        count, np.ascontiguousarray((mesh.vertices - origin) / h))
    return mesh, densities


def _poisson_octree(pts, nrm, *, depth, **options):
    """Mesh and vertex densities of the octree method."""
    from volvis_ref.mesh import Mesh
    from volvis_ref.reconstruct import _octree_poisson as _op

    depth = as_int(depth, name="depth", low=2, high=OCTREE_MAX_DEPTH)
    opts = _options(**options)
    area = _sample_areas(pts)
    levels, origin, level, _ = _op.octree_indicator(pts, nrm, area, depth=depth, **opts)
    vertices, faces = _op.extract(levels, origin, level)
    if len(vertices) == 0:
        return Mesh(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)), np.zeros(0)
    densities = _op.densities(levels, origin, pts, area, opts["samples_per_node"], vertices)
    return Mesh(vertices, faces, normals=_op.vertex_normals(vertices, faces)), densities
