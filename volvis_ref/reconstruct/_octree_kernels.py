"""Kernels of the adaptive (octree) Poisson solver: levels stored as sparse bricks.

Layout
------
Level ``l`` is a regular node grid of shape ``n = (n0, n1, n2)`` and spacing
``h_l``; level ``l + 1`` halves the spacing over the same box (node ``g`` of
level ``l`` is node ``2 g`` of level ``l + 1``). A level is cut into *bricks*
of ``B x B x B`` nodes (``B = 8``): node ``g`` belongs to brick ``g // B`` at
local position ``g % B``. Only the *active* bricks of a level are stored:

- ``idx`` (int32, shape ``ceil(n / B)``): the brick's row in the level's
  arrays, or -1;
- ``coords`` (int32, (m, 3)): each active brick's brick coordinates;
- ``x`` (float32, (m, B, B, B)): the indicator at the nodes of the active
  bricks (nodes past the grid's last node are padding, kept at 0).

A node of an inactive brick is not an unknown of its level: its value is the
trilinear prolongation of the coarser level (the coarser level stores it: the
active bricks of a level are closed under "the coarse nodes my nodes and
their neighbours are interpolated from are active one level up", see
:func:`_parent_bricks`). The nodes on the box's faces are Dirichlet nodes
(``chi = 0``) at every level.

Sample positions are in grid units of the level, ``u = (p - origin) / h_l``.
"""

from __future__ import annotations

import numpy as np

from volvis_ref import _stencil
from volvis_ref._jit import kernel, parallel_kernel, prange
from volvis_ref.reconstruct._poisson_kernels import _MAX_TAPS, _taps, _trilinear_hats

B = 8
_SHIFT = 3
_MASK = 7


# --------------------------------------------------------------------- structure
@kernel
def _mark_bricks(u, radius, nb, mask):
    """``mask[brick] = True`` for every brick within ``radius[s]`` cells of a sample."""
    for s in range(u.shape[0]):
        r = radius[s]
        lo0 = max(int(np.floor((u[s, 0] - r) / B)), 0)
        hi0 = min(int(np.floor((u[s, 0] + r) / B)), nb[0] - 1)
        lo1 = max(int(np.floor((u[s, 1] - r) / B)), 0)
        hi1 = min(int(np.floor((u[s, 1] + r) / B)), nb[1] - 1)
        lo2 = max(int(np.floor((u[s, 2] - r) / B)), 0)
        hi2 = min(int(np.floor((u[s, 2] + r) / B)), nb[2] - 1)
        for a in range(lo0, hi0 + 1):
            for b in range(lo1, hi1 + 1):
                for c in range(lo2, hi2 + 1):
                    mask[a, b, c] = True


@kernel
def _get(idx, x, g0, g1, g2):
    """The stored value of node ``g`` of a level (NaN if its brick is not active)."""
    q = idx[g0 >> _SHIFT, g1 >> _SHIFT, g2 >> _SHIFT]
    if q < 0:
        return np.nan
    return x[q, g0 & _MASK, g1 & _MASK, g2 & _MASK]


@kernel
def _prolonged(idx_c, x_c, g0, g1, g2, n0, n1, n2):
    """The value at fine node ``g`` of the trilinear prolongation of the coarse level.

    0 outside the fine grid or on its faces (Dirichlet nodes). A coarse node
    that is needed but not stored gives NaN, so that a hole in the closure
    shows in the output instead of passing as a value.
    """
    if g0 <= 0 or g1 <= 0 or g2 <= 0 or g0 >= n0 - 1 or g1 >= n1 - 1 or g2 >= n2 - 1:
        return 0.0
    i0 = g0 >> 1
    j0 = g1 >> 1
    k0 = g2 >> 1
    i1 = i0 + (g0 & 1)
    j1 = j0 + (g1 & 1)
    k1 = k0 + (g2 & 1)
    return 0.125 * (_get(idx_c, x_c, i0, j0, k0) + _get(idx_c, x_c, i1, j0, k0)
                    + _get(idx_c, x_c, i0, j1, k0) + _get(idx_c, x_c, i1, j1, k0)
                    + _get(idx_c, x_c, i0, j0, k1) + _get(idx_c, x_c, i1, j0, k1)
                    + _get(idx_c, x_c, i0, j1, k1) + _get(idx_c, x_c, i1, j1, k1))


