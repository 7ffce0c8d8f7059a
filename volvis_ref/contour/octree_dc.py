"""Dual contouring on an octree: few large cells where the surface is flat."""

from __future__ import annotations

import itertools

import numpy as np

from volvis_ref._validate import as_array, as_scalar, as_vector, describe, read_only
from volvis_ref.contour.dual_contouring import (
    _flag,
    _hermite_cells,
    _ndim,
    _prepare_3d,
    _prepare_gradient,
    _triangles,
)
from volvis_ref.contour.marching_squares import _levels

__all__ = ["octree_dual_contouring", "solve_qef", "MANIFOLD_PATTERN"]


def _manifold_table() -> np.ndarray:
    """(256,) bool: True for the corner sign patterns of a cube (bit ``4 di +
    2 dj + dk`` set for a positive corner) whose positive corners are
    connected along the cube's edges and whose negative corners are too."""
    table = np.zeros(256, dtype=np.bool_)
    for pattern in range(256):
        ok = True
        for sign in (0, 1):
            members = [c for c in range(8) if (pattern >> c) & 1 == sign]
            if not members:
                continue
            seen = {members[0]}
            todo = [members[0]]
            while todo:
                c = todo.pop()
                for bit in (1, 2, 4):
                    d = c ^ bit
                    if (pattern >> d) & 1 == sign and d not in seen:
                        seen.add(d)
                        todo.append(d)
            ok = ok and len(seen) == len(members)
        table[pattern] = ok
    return table


#: Sign patterns of a cell whose dual contour is one disc (see
#: :func:`octree_dual_contouring`, *Topology*): indexed by the 8-bit pattern,
#: bit ``4 di + 2 dj + dk`` set when corner ``(di, dj, dk)`` is positive.
MANIFOLD_PATTERN = read_only(_manifold_table(), in_place=True)

#: The 27 samples the topology test reads, ``t = 9 a + 3 b + c`` at offsets
#: ``(a, b, c)`` in ``{0, 1, 2}^3`` half node sizes, and for each the samples at
#: the corners of the smallest edge, face or node that holds it inside
#: (``_SUPPORT[t, :_SUPPORT_COUNT[t]]``; a corner is its own support).
_SAMPLES = np.array(list(itertools.product(range(3), repeat=3)), dtype=np.int64)
_SUPPORT = np.full((27, 8), -1, dtype=np.int64)
_SUPPORT_COUNT = np.zeros(27, dtype=np.int64)
for _t, _pos in enumerate(_SAMPLES):
    for _pick in itertools.product((0, 1), repeat=3):
        if all(s == 0 for t, s in zip(_pos, _pick) if t != 1):
            _q = [2 * s if t == 1 else t for t, s in zip(_pos, _pick)]
            _SUPPORT[_t, _SUPPORT_COUNT[_t]] = 9 * _q[0] + 3 * _q[1] + _q[2]
            _SUPPORT_COUNT[_t] += 1
del _t, _pos, _pick, _q


