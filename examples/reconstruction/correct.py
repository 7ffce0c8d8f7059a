"""A correct submission of the "reconstruction" assignment (full marks)."""

import numpy as np


def pca_normal(neighbours):
    p = np.asarray(neighbours, dtype=np.float64)
    c = p - p.mean(axis=0)
    _, vecs = np.linalg.eigh(c.T @ c)
    n = vecs[:, 0] / np.linalg.norm(vecs[:, 0])
    return n if n[np.argmax(np.abs(n))] > 0 else -n


def orient_towards(normals, viewpoint, points):
    n = np.asarray(normals, dtype=np.float64)
    to_view = np.asarray(viewpoint, dtype=np.float64)[None, :] - np.asarray(points, float)
    away = np.sum(to_view * n, axis=1) < 0
    out = n.copy()
    out[away] *= -1
    return out


def divergence(field, spacing):
    f = np.asarray(field, dtype=np.float64)
    out = np.zeros(f.shape[:3])
    for a in range(3):
        out += np.gradient(f[..., a], float(spacing[a]), axis=a)
    return out


def pole_is_inside(poles, samples, normals):
    d = np.asarray(poles, float) - np.asarray(samples, float)
    return np.sum(d * np.asarray(normals, float), axis=1) < 0


def mls_step(points, normals, queries, h):
    p = np.asarray(points, dtype=np.float64)
    nrm = np.asarray(normals, dtype=np.float64)
    out = np.full((len(queries), 3), np.nan)
    for q, x in enumerate(np.asarray(queries, dtype=np.float64)):
        d2 = ((p - x) ** 2).sum(axis=1)
        near = d2 <= (3.0 * h) ** 2
        if not near.any():
            continue
        w = np.exp(-d2[near] / h ** 2)
        a = (w[:, None] * p[near]).sum(axis=0) / w.sum()
        n = (w[:, None] * nrm[near]).sum(axis=0)
        length = np.linalg.norm(n)
        if length == 0:
            continue
        n = n / length
        out[q] = x - np.dot(x - a, n) * n
    return out