@parallel_kernel
def _prolong_bricks(coords, idx_c, x_c, n, out):
    """``out[q]`` = the prolongation of the coarse level at brick ``q``'s nodes."""
    for q in prange(coords.shape[0]):
        b0 = coords[q, 0] * B
        b1 = coords[q, 1] * B
        b2 = coords[q, 2] * B
        for a in range(B):
            for b in range(B):
                for c in range(B):
                    out[q, a, b, c] = _prolonged(idx_c, x_c, b0 + a, b1 + b, b2 + c,
                                                 n[0], n[1], n[2])


@kernel
def _ghost_faces(coords, nbr, idx_c, x_c, n, gslot, gvals):
    """The fixed values beyond each brick face that has no active neighbour.

    ``gslot[q, f]`` (set by the caller, -1 where the neighbour is active)
    indexes ``gvals``; face ``f = 2 * axis + side`` (side 0: the face at local
    0, the neighbour nodes at local -1; side 1: at local ``B``), and
    ``gvals[slot, a, b]`` is the neighbour node with the two other local
    coordinates ``(a, b)`` in axis order.
    """
    for q in range(coords.shape[0]):
        b0 = coords[q, 0] * B
        b1 = coords[q, 1] * B
        b2 = coords[q, 2] * B
        for f in range(6):
            slot = gslot[q, f]
            if slot < 0:
                continue
            axis = f >> 1
            off = -1 if (f & 1) == 0 else B
            for a in range(B):
                for b in range(B):
                    if axis == 0:
                        g0, g1, g2 = b0 + off, b1 + a, b2 + b
                    elif axis == 1:
                        g0, g1, g2 = b0 + a, b1 + off, b2 + b
                    else:
                        g0, g1, g2 = b0 + a, b1 + b, b2 + off
                    gvals[slot, a, b] = _prolonged(idx_c, x_c, g0, g1, g2, n[0], n[1], n[2])


# --------------------------------------------------------------------- right-hand side
@kernel
def _union_taps(x, width, n, wn, ws, tn, td):
    """Node taps ``tn`` and divergence taps ``td`` of one sample along one axis.

    ``tn[t]`` is the normalised quadratic B-spline of width ``width`` centred
    at ``x``, sampled at node ``first + t``; ``td[t] = S(first + t) - S(first
    + t - 1)`` with ``S(m)`` the same spline sampled at the staggered point
    ``m + 1/2`` (the backward difference that makes the divergence of a
    staggered field at a node). Returns ``(first, count)``.
    """
    fn, cn = _taps(x, width, n, wn)
    fs, cs = _taps(x - 0.5, width, n - 1, ws)
    first = min(fn, fs)
    last = max(fn + cn - 1, fs + cs)
    count = last - first + 1
    if count > _MAX_TAPS + 2:
        count = _MAX_TAPS + 2
    for t in range(count):
        g = first + t
        a = g - fn
        tn[t] = wn[a] if 0 <= a < cn else 0.0
        a = g - fs
        cur = ws[a] if 0 <= a < cs else 0.0
        a = g - 1 - fs
        prev = ws[a] if 0 <= a < cs else 0.0
        td[t] = cur - prev
    return first, count


@kernel
def _unknown_row(idx, n, g0, g1, g2):
    """The row of node ``g``'s brick when the node is an unknown of the level, else -1.

    An unknown is inside the grid, not on the box's faces, and in an active brick.
    """
    if 0 < g0 < n[0] - 1 and 0 < g1 < n[1] - 1 and 0 < g2 < n[2] - 1:
        return idx[g0 >> _SHIFT, g1 >> _SHIFT, g2 >> _SHIFT]
    return -1


