"""Slow, obviously-correct twins of volvis_ref.mesh.

Plain Python loops over faces and dictionaries of edges; every function takes
plain arrays (vertices (n, 3), faces (m, 3)) and assumes faces without a
repeated vertex index.
"""

from __future__ import annotations

import itertools
import math
from collections import defaultdict, deque

import numpy as np


def _face_edges(face):
    a, b, c = (int(x) for x in face)
    return ((a, b), (b, c), (c, a))


def naive_edges(faces):
    """Sorted unique undirected edges as an (e, 2) int64 array."""
    edges = set()
    for face in faces:
        for a, b in _face_edges(face):
            edges.add((min(a, b), max(a, b)))
    return np.array(sorted(edges), dtype=np.int64).reshape(-1, 2)


def _edge_faces(faces):
    """{(lo, hi): [(face index, tail, head), ...]} in face order."""
    table = defaultdict(list)
    for f, face in enumerate(faces):
        for a, b in _face_edges(face):
            table[(min(a, b), max(a, b))].append((f, a, b))
    return table


def naive_euler_characteristic(faces):
    used = {int(v) for face in faces for v in face}
    return len(used) - len(naive_edges(faces)) + len(faces)


def naive_n_components(faces):
    """Components of faces joined through shared vertices, by BFS."""
    by_vertex = defaultdict(list)
    for f, face in enumerate(faces):
        for v in face:
            by_vertex[int(v)].append(f)
    seen = [False] * len(faces)
    count = 0
    for f0 in range(len(faces)):
        if seen[f0]:
            continue
        count += 1
        seen[f0] = True
        queue = deque([f0])
        while queue:
            f = queue.popleft()
            for v in faces[f]:
                for g in by_vertex[int(v)]:
                    if not seen[g]:
                        seen[g] = True
                        queue.append(g)
    return count


def naive_fans(faces):
    """{vertex: [set of face indices, ...]}: the faces around each vertex split
    into fans (faces joined when they share an edge through the vertex)."""
    around = defaultdict(list)
    for f, face in enumerate(faces):
        for v in face:
            around[int(v)].append(f)
    fans = {}
    for v, incident in around.items():
        left = set(incident)
        groups = []
        while left:
            f0 = min(left)
            group = {f0}
            left.discard(f0)
            stack = [f0]
            while stack:
                f = stack.pop()
                others_f = {int(x) for x in faces[f]} - {v}
                for g in list(left):
                    others_g = {int(x) for x in faces[g]} - {v}
                    if others_f & others_g:
                        left.discard(g)
                        group.add(g)
                        stack.append(g)
            groups.append(group)
        fans[v] = groups
    return fans


def naive_is_manifold(faces):
    for users in _edge_faces(faces).values():
        if len(users) > 2:
            return False
    return all(len(groups) == 1 for groups in naive_fans(faces).values())


def naive_is_oriented(faces):
    for users in _edge_faces(faces).values():
        if len(users) > 2:
            return False
        if len(users) == 2 and users[0][1] == users[1][1]:
            return False
    return True


def naive_boundary_loops(faces):
    """Greedy walk over boundary edges between fan-split vertices.

    Boundary edges are numbered in sorted (lo, hi) order; a trail starts at the
    lowest unused edge from the tail its face gives it, then leaves each node
    by its lowest-numbered unused edge until none is left.
    """
    table = _edge_faces(faces)
    fans = naive_fans(faces)

    def node(v, f):
        for i, group in enumerate(fans[v]):
            if f in group:
                return (v, i)
        raise AssertionError("face not around its vertex")

    boundary = []
    for key in sorted(table):
        users = table[key]
        if len(users) == 1:
            f, a, b = users[0]
            boundary.append((node(a, f), node(b, f)))
    at_node = defaultdict(list)
    for i, (t, h) in enumerate(boundary):
        at_node[t].append(i)
        if h != t:
            at_node[h].append(i)
    used = [False] * len(boundary)
    loops = []
    for e0 in range(len(boundary)):
        if used[e0]:
            continue
        used[e0] = True
        t, h = boundary[e0]
        walk = [t[0], h[0]]
        current = h
        while True:
            options = [e for e in sorted(at_node[current]) if not used[e]]
            if not options:
                break
            e = options[0]
            used[e] = True
            t, h = boundary[e]
            current = h if t == current else t
            walk.append(current[0])
        loops.append(walk)
    return loops