def solve_qef(ata, atb, btb, mass_point, *, svd_tol=0.1, lower=None, upper=None):
    """Minimiser and residual of a quadratic error function given by its sums.

    ``E(x) = sum_k (n_k . (x - p_k))^2 = x^T (A^T A) x - 2 x . A^T b + b^T b``
    with ``A`` the unit normals ``n_k`` (rows) and ``b_k = n_k . p_k``: the
    sums are all a QEF needs, and the QEF of a union of planes is the sum
    of the QEFs (this is how octree nodes merge their children's).

    Parameters
    ----------
    ata : (3, 3) array_like of float
        ``A^T A``, symmetric.
    atb : (3,) array_like of float
        ``A^T b``.
    btb : float
        ``b^T b``.
    mass_point : (3,) array_like of float
        Mean of the crossing points; the solution keeps its coordinates in
        the directions the planes do not constrain.
    svd_tol : float
        In ``(0, 1)``: singular values of ``A`` below ``svd_tol`` times the
        largest are dropped, as in :func:`~volvis_ref.contour.dual_contouring`.
    lower, upper : (3,) array_like of float, optional
        A box to clamp the point to, coordinate by coordinate (both or neither).

    Returns
    -------
    x : (3,) float64
        ``c + sum_l v_l v_l^T (A^T b - A^T A c) / lambda_l``, ``c`` the mass
        point, over the eigenpairs ``(lambda_l, v_l)`` of ``A^T A`` with
        ``lambda_l >= svd_tol**2 * lambda_max``; clamped to the box if given.
    error : float
        ``E(x)`` at the returned point (0 when rounding makes it negative).

    Examples
    --------
    Three planes through (1, 2, 3), one per axis:

    >>> import numpy as np
    >>> p = np.array([1.0, 2.0, 3.0])
    >>> x, e = solve_qef(np.eye(3), p, float(p @ p), np.zeros(3))
    >>> x.round(12).tolist(), round(e, 12)
    ([1.0, 2.0, 3.0], 0.0)
    """
    from volvis_ref.contour import _octree_kernels

    a = as_array(ata, name="ata", ndim=2, dtype=np.float64, finite=True)
    if a.shape != (3, 3):
        raise ValueError(f"ata must have shape (3, 3), got {describe(a)}")
    if not np.allclose(a, a.T, rtol=1e-12, atol=1e-12 * max(1.0, float(np.abs(a).max()))):
        raise ValueError("ata must be symmetric (it is A^T A)")
    b = as_vector(atb, 3, name="atb")
    c = as_vector(mass_point, 3, name="mass_point")
    btb = as_scalar(btb, name="btb", nonnegative=True)
    tol = _svd_tol(svd_tol)
    if (lower is None) != (upper is None):
        raise ValueError("pass both lower and upper (a box), or neither")
    if lower is None:
        lo = np.full(3, -np.inf)
        hi = np.full(3, np.inf)
    else:
        lo = as_vector(lower, 3, name="lower")
        hi = as_vector(upper, 3, name="upper")
        if np.any(hi < lo):
            raise ValueError(f"upper must be >= lower in every coordinate, got lower {lo} "
                             f"and upper {hi}")
    qef = np.array([[a[0, 0], a[0, 1], a[0, 2], a[1, 1], a[1, 2], a[2, 2], b[0], b[1], b[2],
                     btb]])
    vertex = np.empty((1, 3))
    error = np.empty(1)
    _octree_kernels._solve_nodes(qef, c[None].copy(), np.ones(1), np.zeros((1, 3)),
                                 lo[None].copy(), hi[None].copy(), tol, vertex, error)
    return vertex[0], float(error[0])


def _svd_tol(svd_tol) -> float:
    tol = as_scalar(svd_tol, name="svd_tol")
    if not 0.0 < tol < 1.0:
        raise ValueError(f"svd_tol must be in (0, 1), got {tol}")
    return tol