@kernel
def _splat_rhs(u, coef, width, screen, idx, n, b, s):
    """Right-hand side and lumped screening of one level, added into its bricks.

    For sample ``q`` with ``coef[q] = area N / (h^3 h)``: ``b += sum_a coef_a
    D_a (x) N_b (x) N_c`` (the divergence of the staggered splat of the
    normal field) at the nodes of active bricks, and the screening
    ``screen[q] * hat(node - u_q)`` into ``s`` and half of it into ``b`` (the
    target value 1/2 of the screened equation). Dirichlet nodes and nodes of
    inactive bricks are left alone.
    """
    wn = np.empty(_MAX_TAPS)
    ws = np.empty(_MAX_TAPS)
    tn0 = np.empty(_MAX_TAPS + 2)
    td0 = np.empty(_MAX_TAPS + 2)
    tn1 = np.empty(_MAX_TAPS + 2)
    td1 = np.empty(_MAX_TAPS + 2)
    tn2 = np.empty(_MAX_TAPS + 2)
    td2 = np.empty(_MAX_TAPS + 2)
    gi = np.empty((8, 3), dtype=np.int64)
    hw = np.empty(8)
    n0, n1, n2 = n[0], n[1], n[2]
    for q in range(u.shape[0]):
        f0, c0 = _union_taps(u[q, 0], width[q], n0, wn, ws, tn0, td0)
        f1, c1 = _union_taps(u[q, 1], width[q], n1, wn, ws, tn1, td1)
        f2, c2 = _union_taps(u[q, 2], width[q], n2, wn, ws, tn2, td2)
        v0, v1, v2 = coef[q, 0], coef[q, 1], coef[q, 2]
        for a in range(c0):
            g0 = f0 + a
            if g0 <= 0 or g0 >= n0 - 1:
                continue
            for bb in range(c1):
                g1 = f1 + bb
                if g1 <= 0 or g1 >= n1 - 1:
                    continue
                p0 = v0 * td0[a] * tn1[bb]
                p1 = v1 * tn0[a] * td1[bb]
                p2 = v2 * tn0[a] * tn1[bb]
                if p0 == 0.0 and p1 == 0.0 and p2 == 0.0:
                    continue
                for c in range(c2):
                    g2 = f2 + c
                    if g2 <= 0 or g2 >= n2 - 1:
                        continue
                    w = p0 * tn2[c] + p1 * tn2[c] + p2 * td2[c]
                    if w == 0.0:
                        continue
                    k = idx[g0 >> _SHIFT, g1 >> _SHIFT, g2 >> _SHIFT]
                    if k >= 0:
                        b[k, g0 & _MASK, g1 & _MASK, g2 & _MASK] += w
        # lumped screening on the trilinear hats of the sample's cell
        _trilinear_hats(u, q, n, gi, hw)
        for m in range(8):
            g0, g1, g2 = gi[m, 0], gi[m, 1], gi[m, 2]
            k = _unknown_row(idx, n, g0, g1, g2)
            if k >= 0:
                v = screen[q] * hw[m]
                s[k, g0 & _MASK, g1 & _MASK, g2 & _MASK] += v
                b[k, g0 & _MASK, g1 & _MASK, g2 & _MASK] += 0.5 * v


@kernel
def _splat_count(u, width, idx, n, out):
    """``out += sum_s B_s(node)`` (normalised B-spline taps) at the nodes of active bricks."""
    w0 = np.empty(_MAX_TAPS)
    w1 = np.empty(_MAX_TAPS)
    w2 = np.empty(_MAX_TAPS)
    for q in range(u.shape[0]):
        f0, c0 = _taps(u[q, 0], width[q], n[0], w0)
        f1, c1 = _taps(u[q, 1], width[q], n[1], w1)
        f2, c2 = _taps(u[q, 2], width[q], n[2], w2)
        for a in range(c0):
            if w0[a] == 0.0:
                continue
            g0 = f0 + a
            for bb in range(c1):
                wab = w0[a] * w1[bb]
                if wab == 0.0:
                    continue
                g1 = f1 + bb
                for c in range(c2):
                    if w2[c] == 0.0:
                        continue
                    g2 = f2 + c
                    k = idx[g0 >> _SHIFT, g1 >> _SHIFT, g2 >> _SHIFT]
                    if k >= 0:
                        out[k, g0 & _MASK, g1 & _MASK, g2 & _MASK] += wab * w2[c]


