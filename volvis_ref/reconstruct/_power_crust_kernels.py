"""Kernels of the Power Crust: poles, greedy inside/outside labelling, crust faces."""

from __future__ import annotations

import heapq

import numpy as np

from volvis_ref._jit import kernel


@kernel
def _poles(simplices, centers, radii, valid, points, n_samples):
    """The two poles of every sample from the Delaunay tetrahedra around it.

    Parameters
    ----------
    simplices : (m, 4) int64
        Delaunay tetrahedra of the samples and the box points (indices
        ``>= n_samples`` are box points).
    centers : (m, 3) float64
        Circumcentres (Voronoi vertices).
    radii : (m,) float64
        Circumradii.
    valid : (m,) bool
        False for flat tetrahedra (no circumcentre).
    points : (n, 3) float64
        All Delaunay vertices.
    n_samples : int

    Returns
    -------
    plus, minus : (n_samples,) int64
        Tetrahedron of the first pole (the Voronoi vertex of the sample's cell
        farthest from it) and of the second pole (the farthest one with
        ``(v - s) . (p_plus - s) < 0``), -1 where none exists.
    """
    m = simplices.shape[0]
    plus = -np.ones(n_samples, dtype=np.int64)
    minus = -np.ones(n_samples, dtype=np.int64)
    best = np.zeros(n_samples)
    for t in range(m):
        if not valid[t]:
            continue
        for a in range(4):
            v = simplices[t, a]
            if v < n_samples and (plus[v] < 0 or radii[t] > best[v]):
                best[v] = radii[t]
                plus[v] = t
    best[:] = 0.0
    for t in range(m):
        if not valid[t]:
            continue
        for a in range(4):
            v = simplices[t, a]
            if v >= n_samples or plus[v] < 0:
                continue
            p = plus[v]
            dot = 0.0
            for c in range(3):
                dot += (centers[t, c] - points[v, c]) * (centers[p, c] - points[v, c])
            if dot < 0.0 and (minus[v] < 0 or radii[t] > best[v]):
                best[v] = radii[t]
                minus[v] = t
    return plus, minus


@kernel
def _pass_on(heap, inside, outside, q, w, to_inside):
    """Raise pole ``q``'s confidence on one side to at least ``w``; queue it at its new priority."""
    if to_inside:
        if w > inside[q]:
            inside[q] = w
    elif w > outside[q]:
        outside[q] = w
    heapq.heappush(heap, (-abs(inside[q] - outside[q]), np.int64(q)))


@kernel
def _label(n_poles, adj_ptr, adj, adj_cos, sib_ptr, sib, sib_w, seeds):
    """Greedy inside/outside labelling of the poles (Amenta, Choi, Kolluri 2001).

    Every pole keeps two confidences ``inside`` and ``outside`` in [0, 1];
    the unlabelled pole whose ``|inside - outside|`` is largest is labelled
    next, on the side of the larger one, and passes evidence on:

    * to the other pole of each sample it is a pole of (``sib``): the
      opposite label, with weight ``sib_w = -cos`` of the angle the two poles
      make at the sample;
    * to its neighbours in the power diagram (``adj``) whose polar balls
      intersect it deeply: the same label, with weight ``adj_cos`` = cosine
      of the angle between the balls' radii at an intersection point
      (> 0 means deep).

    ``seeds`` (poles whose Voronoi vertex involves a box point, i.e. outer
    poles of samples on the convex hull) start with ``outside = 1``.

    Returns
    -------
    (n_poles,) int64
        +1 inside, -1 outside (poles that no evidence reaches: -1).
    """
    label = np.zeros(n_poles, dtype=np.int64)
    inside = np.zeros(n_poles)
    outside = np.zeros(n_poles)
    heap = [(0.0, np.int64(0))]
    heap.pop()
    for s in seeds:
        outside[s] = 1.0
        heapq.heappush(heap, (-1.0, np.int64(s)))
    while len(heap) > 0:
        neg, p = heapq.heappop(heap)
        if label[p] != 0:
            continue
        if abs(-neg - abs(inside[p] - outside[p])) > 1e-15:
            continue  # stale entry
        lab = 1 if inside[p] > outside[p] else -1
        label[p] = lab
        for e in range(sib_ptr[p], sib_ptr[p + 1]):
            q = sib[e]
            if label[q] == 0:  # the other pole of a sample: the opposite side
                _pass_on(heap, inside, outside, q, sib_w[e], lab != 1)
        for e in range(adj_ptr[p], adj_ptr[p + 1]):
            q = adj[e]
            if label[q] == 0 and adj_cos[e] > 0.0:  # a deeply intersecting ball: the same side
                _pass_on(heap, inside, outside, q, adj_cos[e], lab == 1)
    for p in range(n_poles):
        if label[p] == 0:
            label[p] = -1
    return label


