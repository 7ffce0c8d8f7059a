"""Slow twins of :mod:`volvis_ref.registration.keypoints`: plain loops, no grid, no kernel."""

import math

import numpy as np


def naive_integral_volume(points, normals, radii, min_neighbors=6):
    """Per point and radius: brute-force neighbours, plane fit, slope of height against
    ``|q - p|^2``."""
    points = np.asarray(points, dtype=np.float64)
    n = len(points)
    out = np.full((n, len(radii)), np.nan)
    for i in range(n):
        for k, r in enumerate(radii):
            nb = [q for q in points if math.dist(q, points[i]) <= r]
            if len(nb) < min_neighbors:
                continue
            offsets = np.array(nb) - points[i]
            centroid = offsets.mean(axis=0)
            cov = sum(np.outer(o - centroid, o - centroid) for o in offsets) / len(offsets)
            normal = np.linalg.eigh(cov)[1][:, 0]
            if normals is not None and normal @ normals[i] < 0:
                normal = -normal
            heights = offsets @ normal
            squared = np.sum(offsets ** 2, axis=1)
            if np.var(squared) == 0:
                continue
            slope = np.polyfit(squared, heights, 1)[0]
            if normals is None:
                slope = -abs(slope)
            out[i, k] = 0.5 + 3 * slope * r / 8
    return out


def naive_feature_points(points, normals, radii, rarity=1.0, min_distance=None,
                         max_features=None, min_neighbors=6):
    """Rare at two consecutive radii, then greedy suppression, written out step by step."""
    points = np.asarray(points, dtype=np.float64)
    values = naive_integral_volume(points, normals, radii, min_neighbors)
    n, nk = values.shape
    z = np.zeros((n, nk))
    for k in range(nk):
        col = values[:, k]
        ok = ~np.isnan(col)
        if ok.sum() >= 2 and col[ok].std() > 0:
            for i in range(n):
                if ok[i]:
                    z[i, k] = abs(col[i] - col[ok].mean()) / col[ok].std()
    scores = []
    for i in range(n):
        if nk == 1:
            s = z[i, 0] if z[i, 0] > rarity else 0.0
        else:
            s = 0.0
            for k in range(nk - 1):
                if z[i, k] > rarity and z[i, k + 1] > rarity:
                    s = max(s, min(z[i, k], z[i, k + 1]))
        if s > 0:
            scores.append((-s, i))
    scores.sort()
    min_distance = radii[-1] if min_distance is None else min_distance
    kept = []
    for _, i in scores:
        if max_features is not None and len(kept) >= max_features:
            break
        if all(math.dist(points[i], points[j]) >= min_distance for j in kept):
            kept.append(i)
    return np.array(kept, dtype=np.int64)
