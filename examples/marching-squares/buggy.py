"""A buggy submission of the "marching-squares" assignment: the saddles are wrong.

Both ``asymptotic_decider`` and ``marching_squares`` decide the ambiguous cells
(cases 5 and 10) by the average of the four corners (the midpoint rule)
instead of the bilinear saddle value. Everything else is correct, so only the
cases whose saddles the two rules decide differently are lost.

Expected score 5.2692 / 6:
- ms_case_index, ms_edge_vertex: correct (1 + 1 points).
- asymptotic_decider: passes the three cases where both rules agree ("connected and
  not", "saddle value equal to the level: connected", "saddle exactly at the level is
  connected") and fails the three sets of random saddles (3/6 of 1 point).
- marching_squares: the hand-made saddles agree under both rules and pass; the
  hidden "noise, many saddles" case fails (12/13 of 3 points).
Total 1 + 1 + 0.5 + 36/13 = 5.2692.
"""

import numpy as np


def ms_case_index(image, level):
    '''Marching-squares case index of every cell.

    image: (ni, nj) array; level: float.
    Return an (ni - 1, nj - 1) integer array whose entry [i, j] is
    bit 0: corner (i, j), bit 1: corner (i + 1, j), bit 2: corner (i + 1, j + 1),
    bit 3: corner (i, j + 1), each bit set when that corner is positive
    (value >= level).
    '''
    pos = (np.asarray(image, dtype=float) >= level).astype(np.int64)
    return pos[:-1, :-1] | (pos[1:, :-1] << 1) | (pos[1:, 1:] << 2) | (pos[:-1, 1:] << 3)


def ms_edge_vertex(p0, p1, f0, f1, level):
    '''Isoline vertices on edges by linear interpolation.

    p0, p1: (n, 2) arrays, the end points of n edges; f0, f1: (n,) values at
    them; level: float, with f0 != f1 on every edge.
    Return the (n, 2) float array p0 + t (p1 - p0), t = (level - f0) / (f1 - f0).
    '''
    p0 = np.asarray(p0, dtype=float)
    p1 = np.asarray(p1, dtype=float)
    f0 = np.asarray(f0, dtype=float)
    t = (level - f0) / (np.asarray(f1, dtype=float) - f0)
    return p0 + t[:, None] * (p1 - p0)


def asymptotic_decider(f00, f10, f11, f01, level):
    '''Whether the positive corners of saddle cells are connected.

    f00, f10, f11, f01: (n,) values at corners (i, j), (i + 1, j), (i + 1, j + 1),
    (i, j + 1) of n cells in case 5 or 10; level: float.
    Return an (n,) bool array: True where the bilinear saddle value
    (f00 f11 - f01 f10) / (f00 + f11 - f01 - f10) is >= level.
    '''
    f00, f10, f11, f01 = (np.asarray(a, dtype=float) for a in (f00, f10, f11, f01))
    midpoint = (f00 + f10 + f11 + f01) / 4  # BUG: the midpoint rule, not the saddle value
    return midpoint >= level


def marching_squares(image, level):
    '''Isolines of image at level by marching squares (unit spacing, origin 0).

    Return a list of (n, 2) float arrays of [i, j] points, one per maximal polyline:
    - a point is positive when its value >= level; each edge whose two ends differ in
      sign holds one vertex p0 + t (p1 - p0), t = (level - f0) / (f1 - f0), p0 being
      the end with the lower index;
    - cells with four bipolar edges are resolved with the asymptotic decider
      (positive corners connected when the saddle value is >= level);
    - segments are joined through their shared vertices; a closed line ends on its
      first point (repeated);
    - consecutive equal points are merged (vertices on a grid point at the level) and
      lines left with fewer than two distinct points are dropped.
    The order of the lines, their direction and a closed line's start do not matter.
    '''
    f = np.asarray(image, dtype=float)
    ni, nj = f.shape
    corners = [(0, 0), (1, 0), (1, 1), (0, 1)]
    links = {}
    for i in range(ni - 1):
        for j in range(nj - 1):
            pts = [(i + di, j + dj) for di, dj in corners]
            pos = [f[p] >= level for p in pts]
            sides = [tuple(sorted((pts[k], pts[(k + 1) % 4]))) for k in range(4)]
            bipolar = [sides[k] for k in range(4) if pos[k] != pos[(k + 1) % 4]]
            if len(bipolar) == 2:
                pairs = [tuple(bipolar)]
            elif len(bipolar) == 4:
                f00, f10, f11, f01 = (f[p] for p in pts)
                joined = (f00 + f10 + f11 + f01) / 4 >= level  # BUG: midpoint rule
                # cut off the corners of the sign that is not connected;
                # corner c lies on sides c - 1 and c
                pairs = [(sides[(c - 1) % 4], sides[c]) for c in range(4) if pos[c] != joined]
            else:
                continue
            for a, b in pairs:
                links.setdefault(a, []).append(b)
                links.setdefault(b, []).append(a)

    def vertex(edge):
        p, q = edge
        t = (level - f[p]) / (f[q] - f[p])
        return (p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1]))

    seen = set()

    def walk(start):
        chain = [start]
        seen.add(start)
        while True:
            nxt = [e for e in links[chain[-1]] if e not in seen]
            if not nxt:
                return chain
            chain.append(nxt[0])
            seen.add(nxt[0])

    chains = [(walk(e), False) for e in links if len(links[e]) == 1 and e not in seen]
    chains += [(walk(e), True) for e in links if e not in seen]
    out = []
    for chain, closed in chains:
        pts = []
        for e in chain:
            v = vertex(e)
            if not pts or pts[-1] != v:
                pts.append(v)
        if closed and len(pts) > 1 and pts[-1] == pts[0]:
            pts.pop()
        if len(pts) < 2:
            continue
        if closed:
            pts.append(pts[0])
        out.append(np.array(pts, dtype=float))
    return out