def octree_dual_contouring(volume, level, *, gradient=None, spacing=None, origin=None,
                           grid=None, mask=None, max_error=None, svd_tol=0.1,
                           return_leaves=False):
    """Isosurface of a 3D field by dual contouring on an adaptive octree.

    The sign-changing cells of the grid are the leaves of an octree (the
    grid padded to a power of two); bottom-up, the eight children of a node
    are merged into one leaf when one vertex fits all their Hermite planes
    well enough and merging cannot change the topology. Polygons come from
    the cell, face and edge procedures of Ju et al. [1]_: one quad (or
    triangle) per bipolar minimal edge of the octree, so the surface has no
    cracks between leaves of different sizes.

    Parameters
    ----------
    volume : (ni, nj, nk) array_like of float, or Field
        Samples at grid points (a Field brings its own spacing and origin),
        indexed ``[i, j, k]``, at least 2 along every axis; NaN marks missing
        samples, infinity is rejected.
    level : float or sequence of float
        Isovalue(s), finite; with a sequence, a list of results, one per level.
    gradient : (ni, nj, nk, 3) array_like of float, or callable, optional
        The Hermite normals, exactly as in
        :func:`~volvis_ref.contour.dual_contouring`: gradients at the grid
        points interpolated along the edges, or a function ``gradient(points)
        -> (m, 3)`` of the (m, 3) crossing points (physical coordinates);
        default central differences of ``volume`` in physical units.
    spacing, origin : float or (3,) array_like of float, optional
        Grid point ``[i, j, k]`` is at ``origin + [i, j, k] * spacing``;
        default: the Field's, or spacing 1 and origin 0.
    grid : volvis_ref.grids.UniformGrid, optional
        Where the samples sit, instead of ``spacing``/``origin``.
    mask : array_like of bool, the shape of ``volume``, optional
        True where samples may be used; a False sample is treated as NaN.
    max_error : float, optional
        Largest QEF residual ``E(x)`` of a merged node, in physical units
        squared (a sum over the node's planes of squared distances from its
        vertex), ``>= 0``. Default ``1e-2 * min(spacing)**2``. ``0`` merges
        only nodes whose planes the vertex fits exactly.
    svd_tol : float
        In ``(0, 1)``: the truncation of the QEF solve (see Notes of
        :func:`~volvis_ref.contour.dual_contouring`). Default 0.1.
    return_leaves : bool
        Also return the leaves, ``(mesh, leaves)``: an ``(n, 4)`` int64
        array, row ``v`` the lower corner ``(i, j, k)`` (grid indices) and
        the size (in cells) of the leaf that holds vertex ``v``.

    Returns
    -------
    volvis_ref.mesh.Mesh, or (Mesh, (n, 4) int64), or a list of them
        One vertex per leaf of the simplified octree (physical coordinates,
        float64): the leaves that are single cells first, in C order of the
        cells (the vertices of :func:`~volvis_ref.contour.dual_contouring`),
        then the merged leaves by size and C order. Triangles (int64) face
        the lower values, as in the uniform method.

    Notes
    -----
    *Leaves.* Every sign-changing cell (a sample is positive when ``>=
    level``) gets the vertex and the Hermite data of uniform dual contouring:
    crossings ``p_k`` on its bipolar edges with unit normals ``n_k``, and the
    QEF ``E(x) = sum_k (n_k . (x - p_k))^2`` kept as its sums ``A^T A``,
    ``A^T b``, ``b^T b`` (about the cell's centre, for accuracy), the sum of
    the crossings and their number. A crossing without a usable normal adds
    to the mass point only.

    *Collapse.* Level by level, a node whose children are all leaves (or
    hold no surface) becomes a leaf when

    1. it lies inside the grid and none of its samples is unusable (NaN or
       masked out);
    2. it is *topologically safe*, the test of [1]_ (Section 4.2) on the
       signs of its 27 samples at its corners, edge midpoints, face centres
       and centre: every child is manifold (below), the node's own corner
       pattern is manifold, and the sign at the midpoint of every edge, the
       centre of every face and the centre of the node equals the sign of
       at least one corner of that edge, face or node;
    3. the summed QEF of its children (their sums moved to the node's
       centre and added, so a crossing shared by several cells counts once
       for each), minimised by :func:`solve_qef` and clamped to the node's
       box, has ``E(x) <= max_error`` at the vertex placed.

    A cell or node is *manifold* when its positive corners are connected
    along its edges and so are its negative ones (:data:`MANIFOLD_PATTERN`):
    then its dual contour is one disc, with no ambiguous face. With the
    midpoint conditions each edge of a leaf changes sign at most once and
    each face carries at most one crossing curve, so merging keeps the
    topology of the finest contour; cells with two pieces of surface (which
    uniform dual contouring already glues at one vertex) stay single cells,
    and so do their ancestors.

    *Polygons.* ``cellProc`` of an internal node visits its 8 children, its
    12 inner faces and 6 inner edges; ``faceProc`` of two nodes across a face
    visits the 4 face pairs and 4 edges inside it as long as one of them has
    children; ``edgeProc`` of the 4 nodes around an edge splits it in two
    until all four are leaves. The edge of the smallest of them is then a
    *minimal edge*: when its end samples have different signs, its four
    leaves' vertices make a quad, oriented like the uniform method's. A
    larger leaf can fill two of the four places, and the quad is then a
    triangle. Every minimal edge is shared by the leaves around it, so
    neighbouring leaves of different sizes see the same edges and the mesh
    is closed where the uniform one is (away from the border of the grid
    and from unusable samples). The quads are split along their shorter
    diagonal.

    With ``max_error=0`` nothing is merged unless the vertex fits all the
    planes of the node exactly (flat, axis-aligned pieces can), and the mesh
    is the uniform method's with the same vertex numbering.

    References
    ----------
    .. [1] T. Ju, F. Losasso, S. Schaefer and J. Warren, "Dual contouring of
       Hermite data", ACM Transactions on Graphics 21(3), pp. 339-346, 2002.
       :DOI:`10.1145/566654.566586`

    See Also
    --------
    dual_contouring : the uniform method (one vertex per sign-changing cell).
    solve_qef : the vertex and residual of a QEF given by its sums.

    Examples
    --------
    A ball of radius 0.6: the octree needs fewer vertices than the grid.

    >>> import numpy as np
    >>> from volvis_ref.contour import dual_contouring
    >>> x = np.linspace(-1, 1, 33)
    >>> f = 0.6 - np.sqrt(sum(np.square(g) for g in np.meshgrid(x, x, x, indexing="ij")))
    >>> h = x[1] - x[0]
    >>> uniform = dual_contouring(f, 0.0, spacing=h, origin=-1)
    >>> octree = octree_dual_contouring(f, 0.0, spacing=h, origin=-1, max_error=0.1 * h * h)
    >>> uniform.n_faces, octree.n_faces, octree.is_watertight()
    (3516, 732, True)
    """
    if _ndim(volume) != 3:
        raise ValueError(f"volume must have 3 dimensions, got {describe(volume)}")
    values, sp, org, valid, use_valid = _prepare_3d(volume, spacing=spacing, origin=origin,
                                                    grid=grid, mask=mask,
                                                    func="octree_dual_contouring")
    levels, many = _levels(level)
    tol = _svd_tol(svd_tol)
    if max_error is None:
        limit = 1e-2 * float(sp.min()) ** 2
    else:
        limit = as_scalar(max_error, name="max_error", nonnegative=True)
    return_leaves = _flag(return_leaves, name="return_leaves")
    grad, mode, function = _prepare_gradient(gradient, values.shape)
    code = np.empty(values.shape, dtype=np.uint8)
    n_inf = np.empty(values.shape[0], dtype=np.int64)
    results = []
    for lev in levels:
        _, _, _, keys, cell_keys, vertices, points, gradients = _hermite_cells(
            values, lev, valid, use_valid, code, n_inf, org, sp, grad, mode, function, True,
            tol)
        results.append(_octree_mesh(code, org, sp, keys, points, gradients, cell_keys,
                                    vertices, limit, tol, return_leaves))
    return results if many else results[0]


