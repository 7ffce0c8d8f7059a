"""A buggy submission of the "reconstruction" assignment, with known mistakes.

Expected score 2.1429 / 4 (= 2 + 1/7):
- pca_normal: takes the eigenvector of the LARGEST eigenvalue of the
  covariance (a direction in the plane, not its normal): fails every case
  (0 of 1 point).
- orient_towards: correct (1 point).
- divergence: uses the spacing of axis 0 along every axis: passes only
  "x^2 + y^2 + z^2 components", whose spacing is the same along all axes
  (1/7 of 1 point).
- pole_is_inside: correct (1 point).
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
