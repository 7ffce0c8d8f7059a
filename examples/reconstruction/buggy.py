"""A buggy submission of the "reconstruction" assignment, with known mistakes.

Expected score 2.3929 / 6 (= 2 + 1/7 + 1/4):
- pca_normal: takes the eigenvector of the LARGEST eigenvalue of the
  covariance (a direction in the plane, not its normal): fails every case
  (0 of 1 point).
- orient_towards: correct (1 point).
- divergence: uses the spacing of axis 0 along every axis: passes only
  "x^2 + y^2 + z^2 components", whose spacing is the same along all axes
  (1/7 of 1 point).
- pole_is_inside: correct (1 point).
- mls_step: weights every sample (no cut-off at 3 h): passes only the flat
  patch, where every sample lies on the plane the query is projected onto
  (1/8 of 2 points).
"""

import numpy as np


def pca_normal(neighbours):
    p = np.asarray(neighbours, dtype=np.float64)
    c = p - p.mean(axis=0)
    _, vecs = np.linalg.eigh(c.T @ c)
    n = vecs[:, -1] / np.linalg.norm(vecs[:, -1])
    return n if n[np.argmax(np.abs(n))] > 0 else -n


def orient_towards(normals, viewpoint, points):
    n = np.asarray(normals, dtype=np.float64)
    to_view = np.asarray(viewpoint, dtype=np.float64)[None, :] - np.asarray(points, float)
    away = np.sum(to_view * n, axis=1) < 0
    return np.where(away[:, None], -n, n)


def divergence(field, spacing):
    f = np.asarray(field, dtype=np.float64)
    return sum(np.gradient(f[..., a], float(spacing[0]), axis=a) for a in range(3))


def pole_is_inside(poles, samples, normals):
    d = np.asarray(poles, float) - np.asarray(samples, float)
    return np.sum(d * np.asarray(normals, float), axis=1) < 0


def mls_step(points, normals, queries, h):
    # bug: every sample gets a weight (no cut-off at 3 h), so far queries are not NaN
    # and the faraway samples' tiny weights still move the plane
    p = np.asarray(points, dtype=np.float64)
    nrm = np.asarray(normals, dtype=np.float64)
    out = np.empty((len(queries), 3))
    for q, x in enumerate(np.asarray(queries, dtype=np.float64)):
        w = np.exp(-((p - x) ** 2).sum(axis=1) / h ** 2)
        a = (w[:, None] * p).sum(axis=0) / w.sum()
        n = (w[:, None] * nrm).sum(axis=0)
        n = n / np.linalg.norm(n)
        out[q] = x - np.dot(x - a, n) * n
    return out