def _leaf_qefs(keys, points, gradients, shape, cell_keys, origin, spacing):
    """Summed QEFs of the sign-changing cells (about their centres) from the
    bipolar edges, each of which belongs to the (up to) four cells around it.

    Returns ``(qef (n, 10), mass (n, 3), count (n,))`` in the layout of
    :func:`~volvis_ref.contour._octree_kernels._solve_nodes`.
    """
    from volvis_ref.contour import _octree_kernels

    n = cell_keys.shape[0]
    qef = np.empty((n, 10))
    mass = np.empty((n, 3))
    count = np.empty(n)
    _octree_kernels._leaf_qefs(keys, np.ascontiguousarray(points),
                               np.ascontiguousarray(gradients), np.array(shape, dtype=np.int64),
                               cell_keys, origin, spacing, qef, mass, count)
    return qef, mass, count


def _shift(qef, d):
    """QEF sums about ``r`` moved to ``r - d`` (so ``d = r - r_new``), row-wise."""
    a00, a01, a02, a11, a12, a22 = (qef[:, k] for k in range(6))
    ad = np.stack([a00 * d[:, 0] + a01 * d[:, 1] + a02 * d[:, 2],
                   a01 * d[:, 0] + a11 * d[:, 1] + a12 * d[:, 2],
                   a02 * d[:, 0] + a12 * d[:, 1] + a22 * d[:, 2]], axis=1)
    out = qef.copy()
    out[:, 6:9] += ad
    out[:, 9] += 2.0 * np.einsum("ij,ij->i", d, qef[:, 6:9]) + np.einsum("ij,ij->i", d, ad)
    return out


def _corner_patterns(code, lower, size):
    """(n,) uint8 sign patterns (bit ``4 di + 2 dj + dk``) of boxes of ``size`` cells."""
    pattern = np.zeros(lower.shape[0], dtype=np.int64)
    for c in range(8):
        off = np.array([c >> 2 & 1, c >> 1 & 1, c & 1]) * size
        p = lower + off
        pattern |= (code[p[:, 0], p[:, 1], p[:, 2]].astype(np.int64) & 1) << c
    return pattern