# --------------------------------------------------------------------- relaxation
@kernel
def _side(x, nbr, gslot, gvals, q, f, a, b):
    """The value beyond face ``f`` of brick ``q`` at the in-face position ``(a, b)``."""
    m = nbr[q, f]
    if m >= 0:
        axis = f >> 1
        loc = B - 1 if (f & 1) == 0 else 0
        if axis == 0:
            return x[m, loc, a, b]
        if axis == 1:
            return x[m, a, loc, b]
        return x[m, a, b, loc]
    return gvals[gslot[q, f], a, b]


@kernel
def _gather(x, nbr, gslot, gvals, q, buf):
    """Brick ``q`` with a one-node halo into ``buf`` ((B + 2)^3; edges and corners unused)."""
    for a in range(B):
        for b in range(B):
            for c in range(B):
                buf[a + 1, b + 1, c + 1] = x[q, a, b, c]
    for f in range(6):
        m = nbr[q, f]
        side = f & 1
        axis = f >> 1
        loc = 0 if side else B - 1
        dst = B + 1 if side else 0
        if m >= 0:
            for a in range(B):
                for b in range(B):
                    if axis == 0:
                        buf[dst, a + 1, b + 1] = x[m, loc, a, b]
                    elif axis == 1:
                        buf[a + 1, dst, b + 1] = x[m, a, loc, b]
                    else:
                        buf[a + 1, b + 1, dst] = x[m, a, b, loc]
        else:
            g = gslot[q, f]
            for a in range(B):
                for b in range(B):
                    if axis == 0:
                        buf[dst, a + 1, b + 1] = gvals[g, a, b]
                    elif axis == 1:
                        buf[a + 1, dst, b + 1] = gvals[g, a, b]
                    else:
                        buf[a + 1, b + 1, dst] = gvals[g, a, b]


@kernel
def _relax_brick(x, rhs, s, h2, coords, nbr, gslot, gvals, n, colour, q, buf):
    """One Gauss-Seidel update of the nodes of one colour of brick ``q``.

    The other colour is not written during this half sweep, so the brick and
    its halo are gathered into ``buf`` once and the update runs there
    without tests; Dirichlet nodes on the box's faces are skipped.
    """
    _gather(x, nbr, gslot, gvals, q, buf)
    b0 = coords[q, 0] * B
    b1 = coords[q, 1] * B
    b2 = coords[q, 2] * B
    inner = (b0 >= 1 and b1 >= 1 and b2 >= 1 and b0 + B <= n[0] - 2 and b1 + B <= n[1] - 2
             and b2 + B <= n[2] - 2)
    for a in range(B):
        g0 = b0 + a
        if not inner and (g0 <= 0 or g0 >= n[0] - 1):
            continue
        for b in range(B):
            g1 = b1 + b
            if not inner and (g1 <= 0 or g1 >= n[1] - 1):
                continue
            for c in range((g0 + g1 + b2 + colour) & 1, B, 2):
                if not inner and (b2 + c <= 0 or b2 + c >= n[2] - 1):
                    continue
                v = ((buf[a, b + 1, c + 1] + buf[a + 2, b + 1, c + 1]
                      + buf[a + 1, b, c + 1] + buf[a + 1, b + 2, c + 1]
                      + buf[a + 1, b + 1, c] + buf[a + 1, b + 1, c + 2]
                      + h2 * rhs[q, a, b, c]) / (6.0 + h2 * s[q, a, b, c]))
                x[q, a, b, c] = v


