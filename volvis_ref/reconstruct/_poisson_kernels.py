"""Kernels of the grid Poisson reconstruction: splatting and a multigrid solver.

Grid conventions
----------------
The unknown ``chi`` lives on the nodes of a uniform grid of shape
``(n0, n1, n2)`` with spacing ``h`` (the same along every axis); node
``(i, j, k)`` is at ``origin + (i, j, k) * h``. Boundary nodes are Dirichlet
nodes (``chi = 0``) and are never written by the solver. Sample positions are
passed in *grid units*, ``u = (p - origin) / h``.

The vector field is staggered (a MAC grid): component ``a`` is stored at the
midpoints of the grid edges along axis ``a``, ``V_a[i, j, k]`` at
``u = (i, j, k) + e_a / 2``, so its shape is one less along ``a``. Then the
divergence at a node (backward differences of the edge values) composed with
the gradient at the edges (forward differences of the node values) is exactly
the 7-point Laplacian.

The operator is ``A = -Laplacian_h + diag(s)`` (``s >= 0``, the lumped
screening term), symmetric positive definite with the Dirichlet boundary.
"""

from __future__ import annotations

import numpy as np

from volvis_ref import _stencil
from volvis_ref._jit import kernel, parallel_kernel, prange

_MAX_TAPS = 64


@kernel
def _bspline2(t):
    """The quadratic B-spline of unit width: support ``|t| < 1.5``, integral 1."""
    a = abs(t)
    if a < 0.5:
        return 0.75 - a * a
    if a < 1.5:
        return 0.5 * (1.5 - a) * (1.5 - a)
    return 0.0


@kernel
def _taps(x, width, n, w):
    """Nodes and weights of ``B((node - x) / width)`` along one axis.

    Writes the normalised weights (summing to 1 over all nodes, inside the
    grid or not) into ``w`` and returns the first node index and the number of
    taps; taps outside ``[0, n)`` get weight 0.
    """
    first = int(np.ceil(x - 1.5 * width))
    count = int(np.floor(x + 1.5 * width)) - first + 1
    if count > _MAX_TAPS:
        count = _MAX_TAPS
    total = 0.0
    for a in range(count):
        v = _bspline2((first + a - x) / width)
        w[a] = v
        total += v
    for a in range(count):
        node = first + a
        if total > 0.0 and node >= 0 and node < n:
            w[a] = w[a] / total
        else:
            w[a] = 0.0
    return first, count


@kernel
def _splat_staggered(u, values, width, axis, shape_out):
    """Splat ``values`` at ``u`` onto the edge midpoints along ``axis``.

    Parameters
    ----------
    u : (n, 3) float64
        Sample positions in grid units.
    values : (n,) float64
        What each sample deposits (its normal's component times its weight,
        divided by the cell volume).
    width : (n,) float64
        Kernel width of each sample in cells (>= 1, at most 21).
    axis : int
        The staggered axis (the grid is shifted by +1/2 along it); -1 for the
        node grid itself.
    shape_out : (3,) int64
        Shape of the staggered grid.

    Returns
    -------
    (shape_out) float64
        ``sum_s values[s] * B0 B1 B2``, the tensor product of quadratic
        B-splines of width ``width[s]`` centred at ``u_s``, sampled at the grid
        and normalised to sum to 1 per axis; weights outside are dropped.
    """
    out = np.zeros((shape_out[0], shape_out[1], shape_out[2]))
    w0 = np.empty(_MAX_TAPS)
    w1 = np.empty(_MAX_TAPS)
    w2 = np.empty(_MAX_TAPS)
    for s in range(u.shape[0]):
        x0 = u[s, 0] - (0.5 if axis == 0 else 0.0)
        x1 = u[s, 1] - (0.5 if axis == 1 else 0.0)
        x2 = u[s, 2] - (0.5 if axis == 2 else 0.0)
        f0, c0 = _taps(x0, width[s], shape_out[0], w0)
        f1, c1 = _taps(x1, width[s], shape_out[1], w1)
        f2, c2 = _taps(x2, width[s], shape_out[2], w2)
        v = values[s]
        for a in range(c0):
            if w0[a] == 0.0:
                continue
            for b in range(c1):
                wab = w0[a] * w1[b] * v
                if wab == 0.0:
                    continue
                for c in range(c2):
                    if w2[c] != 0.0:
                        out[f0 + a, f1 + b, f2 + c] += wab * w2[c]
    return out


