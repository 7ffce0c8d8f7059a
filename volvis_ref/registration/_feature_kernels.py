"""Numba kernels of the FPFH descriptor (see :mod:`volvis_ref.registration.features`)."""

from __future__ import annotations

import math

import numpy as np

from volvis_ref._jit import kernel, parallel_kernel, prange

#: Bins per angular feature; the descriptor has 3 x N_BINS entries.
N_BINS = 11


@kernel
def _bin(x, lo, hi):
    b = int(math.floor(N_BINS * (x - lo) / (hi - lo)))
    if b < 0:
        return 0
    if b >= N_BINS:
        return N_BINS - 1
    return b


@kernel
def _pair_features(ps, ns, pt, nt, out):
    """The Darboux-frame angles (alpha, phi, theta) of a pair of oriented points.

    The source of the pair is the point whose normal makes the smaller angle
    with the line joining them. Writes ``out[0:3]`` and returns False when
    the pair has no frame (coincident points, or a normal along the line).
    """
    d0 = pt[0] - ps[0]
    d1 = pt[1] - ps[1]
    d2 = pt[2] - ps[2]
    dist = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    if dist == 0.0:
        return False
    d0 /= dist
    d1 /= dist
    d2 /= dist
    cs = ns[0] * d0 + ns[1] * d1 + ns[2] * d2
    ct = nt[0] * d0 + nt[1] * d1 + nt[2] * d2
    if abs(cs) >= abs(ct):
        u0, u1, u2 = ns[0], ns[1], ns[2]
        m0, m1, m2 = nt[0], nt[1], nt[2]
        phi = cs
    else:  # swap source and target: the line now points the other way
        u0, u1, u2 = nt[0], nt[1], nt[2]
        m0, m1, m2 = ns[0], ns[1], ns[2]
        d0, d1, d2 = -d0, -d1, -d2
        phi = -ct
    v0 = u1 * d2 - u2 * d1
    v1 = u2 * d0 - u0 * d2
    v2 = u0 * d1 - u1 * d0
    vn = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    if vn < 1e-12:
        return False
    v0 /= vn
    v1 /= vn
    v2 /= vn
    w0 = u1 * v2 - u2 * v1
    w1 = u2 * v0 - u0 * v2
    w2 = u0 * v1 - u1 * v0
    out[0] = v0 * m0 + v1 * m1 + v2 * m2
    out[1] = phi
    out[2] = math.atan2(w0 * m0 + w1 * m1 + w2 * m2, u0 * m0 + u1 * m1 + u2 * m2)
    return True


@parallel_kernel
def _spfh(points, normals, neighbors):
    """Simplified point feature histograms.

    Parameters
    ----------
    points, normals : (n, 3) float64
    neighbors : (n, K) int64
        Neighbour indices; entries ``>= n`` (unused slots) and the point
        itself are skipped.

    Returns
    -------
    (n, 33) float64
        Per point, histograms of alpha in [-1, 1], phi in [-1, 1] and theta in
        [-pi, pi] over its pairs with its neighbours, each 11-bin block
        summing to 1 (all zero when the point has no valid pair).
    """
    n, kk = neighbors.shape
    out = np.zeros((n, 3 * N_BINS))
    for i in prange(n):
        f = np.empty(3)
        count = 0
        for a in range(kk):
            j = neighbors[i, a]
            if j >= n or j == i:
                continue
            if _pair_features(points[i], normals[i], points[j], normals[j], f):
                out[i, _bin(f[0], -1.0, 1.0)] += 1.0
                out[i, N_BINS + _bin(f[1], -1.0, 1.0)] += 1.0
                out[i, 2 * N_BINS + _bin(f[2], -math.pi, math.pi)] += 1.0
                count += 1
        if count > 0:
            for b in range(3 * N_BINS):
                out[i, b] /= count
    return out


@parallel_kernel
def _fpfh(spfh, neighbors, distances, min_distance):
    """FPFH: each point's SPFH plus the 1/distance-weighted mean of its neighbours'.

    ``FPFH(p) = SPFH(p) + sum_k w_k SPFH(p_k) / sum_k w_k`` with
    ``w_k = 1 / max(|p - p_k|, min_distance)``, then every 11-bin block is
    rescaled to sum to 100 (blocks that are all zero stay zero).
    """
    n, kk = neighbors.shape
    nb = spfh.shape[1]
    out = np.zeros((n, nb))
    for i in prange(n):
        wsum = 0.0
        for a in range(kk):
            j = neighbors[i, a]
            if j >= n or j == i:
                continue
            w = 1.0 / max(distances[i, a], min_distance)
            wsum += w
            for b in range(nb):
                out[i, b] += w * spfh[j, b]
        if wsum > 0.0:
            for b in range(nb):
                out[i, b] /= wsum
        for b in range(nb):
            out[i, b] += spfh[i, b]
        for block in range(3):
            s = 0.0
            for b in range(block * N_BINS, (block + 1) * N_BINS):
                s += out[i, b]
            if s > 0.0:
                for b in range(block * N_BINS, (block + 1) * N_BINS):
                    out[i, b] *= 100.0 / s
    return out
