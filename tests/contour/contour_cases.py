"""Helpers shared by the 2D contouring tests."""

from __future__ import annotations

import numpy as np


def as_pairs(result):
    """A Polylines as a list of (list of point tuples, closed)."""
    return [([tuple(float(v) for v in p) for p in line], bool(c))
            for line, c in zip(result, result.closed)]


def canonical(lines, decimals=None):
    """Order-independent form of polylines given as (points, closed) pairs.

    Closed lines are rotated to start at their smallest point (their
    direction is kept: orientation is part of the result); the list is
    sorted. ``decimals`` rounds the coordinates first.
    """
    out = []
    for pts, closed in lines:
        pts = [tuple(float(v) for v in p) for p in pts]
        if decimals is not None:
            pts = [tuple(round(v, decimals) for v in p) for p in pts]
        if closed:
            body = pts[:-1]
            k = min(range(len(body)), key=lambda r: body[r:] + body[:r])
            body = body[k:] + body[:k]
            pts = body + [body[0]]
        out.append((tuple(pts), bool(closed)))
    return sorted(out)


def skimage_pairs(contours):
    """find_contours output as (points, closed) pairs."""
    return [([tuple(p) for p in c], bool(len(c) > 2 and np.array_equal(c[0], c[-1])))
            for c in contours]


def bipolar_edges(f, level):
    """Set of grid edges ((p), (q)) whose ends have different signs (finite values)."""
    ni, nj = f.shape
    pos = f >= level
    edges = set()
    for i in range(ni):
        for j in range(nj):
            for di, dj in ((1, 0), (0, 1)):
                a, b = i + di, j + dj
                if a < ni and b < nj and pos[i, j] != pos[a, b]:
                    edges.add(((i, j), (a, b)))
    return edges


def smooth_field(shape, rng, n_bumps=4, width=0.25):
    """A sum of Gaussian bumps on [0, 1]^2 and its analytic gradient function."""
    centres = rng.random((n_bumps, 2))
    weights = rng.choice([-1.0, 1.0], n_bumps) * (0.5 + rng.random(n_bumps))

    def value(p):
        d = p[:, None, :] - centres[None]
        return (weights * np.exp(-(d ** 2).sum(-1) / width ** 2)).sum(-1)

    def grad(p):
        d = p[:, None, :] - centres[None]
        e = weights * np.exp(-(d ** 2).sum(-1) / width ** 2)
        return (-2 / width ** 2 * e[..., None] * d).sum(1)

    xi = np.linspace(0, 1, shape[0])
    xj = np.linspace(0, 1, shape[1])
    pts = np.stack(np.meshgrid(xi, xj, indexing="ij"), -1).reshape(-1, 2)
    return value(pts).reshape(shape), (xi[1] - xi[0], xj[1] - xj[0]), value, grad