@kernel
def _zero_faces(a):
    """Set the nodes on the six faces of the 3D array ``a`` (the Dirichlet boundary) to 0."""
    n0, n1, n2 = a.shape
    for i in range(n0):
        for j in range(n1):
            a[i, j, 0] = 0.0
            a[i, j, n2 - 1] = 0.0
        for k in range(n2):
            a[i, 0, k] = 0.0
            a[i, n1 - 1, k] = 0.0
    for j in range(n1):
        for k in range(n2):
            a[0, j, k] = 0.0
            a[n0 - 1, j, k] = 0.0


@parallel_kernel
def _divergence(v0, v1, v2, h, out):
    """``out[node] = sum_a (V_a[node] - V_a[node - e_a]) / h`` at interior nodes.

    Boundary nodes of ``out`` are set to 0.
    """
    n0, n1, n2 = out.shape
    inv = 1.0 / h
    _zero_faces(out)
    for i in prange(1, n0 - 1):
        for j in range(1, n1 - 1):
            for k in range(1, n2 - 1):
                out[i, j, k] = inv * ((v0[i, j, k] - v0[i - 1, j, k])
                                      + (v1[i, j, k] - v1[i, j - 1, k])
                                      + (v2[i, j, k] - v2[i, j, k - 1]))


@kernel
def _trilinear_hats(u, q, n, gi, w):
    """The 8 nodes of sample ``q``'s cell (clamped into the grid) and their trilinear weights.

    ``n`` is the shape of the node grid. Writes node ``m``'s coordinates into
    ``gi[m]`` and its weight, the hat function of the node at ``u[q]``, into
    ``w[m]``: the weights that splat a value at ``u[q]`` onto the grid (the
    transpose of trilinear interpolation).
    """
    i = min(max(int(np.floor(u[q, 0])), 0), n[0] - 2)
    j = min(max(int(np.floor(u[q, 1])), 0), n[1] - 2)
    k = min(max(int(np.floor(u[q, 2])), 0), n[2] - 2)
    t0 = u[q, 0] - i
    t1 = u[q, 1] - j
    t2 = u[q, 2] - k
    m = 0
    for a in range(2):
        wa = t0 if a else 1.0 - t0
        for b in range(2):
            wb = t1 if b else 1.0 - t1
            for c in range(2):
                gi[m, 0] = i + a
                gi[m, 1] = j + b
                gi[m, 2] = k + c
                w[m] = wa * wb * (t2 if c else 1.0 - t2)
                m += 1


@kernel
def _splat_trilinear_add(u, values, out):
    """``out += sum_s values[s] * hat(u_s - node)``, in place (trilinear hats)."""
    gi = np.empty((8, 3), dtype=np.int64)
    w = np.empty(8)
    for s in range(u.shape[0]):
        _trilinear_hats(u, s, out.shape, gi, w)
        v = values[s]
        for m in range(8):
            out[gi[m, 0], gi[m, 1], gi[m, 2]] += v * w[m]


@parallel_kernel
def _laplacian(x, h2, out):
    """``out = -Lap_h x = (6 x - sum of the 6 neighbours) / h2`` inside, 0 on the boundary."""
    n0, n1, n2 = x.shape
    inv = 1.0 / h2
    _zero_faces(out)
    for i in prange(1, n0 - 1):
        for j in range(1, n1 - 1):
            for k in range(1, n2 - 1):
                nb = (x[i - 1, j, k] + x[i + 1, j, k] + x[i, j - 1, k]
                      + x[i, j + 1, k] + x[i, j, k - 1] + x[i, j, k + 1])
                out[i, j, k] = (6.0 * x[i, j, k] - nb) * inv


