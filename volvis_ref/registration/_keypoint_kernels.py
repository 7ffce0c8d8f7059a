"""Numba kernels of the integral-volume feature detector (see :mod:`.keypoints`)."""

from __future__ import annotations

import math

import numpy as np

from volvis_ref._jit import kernel, parallel_kernel, prange

#: Entries of a point's neighbourhood moments at one radius, sums over the
#: neighbours ``q`` of the offset ``o = q - p`` and ``s = |o|^2``: the count
#: [0], the sum of ``o`` [1:4], the upper triangle of the sum of ``o o^T``
#: [4:10] (xx, xy, xz, yy, yz, zz), the sum of ``o s`` [10:13], of ``s`` [13]
#: and of ``s^2`` [14].
N_MOMENTS = 15


@parallel_kernel
def _ball_moments(points, radii2, sorted_points, order, start, origin, h, reach, dims):
    """Moments of the offsets to the points within each radius of every point.

    Parameters
    ----------
    points : (n, 3) float64
        The query points (every point of the cloud).
    radii2 : (k,) float64
        Squared radii, increasing.
    sorted_points, order, start : arrays of
        :func:`volvis_ref.registration._nn_kernels._build_grid` over the same
        points, cells of side ``h``.
    origin : (3,) float64
    h : float
    reach : int
        Cells scanned on each side of a point's own cell, ``reach * h``
        at least the largest radius; cells whose box is farther than it are
        skipped.
    dims : (3,) int64

    Returns
    -------
    (n, k, N_MOMENTS) float64
        For point ``p`` and radius ``r_k``, over the points ``q`` with
        ``|q - p|^2 <= r_k^2`` (``p`` itself included): the sums listed at
        :data:`N_MOMENTS`. Each neighbour is added once, to the shell
        ``r_{k-1} < |q - p| <= r_k`` it falls in; a prefix sum over the
        shells gives the balls.
    """
    n = points.shape[0]
    nk = radii2.shape[0]
    big2 = radii2[nk - 1]
    nx, ny, nz = dims[0], dims[1], dims[2]
    out = np.zeros((n, nk, N_MOMENTS))
    for i in prange(n):
        px, py, pz = points[i, 0], points[i, 1], points[i, 2]
        fx = (px - origin[0]) / h
        fy = (py - origin[1]) / h
        fz = (pz - origin[2]) / h
        cx = min(max(int(math.floor(fx)), 0), nx - 1)
        cy = min(max(int(math.floor(fy)), 0), ny - 1)
        cz = min(max(int(math.floor(fz)), 0), nz - 1)
        for ax in range(max(cx - reach, 0), min(cx + reach + 1, nx)):
            gx = max(ax - fx, fx - ax - 1.0, 0.0) * h
            for ay in range(max(cy - reach, 0), min(cy + reach + 1, ny)):
                gy = max(ay - fy, fy - ay - 1.0, 0.0) * h
                for az in range(max(cz - reach, 0), min(cz + reach + 1, nz)):
                    gz = max(az - fz, fz - az - 1.0, 0.0) * h
                    # 0.999: the gap is a lower bound, kept one despite rounding
                    if 0.999 * (gx * gx + gy * gy + gz * gz) > big2:
                        continue
                    c = (ax * ny + ay) * nz + az
                    for s in range(start[c], start[c + 1]):
                        dx = sorted_points[s, 0] - px
                        dy = sorted_points[s, 1] - py
                        dz = sorted_points[s, 2] - pz
                        d2 = dx * dx + dy * dy + dz * dz
                        if d2 > big2:
                            continue
                        k = 0
                        while d2 > radii2[k]:
                            k += 1
                        m = out[i, k]
                        m[0] += 1.0
                        m[1] += dx
                        m[2] += dy
                        m[3] += dz
                        m[4] += dx * dx
                        m[5] += dx * dy
                        m[6] += dx * dz
                        m[7] += dy * dy
                        m[8] += dy * dz
                        m[9] += dz * dz
                        m[10] += dx * d2
                        m[11] += dy * d2
                        m[12] += dz * d2
                        m[13] += d2
                        m[14] += d2 * d2
        for k in range(1, nk):
            for e in range(N_MOMENTS):
                out[i, k, e] += out[i, k - 1, e]
    return out


@kernel
def _suppress(points, candidates, min_distance2, max_features):
    """Greedy non-maximum suppression.

    Parameters
    ----------
    points : (n, 3) float64
    candidates : (c,) int64
        Point indices, best first.
    min_distance2 : float
        Squared distance below which a candidate is suppressed by a kept one.
    max_features : int
        Stop after this many kept candidates.

    Returns
    -------
    (f,) int64
        The kept candidates, in the order given: each is farther than
        ``sqrt(min_distance2)`` from every kept candidate before it.
    """
    kept = np.empty(candidates.shape[0], dtype=np.int64)
    nk = 0
    for a in range(candidates.shape[0]):
        if nk >= max_features:
            break
        i = candidates[a]
        ok = True
        for b in range(nk):
            j = kept[b]
            dx = points[i, 0] - points[j, 0]
            dy = points[i, 1] - points[j, 1]
            dz = points[i, 2] - points[j, 2]
            if dx * dx + dy * dy + dz * dz < min_distance2:
                ok = False
                break
        if ok:
            kept[nk] = i
            nk += 1
    return kept[:nk].copy()