@kernel
def _crust_polygons(edges, edge_facet, facets, neighbors, lower, label, centers, power_centers):
    """Power-diagram faces between inside and outside poles, as rings of facets.

    Parameters
    ----------
    edges : (e, 2) int64
        Pole pairs adjacent in the power diagram with different labels.
    edge_facet : (e,) int64
        One lower-hull facet (weighted Delaunay tetrahedron) containing each.
    facets, neighbors : (f, 4) int64
        Hull facets and, per vertex, the facet opposite it.
    lower : (f,) bool
        Lower-hull facets (the weighted Delaunay tetrahedra).
    label : (n_poles,) int64
    centers : (n_poles, 3) float64
        Pole positions (for the orientation of each ring).
    power_centers : (f, 3) float64
        Power centre of each lower facet: a ring whose polygon's Newell
        normal points against ``outside - inside`` is reversed (the
        combinatorial orientation from the first tetrahedron's sign is only
        used when the polygon has no area).

    Returns
    -------
    ptr : (e + 1,) int64
    ring : (ptr[-1],) int64
        The facets around edge ``i``, in order, are ``ring[ptr[i]:ptr[i+1]]``,
        turning counter-clockwise about the direction inside pole -> outside
        pole (so the dual polygon's normal points outside). A ring that meets
        an upper-hull facet (an unbounded face) is left empty.
    """
    e_count = edges.shape[0]
    ptr = np.zeros(e_count + 1, dtype=np.int64)
    ring = np.empty(0, dtype=np.int64)
    buf = np.empty(64, dtype=np.int64)
    out = np.empty(16 * e_count + 16, dtype=np.int64)
    used = 0
    for i in range(e_count):
        a = edges[i, 0]
        b = edges[i, 1]
        if label[a] < 0:
            a, b = b, a
        f0 = edge_facet[i]
        c = -1
        d = -1
        for t in range(4):
            v = facets[f0, t]
            if v != a and v != b:
                if c < 0:
                    c = v
                else:
                    d = v
        ux = centers[b, 0] - centers[a, 0]
        uy = centers[b, 1] - centers[a, 1]
        uz = centers[b, 2] - centers[a, 2]
        vx = centers[c, 0] - centers[a, 0]
        vy = centers[c, 1] - centers[a, 1]
        vz = centers[c, 2] - centers[a, 2]
        wx = centers[d, 0] - centers[a, 0]
        wy = centers[d, 1] - centers[a, 1]
        wz = centers[d, 2] - centers[a, 2]
        det = ux * (vy * wz - vz * wy) - uy * (vx * wz - vz * wx) + uz * (vx * wy - vy * wx)
        if det < 0.0:
            c, d = d, c
        count = 0
        cur = f0
        ok = True
        while True:
            if count >= buf.shape[0]:
                grown = np.empty(2 * buf.shape[0], dtype=np.int64)
                grown[:count] = buf[:count]
                buf = grown
            buf[count] = cur
            count += 1
            slot = -1
            for t in range(4):
                if facets[cur, t] == c:
                    slot = t
            nxt = neighbors[cur, slot] if slot >= 0 else -1
            if nxt < 0 or not lower[nxt] or count > 100000:
                ok = False
                break
            e = -1
            for t in range(4):
                v = facets[nxt, t]
                if v != a and v != b and v != d:
                    e = v
            c = d
            d = e
            cur = nxt
            if cur == f0:
                break
        if ok and count >= 3:
            nx = 0.0
            ny = 0.0
            nz = 0.0
            pc = power_centers
            for t in range(count):
                p = buf[t]
                r = buf[(t + 1) % count]
                nx += (pc[p, 1] - pc[r, 1]) * (pc[p, 2] + pc[r, 2])
                ny += (pc[p, 2] - pc[r, 2]) * (pc[p, 0] + pc[r, 0])
                nz += (pc[p, 0] - pc[r, 0]) * (pc[p, 1] + pc[r, 1])
            if nx * ux + ny * uy + nz * uz < 0.0:
                for t in range(count // 2):
                    tmp = buf[t]
                    buf[t] = buf[count - 1 - t]
                    buf[count - 1 - t] = tmp
            if used + count > out.shape[0]:
                grown = np.empty(2 * (used + count), dtype=np.int64)
                grown[:used] = out[:used]
                out = grown
            out[used:used + count] = buf[:count]
            used += count
        ptr[i + 1] = used
    ring = out[:used].copy()
    return ptr, ring