@parallel_kernel
def _axpy_pair(x, r, p, ap, alpha):
    """``x += alpha p`` and ``r -= alpha ap`` in place; returns ``r . r``."""
    n0 = x.shape[0]
    part = np.zeros(n0)
    for i in prange(n0):
        acc = 0.0
        for j in range(x.shape[1]):
            for k in range(x.shape[2]):
                x[i, j, k] += alpha * p[i, j, k]
                r[i, j, k] -= alpha * ap[i, j, k]
                acc += r[i, j, k] * r[i, j, k]
        part[i] = acc
    return part.sum()


@parallel_kernel
def _xpby(z, beta, p):
    """``p = z + beta p`` in place."""
    for i in prange(p.shape[0]):
        for j in range(p.shape[1]):
            for k in range(p.shape[2]):
                p[i, j, k] = z[i, j, k] + beta * p[i, j, k]


@parallel_kernel
def _interp_trilinear(grid, u):
    """Trilinear interpolation of a node grid at ``u`` (grid units, clamped)."""
    n0, n1, n2 = grid.shape
    m = u.shape[0]
    out = np.empty(m)
    for s in prange(m):
        i = min(max(int(np.floor(u[s, 0])), 0), n0 - 2)
        j = min(max(int(np.floor(u[s, 1])), 0), n1 - 2)
        k = min(max(int(np.floor(u[s, 2])), 0), n2 - 2)
        t0 = min(max(u[s, 0] - i, 0.0), 1.0)
        t1 = min(max(u[s, 1] - j, 0.0), 1.0)
        t2 = min(max(u[s, 2] - k, 0.0), 1.0)
        out[s] = _stencil.trilinear(grid, i, j, k, t0, t1, t2)
    return out


@kernel
def _rbgs_slab(x, b, dinv, h2, colour, i):
    """Gauss-Seidel update of the nodes of one colour in the slab ``x[i]``."""
    n1, n2 = x.shape[1], x.shape[2]
    for j in range(1, n1 - 1):
        k0 = 1 + ((i + j + 1 + colour) & 1)
        for k in range(k0, n2 - 1, 2):
            nb = (x[i - 1, j, k] + x[i + 1, j, k] + x[i, j - 1, k]
                  + x[i, j + 1, k] + x[i, j, k - 1] + x[i, j, k + 1])
            x[i, j, k] = (nb + h2 * b[i, j, k]) * dinv[i, j, k]


@parallel_kernel
def _rbgs(x, b, dinv, h2, sweeps, reverse, threads):
    """Red-black Gauss-Seidel sweeps on ``(-Lap_h + diag(s)) x = b``, in place.

    ``dinv = 1 / (6 + h2 * s)``. Each sweep updates the nodes with
    ``i + j + k`` even, then the odd ones (the other way round when
    ``reverse``, so that a forward pre-smoothing and a reverse post-smoothing
    make a symmetric V-cycle): ``x = (sum of the 6 neighbours + h2 * b) *
    dinv``. Interior nodes only; nodes of one colour depend only on the other
    colour, so each half sweep is parallel and its result independent of the
    thread count.

    With ``threads`` False (and in the other kernels of the multigrid) the
    slabs run one after the other in the calling thread: on small grids
    starting the threads for every half sweep costs more than the sweep.
    """
    n0 = x.shape[0]
    for _ in range(sweeps):
        for half in range(2):
            colour = 1 - half if reverse else half
            if threads:
                for i in prange(1, n0 - 1):
                    _rbgs_slab(x, b, dinv, h2, colour, i)
            else:
                for i in range(1, n0 - 1):
                    _rbgs_slab(x, b, dinv, h2, colour, i)