@kernel
def _screen_defect(u, screen, idx, n, x, out):
    """``out += (S_lumped - S_exact) x`` at the nodes of active bricks.

    ``S_exact = sum_s screen_s hat_s hat_s^T`` (``hat_s``: the trilinear
    weights of sample ``s`` on its cell's 8 nodes) and ``S_lumped`` its row
    sums on the diagonal, so the contribution of sample ``s`` at node ``j``
    is ``screen_s hat_s[j] (x_j - x(u_s))``. Adding this to the right-hand
    side of the lumped system makes its fixed point the exactly screened
    solution.
    """
    gi = np.empty((8, 3), dtype=np.int64)
    w = np.empty(8)
    for q in range(u.shape[0]):
        _trilinear_hats(u, q, n, gi, w)
        val = 0.0
        for m in range(8):
            v = _get(idx, x, gi[m, 0], gi[m, 1], gi[m, 2])
            if v == v:
                val += w[m] * v
        for m in range(8):
            g0, g1, g2 = gi[m, 0], gi[m, 1], gi[m, 2]
            k = _unknown_row(idx, n, g0, g1, g2)
            if k >= 0:
                xv = x[k, g0 & _MASK, g1 & _MASK, g2 & _MASK]
                out[k, g0 & _MASK, g1 & _MASK, g2 & _MASK] += screen[q] * w[m] * (xv - val)


@parallel_kernel
def _rbgs_bricks(x, rhs, s, h2, coords, nbr, gslot, gvals, n, sweeps):
    """Red-black Gauss-Seidel sweeps on ``(-Lap_h + diag(s)) x = rhs`` over the active bricks.

    Each half sweep updates the nodes of one colour (``(g0 + g1 + g2) % 2``)
    of all bricks in parallel; a node's neighbours have the other colour, so
    the result does not depend on the number of threads.
    """
    for _ in range(sweeps):
        for colour in range(2):
            for q in prange(coords.shape[0]):
                buf = np.empty((B + 2, B + 2, B + 2), dtype=x.dtype)
                _relax_brick(x, rhs, s, h2, coords, nbr, gslot, gvals, n, colour, q, buf)


@parallel_kernel
def _residual_norm(x, rhs, s, h2, coords, nbr, gslot, gvals, n):
    """``(|rhs - A x|^2, |rhs|^2)`` over the unknowns of the active bricks."""
    m = coords.shape[0]
    rr = np.zeros(m)
    bb = np.zeros(m)
    for q in prange(m):
        b0 = coords[q, 0] * B
        b1 = coords[q, 1] * B
        b2 = coords[q, 2] * B
        acc = 0.0
        accb = 0.0
        for a in range(B):
            g0 = b0 + a
            if g0 <= 0 or g0 >= n[0] - 1:
                continue
            for b in range(B):
                g1 = b1 + b
                if g1 <= 0 or g1 >= n[1] - 1:
                    continue
                for c in range(B):
                    g2 = b2 + c
                    if g2 <= 0 or g2 >= n[2] - 1:
                        continue
                    xm0 = x[q, a - 1, b, c] if a > 0 else _side(x, nbr, gslot, gvals, q, 0, b, c)
                    xp0 = (x[q, a + 1, b, c] if a < B - 1
                           else _side(x, nbr, gslot, gvals, q, 1, b, c))
                    xm1 = x[q, a, b - 1, c] if b > 0 else _side(x, nbr, gslot, gvals, q, 2, a, c)
                    xp1 = (x[q, a, b + 1, c] if b < B - 1
                           else _side(x, nbr, gslot, gvals, q, 3, a, c))
                    xm2 = x[q, a, b, c - 1] if c > 0 else _side(x, nbr, gslot, gvals, q, 4, a, b)
                    xp2 = (x[q, a, b, c + 1] if c < B - 1
                           else _side(x, nbr, gslot, gvals, q, 5, a, b))
                    ax = ((6.0 + h2 * s[q, a, b, c]) * x[q, a, b, c]
                          - (xm0 + xp0 + xm1 + xp1 + xm2 + xp2)) / h2
                    r = rhs[q, a, b, c] - ax
                    acc += r * r
                    accb += rhs[q, a, b, c] * rhs[q, a, b, c]
        rr[q] = acc
        bb[q] = accb
    return rr.sum(), bb.sum()


