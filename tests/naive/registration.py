"""Slow, obviously-correct twins of volvis_ref.registration (and reconstruct.normals).

Plain loops and brute force; an independent method where one exists (Horn's
quaternions for the rigid fit).
"""

from __future__ import annotations

import math

import numpy as np


def naive_rigid_transform(source, target, weights=None):
    """Horn's closed form: the rotation is the top eigenvector of a 4x4 quaternion matrix.

    Horn, B. K. P. "Closed-form solution of absolute orientation using unit
    quaternions", J. Opt. Soc. Am. A 4(4) (1987) 629-642.
    """
    s = np.asarray(source, dtype=float)
    t = np.asarray(target, dtype=float)
    w = np.ones(len(s)) if weights is None else np.asarray(weights, dtype=float)
    w = w / w.sum()
    cs = sum(wi * si for wi, si in zip(w, s))
    ct = sum(wi * ti for wi, ti in zip(w, t))
    m = np.zeros((3, 3))
    for wi, si, ti in zip(w, s, t):
        m += wi * np.outer(si - cs, ti - ct)
    (sxx, sxy, sxz), (syx, syy, syz), (szx, szy, szz) = m
    n = np.array([
        [sxx + syy + szz, syz - szy, szx - sxz, sxy - syx],
        [syz - szy, sxx - syy - szz, sxy + syx, szx + sxz],
        [szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy],
        [sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz],
    ])
    vals, vecs = np.linalg.eigh(n)
    q0, qx, qy, qz = vecs[:, np.argmax(vals)]
    r = np.array([
        [q0 * q0 + qx * qx - qy * qy - qz * qz, 2 * (qx * qy - q0 * qz), 2 * (qx * qz + q0 * qy)],
        [2 * (qy * qx + q0 * qz), q0 * q0 - qx * qx + qy * qy - qz * qz, 2 * (qy * qz - q0 * qx)],
        [2 * (qz * qx - q0 * qy), 2 * (qz * qy + q0 * qx), q0 * q0 - qx * qx - qy * qy + qz * qz],
    ])
    out = np.eye(4)
    out[:3, :3] = r
    out[:3, 3] = ct - r @ cs
    return out


def naive_nearest(points, queries, k=1):
    """Brute-force k nearest neighbours: (m, k) distances and indices (stable ties)."""
    points = np.asarray(points, dtype=float)
    dist = np.empty((len(queries), k))
    idx = np.empty((len(queries), k), dtype=np.int64)
    for a, q in enumerate(np.asarray(queries, dtype=float)):
        d = [math.sqrt(sum((pi - qi) ** 2 for pi, qi in zip(p, q))) for p in points]
        order = sorted(range(len(points)), key=lambda i: (d[i], i))[:k]
        dist[a] = [d[i] for i in order]
        idx[a] = order
    return dist, idx


def naive_estimate_normals(points, k=16):
    points = np.asarray(points, dtype=float)
    k = min(k, len(points))
    _, idx = naive_nearest(points, points, k)
    out = np.empty_like(points)
    for i, row in enumerate(idx):
        nb = points[row]
        c = nb - nb.mean(axis=0)
        vals, vecs = np.linalg.eigh(c.T @ c / k)
        out[i] = vecs[:, 0]
    return out


def naive_pair_features(ps, ns, pt, nt):
    """(alpha, phi, theta) of Rusu et al. 2009, or None when the pair has no frame."""
    d = pt - ps
    dist = np.linalg.norm(d)
    if dist == 0:
        return None
    d = d / dist
    if abs(ns @ d) < abs(nt @ d):
        ps, ns, pt, nt, d = pt, nt, ps, ns, -d
    u = ns
    v = np.cross(u, d)
    if np.linalg.norm(v) < 1e-12:
        return None
    v = v / np.linalg.norm(v)
    w = np.cross(u, v)
    return v @ nt, u @ d, math.atan2(w @ nt, u @ nt)


def _bin(x, lo, hi, nb=11):
    return min(nb - 1, max(0, int(math.floor(nb * (x - lo) / (hi - lo)))))