@kernel
def _residual_slab(x, b, s, h2, r, i):
    """:func:`_residual` at the interior nodes of the slab ``r[i]``."""
    n1, n2 = x.shape[1], x.shape[2]
    inv = 1.0 / h2
    for j in range(1, n1 - 1):
        for k in range(1, n2 - 1):
            nb = (x[i - 1, j, k] + x[i + 1, j, k] + x[i, j - 1, k]
                  + x[i, j + 1, k] + x[i, j, k - 1] + x[i, j, k + 1])
            r[i, j, k] = (b[i, j, k] - (6.0 * x[i, j, k] - nb) * inv
                          - s[i, j, k] * x[i, j, k])


@parallel_kernel
def _residual(x, b, s, h2, r, threads):
    """``r = b - (-Lap_h + diag(s)) x`` at interior nodes, 0 on the boundary."""
    _zero_faces(r)
    if threads:
        for i in prange(1, x.shape[0] - 1):
            _residual_slab(x, b, s, h2, r, i)
    else:
        for i in range(1, x.shape[0] - 1):
            _residual_slab(x, b, s, h2, r, i)


@kernel
def _restrict_slab(fine, coarse, ci):
    m0, m1, m2 = coarse.shape
    for cj in range(m1):
        for ck in range(m2):
            if ci == 0 or cj == 0 or ck == 0 or ci == m0 - 1 or cj == m1 - 1 or ck == m2 - 1:
                coarse[ci, cj, ck] = 0.0
                continue
            acc = 0.0
            for a in range(-1, 2):
                wa = 2.0 if a == 0 else 1.0
                for b in range(-1, 2):
                    wb = 2.0 if b == 0 else 1.0
                    for c in range(-1, 2):
                        wc = 2.0 if c == 0 else 1.0
                        acc += wa * wb * wc * fine[2 * ci + a, 2 * cj + b, 2 * ck + c]
            coarse[ci, cj, ck] = acc / 64.0


@parallel_kernel
def _restrict(fine, coarse, threads):
    """Full weighting: ``coarse[I] = sum (1/64) [1 2 1]^3 fine[2I + offsets]``.

    ``fine`` has shape ``2 * (coarse.shape - 1) + 1``; coarse boundary nodes
    are set to 0.
    """
    if threads:
        for ci in prange(coarse.shape[0]):
            _restrict_slab(fine, coarse, ci)
    else:
        for ci in range(coarse.shape[0]):
            _restrict_slab(fine, coarse, ci)


@kernel
def _prolong_slab(coarse, fine, i):
    n1, n2 = fine.shape[1], fine.shape[2]
    i0 = i // 2
    i1 = i0 + (i & 1)
    for j in range(1, n1 - 1):
        j0 = j // 2
        j1 = j0 + (j & 1)
        for k in range(1, n2 - 1):
            k0 = k // 2
            k1 = k0 + (k & 1)
            fine[i, j, k] += 0.125 * (
                coarse[i0, j0, k0] + coarse[i1, j0, k0] + coarse[i0, j1, k0]
                + coarse[i1, j1, k0] + coarse[i0, j0, k1] + coarse[i1, j0, k1]
                + coarse[i0, j1, k1] + coarse[i1, j1, k1])


@parallel_kernel
def _prolong_add(coarse, fine, threads):
    """``fine += P coarse`` (trilinear interpolation), interior fine nodes only."""
    if threads:
        for i in prange(1, fine.shape[0] - 1):
            _prolong_slab(coarse, fine, i)
    else:
        for i in range(1, fine.shape[0] - 1):
            _prolong_slab(coarse, fine, i)


@parallel_kernel
def _dot(a, b):
    """``sum(a * b)`` over all elements of two 3D arrays of the same shape."""
    n0 = a.shape[0]
    part = np.zeros(n0)
    for i in prange(n0):
        acc = 0.0
        for j in range(a.shape[1]):
            for k in range(a.shape[2]):
                acc += a[i, j, k] * b[i, j, k]
        part[i] = acc
    return part.sum()
