"""Numba kernel of RANSAC's hypothesis scoring (see :mod:`volvis_ref.registration.ransac`)."""

from __future__ import annotations

import numpy as np

from volvis_ref._jit import parallel_kernel, prange


@parallel_kernel
def _score_triplets(src, dst, triplets, threshold, similarity):
    """Fit a rigid transform to each triplet of correspondences and count its inliers.

    Parameters
    ----------
    src, dst : (m, 3) float64
        Corresponding points (row ``i`` of one goes with row ``i`` of the other).
    triplets : (b, 3) int64
        Rows of correspondences, drawn by the caller.
    threshold : float
        A correspondence is an inlier when ``|R src_i + t - dst_i| < threshold``.
    similarity : float
        Edge-length pre-check: every edge of the source triangle and the
        matching edge of the target triangle must satisfy
        ``min(l_s, l_t) >= similarity * max(l_s, l_t)``.

    Returns
    -------
    counts : (b,) int64
        Inliers of each triplet's fit; -1 when the triplet was rejected
        (repeated rows, failed edge check, degenerate triangle).
    sse : (b,) float64
        Sum of the inliers' squared residuals (ties in ``counts`` prefer less).
    transforms : (b, 4, 4) float64
        The fits (identity for rejected triplets).
    """
    b = triplets.shape[0]
    m = src.shape[0]
    counts = np.full(b, -1, dtype=np.int64)
    sse = np.full(b, np.inf)
    transforms = np.zeros((b, 4, 4))
    thr2 = threshold * threshold
    for t in prange(b):
        transforms[t, 0, 0] = 1.0
        transforms[t, 1, 1] = 1.0
        transforms[t, 2, 2] = 1.0
        transforms[t, 3, 3] = 1.0
        i0 = triplets[t, 0]
        i1 = triplets[t, 1]
        i2 = triplets[t, 2]
        if i0 == i1 or i0 == i2 or i1 == i2:
            continue
        ok = True
        for e in range(3):
            a = triplets[t, e]
            c = triplets[t, (e + 1) % 3]
            ls = 0.0
            lt = 0.0
            for d in range(3):
                ls += (src[a, d] - src[c, d]) ** 2
                lt += (dst[a, d] - dst[c, d]) ** 2
            ls = np.sqrt(ls)
            lt = np.sqrt(lt)
            if min(ls, lt) < similarity * max(ls, lt) or max(ls, lt) == 0.0:
                ok = False
        if not ok:
            continue
        cs = np.zeros(3)
        ct = np.zeros(3)
        for e in range(3):
            for d in range(3):
                cs[d] += src[triplets[t, e], d] / 3.0
                ct[d] += dst[triplets[t, e], d] / 3.0
        h = np.zeros((3, 3))
        for e in range(3):
            for r in range(3):
                for c in range(3):
                    h[r, c] += ((src[triplets[t, e], r] - cs[r])
                                * (dst[triplets[t, e], c] - ct[c]))
        # A degenerate (collinear) triangle has a cross-covariance of rank < 2.
        ex = np.zeros(3)
        ey = np.zeros(3)
        for d in range(3):
            ex[d] = src[i1, d] - src[i0, d]
            ey[d] = src[i2, d] - src[i0, d]
        cx = ex[1] * ey[2] - ex[2] * ey[1]
        cy = ex[2] * ey[0] - ex[0] * ey[2]
        cz = ex[0] * ey[1] - ex[1] * ey[0]
        area2 = cx * cx + cy * cy + cz * cz
        scale2 = (ex[0] ** 2 + ex[1] ** 2 + ex[2] ** 2) * (ey[0] ** 2 + ey[1] ** 2 + ey[2] ** 2)
        if area2 <= 1e-12 * scale2:
            continue
        u, _, vt = np.linalg.svd(h)
        # R = V diag(1, 1, sign det(V Uᵀ)) Uᵀ, written out (no transposed matmul).
        det = (u[0, 0] * (u[1, 1] * u[2, 2] - u[1, 2] * u[2, 1])
               - u[0, 1] * (u[1, 0] * u[2, 2] - u[1, 2] * u[2, 0])
               + u[0, 2] * (u[1, 0] * u[2, 1] - u[1, 1] * u[2, 0]))
        det *= (vt[0, 0] * (vt[1, 1] * vt[2, 2] - vt[1, 2] * vt[2, 1])
                - vt[0, 1] * (vt[1, 0] * vt[2, 2] - vt[1, 2] * vt[2, 0])
                + vt[0, 2] * (vt[1, 0] * vt[2, 1] - vt[1, 1] * vt[2, 0]))
        last = -1.0 if det < 0.0 else 1.0
        rot = np.zeros((3, 3))
        for r in range(3):
            for c in range(3):
                rot[r, c] = (vt[0, r] * u[c, 0] + vt[1, r] * u[c, 1]
                             + last * vt[2, r] * u[c, 2])
        tr = np.zeros(3)
        for r in range(3):
            tr[r] = ct[r] - (rot[r, 0] * cs[0] + rot[r, 1] * cs[1] + rot[r, 2] * cs[2])
        count = 0
        err = 0.0
        for i in range(m):
            r2 = 0.0
            for d in range(3):
                y = rot[d, 0] * src[i, 0] + rot[d, 1] * src[i, 1] + rot[d, 2] * src[i, 2] + tr[d]
                r2 += (y - dst[i, d]) ** 2
            if r2 < thr2:
                count += 1
                err += r2
        counts[t] = count
        sse[t] = err
        for r in range(3):
            for c in range(3):
                transforms[t, r, c] = rot[r, c]
            transforms[t, r, 3] = tr[r]
    return counts, sse, transforms