def naive_area(vertices, faces):
    total = 0.0
    for face in faces:
        a, b, c = (np.asarray(vertices[int(i)], dtype=float) for i in face)
        total += 0.5 * float(np.linalg.norm(np.cross(b - a, c - a)))
    return total


def naive_volume(vertices, faces):
    total = 0.0
    for face in faces:
        a, b, c = (np.asarray(vertices[int(i)], dtype=float) for i in face)
        total += float(np.dot(a, np.cross(b, c))) / 6.0
    return total


def _point_segment(p, a, b):
    d = b - a
    dd = float(np.dot(d, d))
    t = 0.0 if dd == 0.0 else min(1.0, max(0.0, float(np.dot(p - a, d)) / dd))
    return float(np.linalg.norm(p - (a + t * d)))


def naive_point_triangle_distance(p, a, b, c):
    """Distance from p to triangle abc: the distance to the plane if the
    projection falls inside, else the nearest of the three edges."""
    p, a, b, c = (np.asarray(x, dtype=float) for x in (p, a, b, c))
    best = min(_point_segment(p, a, b), _point_segment(p, b, c), _point_segment(p, c, a))
    n = np.cross(b - a, c - a)
    nn = float(np.dot(n, n))
    if nn > 1e-24 * float(np.dot(b - a, b - a)) * float(np.dot(c - a, c - a)) and nn > 0:
        h = float(np.dot(p - a, n)) / nn
        q = p - h * n
        inside = all(float(np.dot(np.cross(y - x, q - x), n)) >= 0.0
                     for x, y in ((a, b), (b, c), (c, a)))
        if inside:
            best = min(best, abs(h) * math.sqrt(nn))
    return best


def naive_distance(points, vertices, faces):
    """Distance from each point to the nearest triangle, by brute force."""
    out = []
    for p in points:
        out.append(min(naive_point_triangle_distance(p, *(vertices[int(i)] for i in face))
                       for face in faces))
    return np.array(out, dtype=float)


def naive_lattice_samples(vertices, faces, level):
    """All points (i a + j b + l c) / level, i + j + l = level, of every face
    (with repeats), plus nothing else."""
    out = []
    for face in faces:
        a, b, c = (np.asarray(vertices[int(i)], dtype=float) for i in face)
        for i, j in itertools.product(range(level + 1), repeat=2):
            if i + j <= level:
                out.append((i * a + j * b + (level - i - j) * c) / level)
    return np.array(out, dtype=float).reshape(-1, 3)


def naive_hausdorff(va, fa, vb, fb, level=2):
    """Symmetric Hausdorff distance from lattice samples of each mesh to the
    other mesh's triangles, by brute force."""
    ab = naive_distance(naive_lattice_samples(va, fa, level), vb, fb).max()
    ba = naive_distance(naive_lattice_samples(vb, fb, level), va, fa).max()
    return float(max(ab, ba))


def naive_sample_surface(vertices, faces, n, rng):
    """n points uniformly distributed on the surface (area-weighted)."""
    tri = np.asarray(vertices, dtype=float)[np.asarray(faces)]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    pick = rng.choice(len(faces), size=n, p=area / area.sum())
    r1, r2 = rng.random(n), rng.random(n)
    s = np.sqrt(r1)
    w = np.stack([1 - s, s * (1 - r2), s * r2], axis=1)
    return np.einsum("nk,nkd->nd", w, tri[pick])


def naive_sampled_hausdorff(va, fa, vb, fb, n, rng):
    """Hausdorff distance between two dense random point samples of the
    surfaces (vertices included), by brute-force nearest neighbours."""
    pa = np.concatenate([naive_sample_surface(va, fa, n, rng), np.asarray(va, float)])
    pb = np.concatenate([naive_sample_surface(vb, fb, n, rng), np.asarray(vb, float)])
    d = np.sqrt(((pa[:, None, :] - pb[None, :, :]) ** 2).sum(axis=2))
    return float(max(d.min(axis=1).max(), d.min(axis=0).max()))