# --------------------------------------------------------------------- evaluation
@parallel_kernel
def _interp_bricks(idx, x, u):
    """Trilinear interpolation of a level at ``u`` (grid units; NaN where not stored).

    Blended as :func:`volvis_ref._stencil.trilinear`, from the values of
    the cell's 8 nodes (NaN for a node of an inactive brick, which makes the
    result NaN).
    """
    m = u.shape[0]
    out = np.empty(m)
    for s in prange(m):
        i = int(np.floor(u[s, 0]))
        j = int(np.floor(u[s, 1]))
        k = int(np.floor(u[s, 2]))
        t0 = u[s, 0] - i
        t1 = u[s, 1] - j
        t2 = u[s, 2] - k
        c00 = _stencil.lerp(_get(idx, x, i, j, k), _get(idx, x, i, j, k + 1), t2)
        c01 = _stencil.lerp(_get(idx, x, i, j + 1, k), _get(idx, x, i, j + 1, k + 1), t2)
        c10 = _stencil.lerp(_get(idx, x, i + 1, j, k), _get(idx, x, i + 1, j, k + 1), t2)
        c11 = _stencil.lerp(_get(idx, x, i + 1, j + 1, k), _get(idx, x, i + 1, j + 1, k + 1), t2)
        out[s] = _stencil.lerp(_stencil.lerp(c00, c01, t1), _stencil.lerp(c10, c11, t1), t0)
    return out


@parallel_kernel
def _blocks(coords, parent, idx, x, n, coarse_blocks, out):
    """The indicator at the ``(B + 1)^3`` nodes of each candidate brick of a level.

    A node stored at this level (its brick active) is read; any other node is
    the prolongation of the coarser level, read from ``coarse_blocks[parent[q]]``,
    the block of the coarser brick that contains brick ``q`` (its nodes ``(g
    - 2 B coarse_origin) / 2`` lie in that block). Nodes past the grid get
    NaN (no cube there is contoured).
    """
    for q in prange(coords.shape[0]):
        b0 = coords[q, 0] * B
        b1 = coords[q, 1] * B
        b2 = coords[q, 2] * B
        p = parent[q]
        o0 = (coords[q, 0] & 1) * (B // 2)
        o1 = (coords[q, 1] & 1) * (B // 2)
        o2 = (coords[q, 2] & 1) * (B // 2)
        for a in range(B + 1):
            g0 = b0 + a
            for b in range(B + 1):
                g1 = b1 + b
                for c in range(B + 1):
                    g2 = b2 + c
                    if g0 >= n[0] or g1 >= n[1] or g2 >= n[2]:
                        out[q, a, b, c] = np.nan
                        continue
                    k = idx[g0 >> _SHIFT, g1 >> _SHIFT, g2 >> _SHIFT]
                    if k >= 0:
                        out[q, a, b, c] = x[k, g0 & _MASK, g1 & _MASK, g2 & _MASK]
                        continue
                    if p < 0:
                        out[q, a, b, c] = np.nan
                        continue
                    i0 = o0 + (a >> 1)
                    j0 = o1 + (b >> 1)
                    k0 = o2 + (c >> 1)
                    i1 = i0 + (a & 1)
                    j1 = j0 + (b & 1)
                    k1 = k0 + (c & 1)
                    cb = coarse_blocks
                    out[q, a, b, c] = 0.125 * (
                        cb[p, i0, j0, k0] + cb[p, i1, j0, k0] + cb[p, i0, j1, k0]
                        + cb[p, i1, j1, k0] + cb[p, i0, j0, k1] + cb[p, i1, j0, k1]
                        + cb[p, i0, j1, k1] + cb[p, i1, j1, k1])