def naive_fpfh(points, normals, radius, max_nn=100):
    points = np.asarray(points, dtype=float)
    normals = np.asarray(normals, dtype=float)
    normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    n = len(points)
    nbrs = []
    for i in range(n):
        d = np.linalg.norm(points - points[i], axis=1)
        order = [j for j in sorted(range(n), key=lambda j: (d[j], j)) if d[j] <= radius]
        nbrs.append([(j, d[j]) for j in order[:max_nn + 1] if j != i])
    spfh = np.zeros((n, 33))
    for i in range(n):
        count = 0
        for j, _ in nbrs[i]:
            f = naive_pair_features(points[i], normals[i], points[j], normals[j])
            if f is None:
                continue
            spfh[i, _bin(f[0], -1, 1)] += 1
            spfh[i, 11 + _bin(f[1], -1, 1)] += 1
            spfh[i, 22 + _bin(f[2], -math.pi, math.pi)] += 1
            count += 1
        if count:
            spfh[i] /= count
    out = np.zeros((n, 33))
    for i in range(n):
        acc = np.zeros(33)
        wsum = 0.0
        for j, d in nbrs[i]:
            w = 1.0 / max(d, 1e-12 * radius)
            acc += w * spfh[j]
            wsum += w
        if wsum:
            acc /= wsum
        acc += spfh[i]
        for b in range(3):
            s = acc[11 * b:11 * b + 11].sum()
            if s > 0:
                acc[11 * b:11 * b + 11] *= 100.0 / s
        out[i] = acc
    return out


def naive_match_features(fs, ft, ratio=None, mutual=True):
    fs = np.asarray(fs, dtype=float)
    ft = np.asarray(ft, dtype=float)
    out = []
    for i, f in enumerate(fs):
        d = np.linalg.norm(ft - f, axis=1)
        order = np.argsort(d, kind="stable")
        j = int(order[0])
        if ratio is not None and not d[order[0]] < ratio * d[order[1]]:
            continue
        if mutual and int(np.argmin(np.linalg.norm(fs - ft[j], axis=1))) != i:
            continue
        out.append((i, j))
    return np.array(out, dtype=np.int64).reshape(-1, 2)


def naive_score_triplet(src, dst, triplet, threshold, similarity):
    """(count, transform) of one RANSAC hypothesis; count -1 when rejected."""
    a, b, c = (int(x) for x in triplet)
    if len({a, b, c}) < 3:
        return -1, None
    for i, j in ((a, b), (b, c), (c, a)):
        ls = np.linalg.norm(src[i] - src[j])
        lt = np.linalg.norm(dst[i] - dst[j])
        if max(ls, lt) == 0 or min(ls, lt) < similarity * max(ls, lt):
            return -1, None
    e1, e2 = src[b] - src[a], src[c] - src[a]
    if np.linalg.norm(np.cross(e1, e2)) ** 2 <= 1e-12 * (e1 @ e1) * (e2 @ e2):
        return -1, None
    t = naive_rigid_transform(src[[a, b, c]], dst[[a, b, c]])
    count = 0
    for s, d in zip(src, dst):
        if np.linalg.norm(t[:3, :3] @ s + t[:3, 3] - d) < threshold:
            count += 1
    return count, t


def naive_voxel_downsample(points, voxel_size):
    points = np.asarray(points, dtype=float)
    lo = points.min(axis=0)
    cells = {}
    for p in points:
        key = tuple(int(math.floor(x)) for x in (p - lo) / voxel_size)
        cells.setdefault(key, []).append(p)
    return np.array([np.mean(cells[key], axis=0) for key in sorted(cells)])


def naive_icp_step(source, target):
    """One point-to-point ICP step: brute-force closest points, then Horn's fit."""
    _, idx = naive_nearest(target, source, 1)
    return naive_rigid_transform(source, np.asarray(target)[idx[:, 0]])


def naive_compose_cycle(transforms):
    """T_k ... T_2 T_1 for the list [T_1, ..., T_k] walked in order."""
    out = np.eye(4)
    for t in transforms:
        out = np.asarray(t) @ out
    return out