def _topology_safe(code, lower, size):
    """(n,) bool: the node test of condition 2 (without the children's, which
    the caller checks): no unusable sample among the 27, a manifold corner
    pattern, and every edge midpoint, face centre and the centre agreeing in
    sign with a corner of its edge, face or node."""
    from volvis_ref.contour import _octree_kernels

    out = np.empty(lower.shape[0], dtype=np.bool_)
    _octree_kernels._topology_safe(code, np.ascontiguousarray(lower, dtype=np.int64),
                                   np.int64(size), _SUPPORT, _SUPPORT_COUNT, MANIFOLD_PATTERN, out)
    return out


def _octree_mesh(code, origin, spacing, keys, points, gradients, cell_keys, cell_vertices,
                 max_error, svd_tol, return_leaves):
    """Build, simplify and contour the octree of one level's sign-changing cells."""
    from volvis_ref.contour import _dc_kernels, _octree_kernels
    from volvis_ref.mesh import Mesh

    shape = np.array(code.shape)
    cells = shape - 1
    depth = max(0, int(np.ceil(np.log2(cells.max()))))
    n0 = cell_keys.shape[0]
    if n0 == 0:
        mesh = Mesh._from_kernel(np.empty((0, 3)), np.empty((0, 3), dtype=np.int64))
        return (mesh, np.empty((0, 4), dtype=np.int64)) if return_leaves else mesh
    bad = bool(np.any(code == _dc_kernels.BAD))
    if bad:
        # cells with an unusable corner, then (per level) nodes holding one
        c = code == _dc_kernels.BAD
        tainted = (c[:-1, :-1, :-1] | c[1:, :-1, :-1] | c[:-1, 1:, :-1] | c[:-1, :-1, 1:]
                   | c[1:, 1:, :-1] | c[1:, :-1, 1:] | c[:-1, 1:, 1:] | c[1:, 1:, 1:])

    # level 0: the cells of the grid
    idx = np.stack(np.unravel_index(cell_keys, tuple(cells)), axis=1)
    qef, mass, count = _leaf_qefs(keys, points, gradients, tuple(shape), cell_keys, origin,
                                  spacing)
    levels = [dict(idx=idx, leaf=np.ones(n0, dtype=np.bool_),
                   ok=MANIFOLD_PATTERN[_corner_patterns(code, idx, 1)], vertex=cell_vertices,
                   parent=None)]
    for lev in range(depth):
        cur = levels[-1]
        size = 2 << lev
        pidx = cur["idx"] >> 1
        side = 1 << (depth - lev - 1)
        pkey = (pidx[:, 0] * side + pidx[:, 1]) * side + pidx[:, 2]
        ukey, first, parent = np.unique(pkey, return_index=True, return_inverse=True)
        parent = parent.reshape(-1)
        cur["parent"] = parent
        up = pidx[first]
        n_up = ukey.shape[0]
        blocked = np.bincount(parent, (~(cur["leaf"] & cur["ok"])).astype(np.float64),
                              minlength=n_up) > 0
        lower = up * size
        cand = ~blocked & np.all(lower + size <= cells, axis=1)
        if bad:
            even = [(0, n % 2) for n in tainted.shape]
            tainted = np.pad(tainted, even)
            tainted = tainted.reshape(tainted.shape[0] // 2, 2, tainted.shape[1] // 2, 2,
                                      tainted.shape[2] // 2, 2).any(axis=(1, 3, 5))
            cand &= ~tainted[up[:, 0], up[:, 1], up[:, 2]]
        sel = np.flatnonzero(cand)
        sel = sel[_topology_safe(code, lower[sel], size)] if sel.size else sel
        centre_child = origin + (cur["idx"] + 0.5) * (size // 2) * spacing
        centre = origin + (up + 0.5) * size * spacing
        moved = _shift(qef, centre_child - centre[parent])
        qef_up = np.stack([np.bincount(parent, moved[:, k], minlength=n_up)
                           for k in range(10)], axis=1)
        mass_up = np.stack([np.bincount(parent, mass[:, k], minlength=n_up)
                            for k in range(3)], axis=1)
        count_up = np.bincount(parent, count, minlength=n_up)
        vertex_up = np.zeros((n_up, 3))
        leaf_up = np.zeros(n_up, dtype=np.bool_)
        if sel.size:
            v = np.empty((sel.size, 3))
            err = np.empty(sel.size)
            lo = origin + lower[sel] * spacing
            _octree_kernels._solve_nodes(np.ascontiguousarray(qef_up[sel]),
                                         np.ascontiguousarray(mass_up[sel]),
                                         np.ascontiguousarray(count_up[sel]),
                                         np.ascontiguousarray(centre[sel]), lo,
                                         lo + size * spacing, svd_tol, v, err)
            keep = err <= max_error
            vertex_up[sel[keep]] = v[keep]
            leaf_up[sel[keep]] = True
        levels.append(dict(idx=up, leaf=leaf_up, ok=np.ones(n_up, dtype=np.bool_),
                           vertex=vertex_up, parent=None))
        qef, mass, count = qef_up, mass_up, count_up
    return _assemble(code, levels, depth, return_leaves)


def _assemble(code, levels, depth, return_leaves):
    """The tree arrays of the kept nodes, the quads and the mesh."""
    from volvis_ref.contour import _octree_kernels
    from volvis_ref.mesh import Mesh

    # top-down: a node is kept when its parent is kept and has children
    kept = [None] * (depth + 1)
    kept[depth] = np.ones(levels[depth]["idx"].shape[0], dtype=np.bool_)
    for lev in range(depth - 1, -1, -1):
        par = levels[lev]["parent"]
        up = levels[lev + 1]
        kept[lev] = kept[lev + 1][par] & ~up["leaf"][par]
    # global ids: leaves first (level 0 up, vertex numbering), then internal nodes
    gid = [None] * (depth + 1)
    total = 0
    for lev in range(depth + 1):
        g = np.full(kept[lev].shape[0], -1, dtype=np.int64)
        m = kept[lev] & levels[lev]["leaf"]
        g[m] = total + np.arange(int(m.sum()))
        total += int(m.sum())
        gid[lev] = g
    n_leaves = total
    for lev in range(depth + 1):
        m = kept[lev] & ~levels[lev]["leaf"]
        gid[lev][m] = total + np.arange(int(m.sum()))
        total += int(m.sum())
    base = np.empty((total, 3), dtype=np.int64)
    size = np.empty(total, dtype=np.int64)
    child = np.full((total, 8), -1, dtype=np.int64)
    vertex = np.full(total, -1, dtype=np.int64)
    vertices = np.empty((n_leaves, 3))
    for lev in range(depth + 1):
        nodes = levels[lev]
        m = kept[lev]
        g = gid[lev][m]
        base[g] = nodes["idx"][m] << lev
        size[g] = 1 << lev
        leaf = nodes["leaf"][m]
        vertex[g[leaf]] = g[leaf]
        vertices[g[leaf]] = nodes["vertex"][m][leaf]
        if lev < depth:
            slot = ((nodes["idx"][m] & 1) * np.array([4, 2, 1])).sum(axis=1)
            child[gid[lev + 1][nodes["parent"][m]], slot] = g
    root = int(gid[depth][0])
    quads = _octree_kernels._octree_quads(code, base, size, child, vertex, np.int64(root),
                                          np.int64(depth))
    faces = _faces(vertices, quads)
    mesh = Mesh._from_kernel(np.ascontiguousarray(vertices), faces)
    if return_leaves:
        leaves = np.concatenate([base[:n_leaves], size[:n_leaves, None]], axis=1)
        return mesh, leaves
    return mesh


def _faces(vertices, quads):
    """Triangles of the quads: two along the shorter diagonal for four distinct
    vertices, one for a quad with a repeated vertex (a larger leaf on two places)."""
    repeated = quads == np.roll(quads, -1, axis=1)
    full = ~repeated.any(axis=1)
    tris = _triangles(vertices, np.ascontiguousarray(quads[full]))
    part = quads[~full]
    if part.shape[0] == 0:
        return tris
    keep = ~repeated[~full]
    three = keep.sum(axis=1) == 3
    one = part[three][keep[three]].reshape(-1, 3)
    return np.ascontiguousarray(np.concatenate([tris, one], axis=0), dtype=np.int64)
