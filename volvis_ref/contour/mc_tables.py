"""Case tables of marching cubes, derived in code from the geometry of the cube.

Nothing here is typed in: the tables are computed at import (in a few tens of
milliseconds) from the unit cube, the face rule of marching squares, the 48
symmetries of the cube and a small amount of topology. The rules below are
the whole definition.

Unit cube
---------
Corner ``c`` is the offset ``(di, dj, dk) = ((c >> 2) & 1, (c >> 1) & 1, c & 1)``
from the cube's lowest grid point ``(i, j, k)``; bit ``c`` of the case index
is set when corner ``c`` is *positive* (value ``>= level``)::

    case = sum(positive[c] << c for c in range(8))

Edge ``e = 4 * a + r`` runs along axis ``a``; ``r`` holds the offsets along
the two other axes ``(b, c)`` (in increasing axis order) as ``r = 2 * db + dc``.
Face ``f = 2 * a + s`` is the face at offset ``s`` along axis ``a``.

Rules
-----
1. *Vertices.* An edge is bipolar when its two corners have different signs;
   the surface has one vertex on every bipolar edge (shared with the
   neighbouring cubes) and, here, no other vertex.
2. *Faces.* On each face the surface meets the face in the segments of
   marching squares: walking around the face counter-clockwise as seen from
   outside the cube, each segment runs from a bipolar edge where the walk
   leaves the positive corners to one where it enters them. A face whose
   diagonal corners have equal signs and whose neighbours differ is
   *ambiguous*: its positive corners are either *joined* or *separated*; the
   choice is an index of the table (``"asymptotic"`` and ``"topological"``
   decide it with the bilinear saddle of that face, so the two cubes sharing
   a face agree).
3. *Cycles.* Each bipolar edge starts one segment and ends another, so the
   segments chain into closed cycles on the cube's surface. The cycles cut
   the surface of the cube into *sphere regions* of one sign each.
4. *Pieces.* Inside the cube the positive (negative) sphere regions may be
   connected through the interior (rule of :func:`interior_labels`). Merging
   connected regions gives the *cell regions*; the surface has one piece per
   pair of adjacent cell regions, bounded by the cycles between them: a disk
   (one cycle) or a tube (two cycles). This is the topology of the trilinear
   interpolant (Nielson 2003; it gives Chernyaev's 33 configurations).
5. *Triangles.* A disk is triangulated by the minimum-length triangulation of
   its cycle, and a tube by the minimum-length zipper between its two cycles
   (lengths measured between edge midpoints), never using a diagonal between
   two vertices on the same face of the cube (that diagonal would lie in the
   face and could be shared with the neighbouring cube). Triangles are
   oriented so that ``cross(v1 - v0, v2 - v0)`` points to the negative side
   (towards lower values).

The classic table (``"lorensen"``) is built the way Lorensen and Cline did:
the 256 cases fall into 15 classes under the 24 rotations of the cube and
complementation; the *base configuration* of each class (its member with the
fewest positive corners) is triangulated with every ambiguous face separated,
and every other case takes the rotated triangles of its base configuration,
reversed for a complemented one (see :func:`lorensen_triangles` for the
classes of fewer than four corners, where we follow scikit-image). A
complemented case of four corners thus separates its *negative* corners,
which is what makes holes between cubes that disagree.

Attributes
----------
CORNERS : (8, 3) int64
    Corner offsets.
EDGES : (12, 2) int64
    The two corners of each edge, lower one first.
EDGE_AXIS : (12,) int64
    Axis along which each edge runs.
EDGE_ORIGIN : (12, 3) int64
    Offset of each edge's lower endpoint (the vertex is interpolated from it).
FACES : (6, 4) int64
    The corners of each face, counter-clockwise as seen from outside.
FACE_EDGES : (6, 4) int64
    ``FACE_EDGES[f, m]`` joins ``FACES[f, m]`` and ``FACES[f, (m + 1) % 4]``.
SYMMETRIES : (48, 8) int64
    Corner permutations of the 48 symmetries of the cube; the first 24 are
    the rotations.
SYMMETRY_IS_ROTATION : (48,) bool
EDGE_PERMUTATIONS : (48, 12) int64
    The edge permutation of each symmetry.
CLASS_OF_CASE : (256,) int64
    The class (0..14) of each case under rotations and complement, numbered
    as Lorensen and Cline's cases 0..14.
BASE_CASES : (15,) int64
    The base configuration of each class.
AMBIGUOUS_FACES : (256, 6) bool
    Which faces of each case are ambiguous.
LORENSEN_TRIANGLES : list of 256 lists of (e0, e1, e2)
    The classic table, as edge triples.

References
----------
W. E. Lorensen and H. E. Cline, "Marching cubes: a high resolution 3D
surface construction algorithm", SIGGRAPH 1987. :DOI:`10.1145/37402.37422`

E. V. Chernyaev, "Marching cubes 33: construction of topologically correct
isosurfaces", CERN CN/95-17, 1995.

T. Lewiner, H. Lopes, A. W. Vieira and G. Tavares, "Efficient
implementation of marching cubes' cases with topological guarantees",
Journal of Graphics Tools 8(2), 2003. :DOI:`10.1080/10867651.2003.10487582`

G. M. Nielson, "On marching cubes", IEEE TVCG 9(3), 2003.
:DOI:`10.1109/TVCG.2003.1207437`
"""

from __future__ import annotations

import itertools

import numpy as np

from volvis_ref import _union_find
from volvis_ref._validate import read_only

__all__ = [
    "CORNERS", "EDGES", "EDGE_AXIS", "EDGE_ORIGIN", "FACES", "FACE_EDGES",
    "SYMMETRIES", "SYMMETRY_IS_ROTATION", "EDGE_PERMUTATIONS", "CLASS_OF_CASE",
    "BASE_CASES", "AMBIGUOUS_FACES", "LORENSEN_TRIANGLES", "flat_tables",
    "case_signs", "ambiguous_faces", "face_joined", "interior_labels", "surface",
    "config_triangles", "lorensen_triangles", "cell_config",
]

# --------------------------------------------------------------------------- geometry
CORNERS = np.array([((c >> 2) & 1, (c >> 1) & 1, c & 1) for c in range(8)], dtype=np.int64)


def _corner(offset) -> int:
    return int(offset[0]) * 4 + int(offset[1]) * 2 + int(offset[2])


def _edges():
    edges = []
    for a in range(3):
        b, c = [x for x in range(3) if x != a]
        for r in range(4):
            lo = [0, 0, 0]
            lo[b], lo[c] = r >> 1, r & 1
            hi = list(lo)
            hi[a] = 1
            edges.append((_corner(lo), _corner(hi)))
    return np.array(edges, dtype=np.int64)


EDGES = _edges()
EDGE_AXIS = np.repeat(np.arange(3), 4).astype(np.int64)
EDGE_ORIGIN = CORNERS[EDGES[:, 0]].copy()
_EDGE_OF = {frozenset((int(a), int(b))): e for e, (a, b) in enumerate(EDGES)}
_MIDPOINTS = 0.5 * (CORNERS[EDGES[:, 0]] + CORNERS[EDGES[:, 1]]).astype(np.float64)


def _faces():
    faces = []
    for a in range(3):
        b, c = (a + 1) % 3, (a + 2) % 3          # (a, b, c) right-handed
        for s in range(2):
            ring = []
            for db, dc in ((0, 0), (1, 0), (1, 1), (0, 1)):  # ccw seen from +a
                x = [0, 0, 0]
                x[a], x[b], x[c] = s, db, dc
                ring.append(_corner(x))
            if s == 0:                            # outward normal is -a
                ring = ring[::-1]
            faces.append(ring)
    return np.array(faces, dtype=np.int64)


FACES = _faces()
FACE_EDGES = np.array([[_EDGE_OF[frozenset((int(f[m]), int(f[(m + 1) % 4])))]
                        for m in range(4)] for f in FACES], dtype=np.int64)
_EDGE_FACES = [[f for f in range(6) if e in FACE_EDGES[f]] for e in range(12)]


_SHARE = [[bool(set(_EDGE_FACES[a]) & set(_EDGE_FACES[b])) for b in range(12)]
          for a in range(12)]


def _share_face(e0: int, e1: int) -> bool:
    """Whether two edges lie on a common face (interior vertices, ids >= 12,
    lie on none)."""
    return e0 < 12 and e1 < 12 and _SHARE[e0][e1]


# --------------------------------------------------------------------------- symmetries
def _symmetries():
    """Signed permutations of the axes: x'[perm[a]] = x[a] xor flip[a]."""
    rot, refl = [], []
    for perm in itertools.permutations(range(3)):
        parity = np.linalg.det(np.eye(3)[list(perm)])
        for flip in itertools.product((0, 1), repeat=3):
            img = []
            for c in range(8):
                x = CORNERS[c]
                y = [0, 0, 0]
                for a in range(3):
                    y[perm[a]] = int(x[a]) ^ flip[a]
                img.append(_corner(y))
            det = parity * (-1) ** sum(flip)
            (rot if det > 0 else refl).append(img)
    return np.array(rot + refl, dtype=np.int64), np.array([True] * 24 + [False] * 24)


SYMMETRIES, SYMMETRY_IS_ROTATION = _symmetries()
EDGE_PERMUTATIONS = np.array(
    [[_EDGE_OF[frozenset((int(g[a]), int(g[b])))] for a, b in EDGES] for g in SYMMETRIES],
    dtype=np.int64)


def _apply_case(g, case: int) -> int:
    return sum(1 << int(g[c]) for c in range(8) if (case >> c) & 1)


# --------------------------------------------------------------------------- face rule
def case_signs(case: int) -> list[bool]:
    """The eight corner signs of a case (True = positive)."""
    return [bool((case >> c) & 1) for c in range(8)]


def ambiguous_faces(case: int) -> list[int]:
    """The faces of ``case`` whose corners alternate in sign around the face."""
    pos = case_signs(case)
    out = []
    for f in range(6):
        q = [pos[c] for c in FACES[f]]
        if q[0] == q[2] and q[1] == q[3] and q[0] != q[1]:
            out.append(f)
    return out


def _face_segments(case: int, f: int, joined: bool) -> list[tuple[int, int]]:
    """Segments (from_edge, to_edge) on face ``f``: positive corners on the
    left of the walk as seen from outside (rule 2)."""
    pos = case_signs(case)
    q = [pos[c] for c in FACES[f]]
    leaving = [q[m] and not q[(m + 1) % 4] for m in range(4)]
    entering = [q[(m + 1) % 4] and not q[m] for m in range(4)]
    segs = []
    step = 1 if joined else -1
    for m in range(4):
        if leaving[m]:
            n = (m + step) % 4
            while not entering[n]:
                n = (n + step) % 4
            segs.append((int(FACE_EDGES[f, m]), int(FACE_EDGES[f, n])))
    return segs


def _sphere_regions(case: int, joined_faces) -> list[int]:
    """Region label (lowest corner) of each corner on the cube's surface."""
    pos = case_signs(case)
    uf = list(range(8))
    for a, b in EDGES:
        if pos[a] == pos[b]:
            _union_find.py.union(uf, int(a), int(b))
    for f in ambiguous_faces(case):
        q = [int(c) for c in FACES[f]]
        p_diag = (q[0], q[2]) if pos[q[0]] else (q[1], q[3])
        n_diag = (q[1], q[3]) if pos[q[0]] else (q[0], q[2])
        _union_find.py.union(uf, *(p_diag if f in joined_faces else n_diag))
    return [_union_find.py.find(uf, c) for c in range(8)]


def _cycles(case: int, joined_faces) -> list[list[int]]:
    succ = {}
    for f in range(6):
        for a, b in _face_segments(case, f, f in joined_faces):
            assert a not in succ
            succ[a] = b
    cycles, seen = [], set()
    for start in sorted(succ):
        if start in seen:
            continue
        cyc, e = [], start
        while e not in seen:
            seen.add(e)
            cyc.append(e)
            e = succ[e]
        assert e == start
        cycles.append(cyc)
    return cycles


def _positive_end(case: int, e: int) -> int:
    a, b = (int(x) for x in EDGES[e])
    return a if (case >> a) & 1 else b


def _negative_end(case: int, e: int) -> int:
    a, b = (int(x) for x in EDGES[e])
    return b if (case >> a) & 1 else a


# --------------------------------------------------------------------------- triangulation
_POS = {e: tuple(float(x) for x in _MIDPOINTS[e]) for e in range(12)}


def _dist(e0: int, e1: int) -> float:
    a, b = _POS[e0], _POS[e1]
    return ((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + (a[2] - b[2]) ** 2) ** 0.5


def _centroid(edges) -> tuple:
    pts = [_POS[e] for e in edges]
    return tuple(sum(p[k] for p in pts) / len(pts) for k in range(3))


def _disk(cycle: list[int]):
    """Minimum-length triangulation of a cycle without same-face diagonals.

    Triangles follow the cycle's direction; None if there is none.
    """
    n = len(cycle)
    if n == 3:
        return [tuple(cycle)]

    def ok(i, j):
        return (j - i) % n in (1, n - 1) or not _share_face(cycle[i], cycle[j])

    inf = float("inf")
    cost = [[0.0] * n for _ in range(n)]
    split = [[-1] * n for _ in range(n)]
    for length in range(2, n):
        for i in range(n - length):
            j = i + length
            best, arg = inf, -1
            if ok(i, j):
                for m in range(i + 1, j):
                    if not (ok(i, m) and ok(m, j)):
                        continue
                    c = cost[i][m] + cost[m][j]
                    c += (_dist(cycle[i], cycle[m]) if m - i > 1 else 0.0)
                    c += (_dist(cycle[m], cycle[j]) if j - m > 1 else 0.0)
                    if c < best - 1e-12:
                        best, arg = c, m
            cost[i][j], split[i][j] = best, arg
    if cost[0][n - 1] == inf:
        return None
    tris = []

    def emit(i, j):
        if j - i < 2:
            return
        m = split[i][j]
        tris.append((cycle[i], cycle[m], cycle[j]))
        emit(i, m)
        emit(m, j)

    emit(0, n - 1)
    return tris


def _tube(a: list[int], b: list[int]):
    """Minimum-length zipper between two cycles, both traversed forwards,
    without same-face diagonals; None if there is none.

    A zipper is a lattice path from state (0, 0) to (n, m): state (i, j) is
    the diagonal from ``a[i]`` to the ``j``-th vertex of ``b`` walked
    backwards; a step in ``i`` adds the triangle on an edge of ``a``, a step
    in ``j`` one on an edge of ``b``. The path starts with a step in ``i``,
    ends with one in ``j`` and avoids (n, 0), so no diagonal is used twice.
    """
    n, m = len(a), len(b)
    inf = float("inf")
    best = (inf, None)
    for r in range(n):
        aa = [a[(r + i) % n] for i in range(n + 1)]
        for s in range(m):
            bb = [b[(s - j) % m] for j in range(m + 1)]

            def ok(i, j, aa=aa, bb=bb):
                return (i, j) != (n, 0) and not _share_face(aa[i], bb[j])

            if not ok(0, 0) or not ok(1, 0):
                continue
            cost = [[inf] * (m + 1) for _ in range(n + 1)]
            back = [[None] * (m + 1) for _ in range(n + 1)]
            cost[1][0] = _dist(aa[0], bb[0]) + _dist(aa[1], bb[0])
            back[1][0] = (0, 0)
            for i in range(1, n + 1):
                for j in range(m + 1):
                    if cost[i][j] == inf:
                        continue
                    for ni, nj in ((i + 1, j), (i, j + 1)):
                        if ni > n or nj > m or (ni, nj) == (n, m) and nj == j:
                            continue
                        if (ni, nj) != (n, m) and not ok(ni, nj):
                            continue
                        c = cost[i][j] + (0.0 if (ni, nj) == (n, m) else _dist(aa[ni], bb[nj]))
                        if c < cost[ni][nj] - 1e-12:
                            cost[ni][nj], back[ni][nj] = c, (i, j)
            if cost[n][m] < best[0] - 1e-12:
                tris, state = [], (n, m)
                while state != (0, 0):
                    i, j = back[state[0]][state[1]]
                    if state[0] == i + 1:
                        tris.append((aa[i], aa[i + 1], bb[j]))
                    else:
                        tris.append((bb[j + 1], bb[j], aa[i]))
                    state = (i, j)
                best = (cost[n][m], tris[::-1])
    return best[1]


def _tube_around(a: list[int], b: list[int], p: int, q: int):
    """A tube through two interior vertices ``p`` (at the centroid of ``a``)
    and ``q`` (of ``b``): a fan around ``p`` over all edges of ``a`` but one,
    one around ``q`` over all edges of ``b`` but one, and a zipper between
    the two triangles left over."""
    _POS[p], _POS[q] = _centroid(a), _centroid(b)
    n, m = len(a), len(b)
    best = (float("inf"), None)
    for r in range(n):
        aa = [a[(r + i) % n] for i in range(n)]
        for x in range(m):
            bb = [b[(x + j) % m] for j in range(m)]
            mid = _tube([aa[-1], aa[0], p], [bb[-1], bb[0], q])
            if mid is None:
                continue
            c = sum(_dist(t[0], t[1]) + _dist(t[1], t[2]) + _dist(t[2], t[0]) for t in mid)
            if c < best[0] - 1e-12:
                fans = [(aa[i], aa[i + 1], p) for i in range(n - 1)]
                fans += [(bb[j], bb[j + 1], q) for j in range(m - 1)]
                best = (c, fans + mid)
    return best[1]


def surface(case: int, joined_faces=(), merges=(), *, with_centers: bool = False):
    """Triangles of one cube configuration, by rules 1-5.

    Parameters
    ----------
    case : int
        Case index ``0..255``.
    joined_faces : iterable of int
        The ambiguous faces whose positive corners are joined (others are
        separated; faces that are not ambiguous are ignored).
    merges : iterable of (int, int)
        Pairs of corners of the same sign connected through the interior.

    with_centers : bool
        Also return the interior vertices.

    Returns
    -------
    list of (e0, e1, e2) or None
        Vertex triples, oriented towards the negative side: ids 0..11 are
        the edges, ids 12, 13, ... interior vertices. None when the merges
        are impossible for a trilinear function (they would need a piece
        with three or more boundary cycles or make a cell region surround
        another).
    list of list of int
        With ``with_centers``: for each interior vertex, the edges whose
        vertices it is the centroid of.
    """
    joined_faces = set(joined_faces)
    region = _sphere_regions(case, joined_faces)
    uf = list(range(8))
    for c in range(8):
        _union_find.py.union(uf, c, region[c])
    for c0, c1 in merges:
        if bool((case >> c0) & 1) != bool((case >> c1) & 1):
            raise ValueError(f"corners {c0} and {c1} have different signs")
        _union_find.py.union(uf, c0, c1)
    cycles = _cycles(case, joined_faces)
    pieces = {}
    for cyc in cycles:
        key = (_union_find.py.find(uf, _positive_end(case, cyc[0])),
               _union_find.py.find(uf, _negative_end(case, cyc[0])))
        pieces.setdefault(key, []).append(cyc)
    n_regions = len({_union_find.py.find(uf, c) for c in range(8)})
    if n_regions != len(pieces) + 1:
        return None
    tris = []
    centers = []
    for key in sorted(pieces):
        cycs = pieces[key]
        if len(cycs) == 1:
            t = _disk(cycs[0])
            if t is None:
                # a fan around an interior vertex at the cycle's centroid
                p = 12 + len(centers)
                centers.append(sorted(cycs[0]))
                cyc = cycs[0]
                t = [(cyc[i], cyc[(i + 1) % len(cyc)], p) for i in range(len(cyc))]
        elif len(cycs) == 2:
            t = _tube(cycs[0], cycs[1])
            if t is None:
                p = 12 + len(centers)
                t = _tube_around(cycs[0], cycs[1], p, p + 1)
                centers.extend([sorted(cycs[0]), sorted(cycs[1])])
        else:
            return None
        if t is None:
            return None
        tris.extend(t)
    # cycles run with the positive side on the left seen from outside, so the
    # triangles above face the positive side: reverse them (rule 5).
    tris = [(t[0], t[2], t[1]) for t in tris]
    return (tris, centers) if with_centers else tris


# --------------------------------------------------------------------------- classes
def _classes():
    orbit_rep = {}
    for case in range(256):
        images = set()
        for g in SYMMETRIES[:24]:
            img = _apply_case(g, case)
            images.add(img)
            images.add(255 - img)
        orbit_rep[case] = min(images, key=lambda c: (bin(c).count("1"), c))
    bases = sorted(set(orbit_rep.values()), key=lambda c: (bin(c).count("1"), c))
    return orbit_rep, bases


_ORBIT_REP, _BASES = _classes()


def _lorensen_order(bases):
    """Number the classes as Lorensen and Cline, by the distances (1 edge,
    2 face diagonal, 3 body diagonal) between the positive corners of their
    base configuration. Classes 11 and 14 (a path of three edges along the
    three axes) are mirror images of each other with the same distances; they
    are told apart by the lower base index."""
    names = {
        (): 0, (0,): 1, (1,): 2, (2,): 3, (3,): 4,
        (1, 1, 2): 5, (1, 2, 3): 6, (2, 2, 2): 7,
        (1, 1, 1, 1, 2, 2): 8, (1, 1, 1, 2, 2, 2): 9, (1, 1, 2, 2, 3, 3): 10,
        (1, 1, 1, 2, 2, 3): 11, (1, 1, 2, 2, 2, 3): 12, (2, 2, 2, 2, 2, 2): 13,
    }
    number = {}
    for c in sorted(bases):
        pos = [x for x in range(8) if (c >> x) & 1]
        d = tuple(sorted(bin(x ^ y).count("1") for x, y in itertools.combinations(pos, 2)))
        if len(pos) == 1:
            d = (0,)
        n = names[d]
        number[c] = 14 if n == 11 and 11 in number.values() else n
    assert sorted(number.values()) == list(range(15))
    return np.array(sorted(bases, key=lambda c: number[c]), dtype=np.int64)


BASE_CASES = _lorensen_order(_BASES)
_CLASS_NUMBER = {int(c): n for n, c in enumerate(BASE_CASES)}
CLASS_OF_CASE = np.array([_CLASS_NUMBER[_ORBIT_REP[c]] for c in range(256)], dtype=np.int64)
AMBIGUOUS_FACES = np.array([[f in ambiguous_faces(c) for f in range(6)] for c in range(256)],
                           dtype=bool)

# the public tables are constants: a write to one (say, from code under test in the
# same process as a grader's reference) is an error instead of a silent change
for _table in (CORNERS, EDGES, EDGE_AXIS, EDGE_ORIGIN, FACES, FACE_EDGES, EDGE_PERMUTATIONS,
               CLASS_OF_CASE, AMBIGUOUS_FACES):
    read_only(_table, in_place=True)
del _table


def _transport():
    """For each case, (symmetry, complemented) with case = T(base)."""
    out = {}
    for case in range(256):
        base = _ORBIT_REP[case]
        for s in range(24):
            img = _apply_case(SYMMETRIES[s], base)
            if img == case:
                out[case] = (s, False)
                break
            if 255 - img == case:
                out[case] = (s, True)
                break
    return out


_TRANSPORT = _transport()


def lorensen_triangles(case: int) -> list[tuple[int, int, int]]:
    """The classic triangles of ``case``, from its base configuration.

    A rotated base configuration keeps its triangles (every ambiguous face
    separates the positive corners). A complemented one is reversed: for
    the classes of four corners (10, 12 and 13 among the ambiguous ones) the
    base triangles themselves, Lorensen and Cline's rule, which separates the
    *negative* corners and so disagrees with the neighbouring cubes (holes);
    for the classes of fewer corners the base triangulated with its ambiguous
    faces joined, which separates the positive corners again. This is the
    table of ``skimage.measure.marching_cubes(method="lorensen")`` up to the
    choice of diagonals: the same triangle count in every case.
    """
    s, comp = _TRANSPORT[case]
    base = _ORBIT_REP[case]
    if comp and bin(base).count("1") < 4:
        tris = surface(base, ambiguous_faces(base))
    else:
        tris = surface(base)                   # every ambiguous face separated
    perm = EDGE_PERMUTATIONS[s]
    out = [tuple(int(perm[e]) for e in t) for t in tris]
    if comp:
        out = [(t[0], t[2], t[1]) for t in out]
    return out


LORENSEN_TRIANGLES = [lorensen_triangles(c) for c in range(256)]


# --------------------------------------------------------------------------- decisions
def face_joined(values, f: int) -> bool:
    """Asymptotic decider on face ``f`` of a cube with shifted corner values
    ``values - level`` (8 numbers, corner order): True when the positive
    corners are joined, i.e. the bilinear saddle is ``>= level``.

    With the positive diagonal ``(p, q)`` and the negative one ``(r, s)`` the
    saddle is ``>= level`` exactly when ``v_p v_q >= v_r v_s``.
    """
    q = [float(values[c]) for c in FACES[f]]
    if q[0] >= 0:
        return q[0] * q[2] >= q[1] * q[3]
    return q[1] * q[3] >= q[0] * q[2]


# Vertical edges (along axis 2) of the cube in the order they meet a section
# k = t counter-clockwise: (0, 0), (1, 0), (1, 1), (0, 1) in (i, j).
_SECTION = [(0, 1), (4, 5), (6, 7), (2, 3)]


def _interval(w0: float, w1: float, strict: bool):
    """Part of [0, 1] where w0 + (w1 - w0) t is >= 0 (> 0 if strict)."""
    def inside(w):
        return w > 0 if strict else w >= 0
    if inside(w0) and inside(w1):
        return 0.0, 1.0
    if inside(w0):
        return 0.0, w0 / (w0 - w1)
    if inside(w1):
        return w0 / (w0 - w1), 1.0
    return None


def interior_labels(values):
    """Connected components of the positive and negative parts of the cube
    under its trilinear interpolant.

    Parameters
    ----------
    values : (8,) sequence of float
        Corner values minus the level, in corner order.

    Returns
    -------
    (list of 8 int, list of 8 int)
        For each corner, a label of its component of ``{f >= level}`` (for
        positive corners) and of ``{f < level}`` (for negative ones); -1 for
        corners of the other sign.

    Notes
    -----
    Sweep the cube with the sections ``k = t``: on each the interpolant is
    bilinear, and each component of a section's positive part contains a
    corner of the section, i.e. a point of one of the four edges along
    ``k``. So the positive part's components are those of the graph on the
    four ``k`` edges where two edges are joined when at some ``t`` both are
    positive and the section connects them: always for neighbours, and for
    diagonal edges ``(x, z)`` (the others ``(y, w)``) when
    ``x(t) z(t) - y(t) w(t) >= 0`` (the asymptotic decider of the section).
    That quadratic in ``t`` is maximised over the common interval exactly.
    The negative part is the same with the signs reversed and ``>``.
    """
    v = [float(x) for x in values]
    out = []
    for sign, strict in ((1.0, False), (-1.0, True)):
        w = [(sign * v[a], sign * v[b]) for a, b in _SECTION]
        iv = [_interval(w0, w1, strict) for w0, w1 in w]
        uf = list(range(4))
        for x in range(4):
            y = (x + 1) % 4
            if iv[x] and iv[y] and max(iv[x][0], iv[y][0]) <= min(iv[x][1], iv[y][1]):
                _union_find.py.union(uf, x, y)
        for x, z in ((0, 2), (1, 3)):
            if not (iv[x] and iv[z]):
                continue
            lo, hi = max(iv[x][0], iv[z][0]), min(iv[x][1], iv[z][1])
            if lo > hi:
                continue
            y, ww = (x + 1) % 4, (x + 3) % 4
            X0, dX = w[x][0], w[x][1] - w[x][0]
            Z0, dZ = w[z][0], w[z][1] - w[z][0]
            Y0, dY = w[y][0], w[y][1] - w[y][0]
            W0, dW = w[ww][0], w[ww][1] - w[ww][0]
            q0 = X0 * Z0 - Y0 * W0
            q1 = X0 * dZ + Z0 * dX - Y0 * dW - W0 * dY
            q2 = dX * dZ - dY * dW
            ts = [lo, hi]
            if q2 < 0:
                t = -q1 / (2 * q2)
                if lo < t < hi:
                    ts.append(t)
            best = max(q0 + q1 * t + q2 * t * t for t in ts)
            if (best > 0) if strict else (best >= 0):
                _union_find.py.union(uf, x, z)
        labels = [-1] * 8
        for x, (a, b) in enumerate(_SECTION):
            for c in (a, b):
                if (v[c] >= 0) == (sign > 0):
                    labels[c] = _union_find.py.find(uf, x)
        out.append(labels)
    return out[0], out[1]


# --------------------------------------------------------------------------- flat tables
def _candidates(case: int, joined_faces) -> list[tuple[int, int]]:
    """Pairs of lowest corners of same-sign sphere regions: the interior
    connections that could change the surface."""
    region = _sphere_regions(case, joined_faces)
    reps = sorted(set(region))
    pos = case_signs(case)
    return [(a, b) for a, b in itertools.combinations(reps, 2) if pos[a] == pos[b]]


def _build_flat():
    """Flat arrays for the kernels.

    Configurations 0..255 are the classic cases. For the other methods,
    ``sub = SUB_BASE[case] + face_bits`` (bit ``l`` of ``face_bits`` set when
    the ``l``-th ambiguous face of the case is joined), then
    ``config = CFG_BASE[sub] + mask`` where bit ``m`` of ``mask`` is set when
    candidate pair ``m`` of the sub-entry is connected through the interior.
    An impossible mask gets the triangles of mask 0. Interior vertex ``l``
    of a configuration is the centroid of the edge vertices in bit mask
    ``center_edges[config, l]``.
    """
    entries = [(list(LORENSEN_TRIANGLES[c]), []) for c in range(256)]
    amb = np.full((256, 6), -1, dtype=np.int8)
    n_amb = np.zeros(256, dtype=np.int8)
    sub_base = np.zeros(257, dtype=np.int64)
    subs = []
    for case in range(256):
        faces = ambiguous_faces(case)
        amb[case, :len(faces)] = faces
        n_amb[case] = len(faces)
        sub_base[case] = len(subs)
        for bits in range(1 << len(faces)):
            joined = {f for m, f in enumerate(faces) if (bits >> m) & 1}
            subs.append((case, joined))
    sub_base[256] = len(subs)
    n_sub = len(subs)
    cfg_base = np.zeros(n_sub + 1, dtype=np.int64)
    cand = []
    n_cand = np.zeros(n_sub, dtype=np.int8)
    cand_start = np.zeros(n_sub + 1, dtype=np.int64)
    realizable = [True] * 256
    for s, (case, joined) in enumerate(subs):
        cfg_base[s] = len(entries)
        pairs = _candidates(case, joined)
        n_cand[s] = len(pairs)
        cand_start[s] = len(cand)
        cand.extend(pairs)
        base = surface(case, joined, with_centers=True)
        for mask in range(1 << len(pairs)):
            merges = [p for m, p in enumerate(pairs) if (mask >> m) & 1]
            got = surface(case, joined, merges, with_centers=True) if merges else base
            realizable.append(got is not None)
            entries.append(base if got is None else got)
    cfg_base[n_sub] = len(entries)
    cand_start[n_sub] = len(cand)
    counts = np.array([len(t) for t, _ in entries], dtype=np.int64)
    start = np.zeros(len(entries) + 1, dtype=np.int64)
    np.cumsum(counts, out=start[1:])
    tris = np.array([e for t, _ in entries for tri in t for e in tri],
                    dtype=np.int8).reshape(-1, 3)
    max_centers = max(len(c) for _, c in entries)
    n_centers = np.array([len(c) for _, c in entries], dtype=np.int8)
    center_edges = np.zeros((len(entries), max_centers), dtype=np.int16)
    for k, (_, cs) in enumerate(entries):
        for m, edges in enumerate(cs):
            center_edges[k, m] = sum(1 << e for e in edges)
    cand_arr = np.array(cand, dtype=np.int8).reshape(-1, 2)
    needs_values = np.array([n_amb[c] > 0 or n_cand[sub_base[c]] > 0 for c in range(256)])
    return dict(needs_values=needs_values, amb=amb, n_amb=n_amb, sub_base=sub_base,
                cfg_base=cfg_base, n_cand=n_cand,
                cand_start=cand_start, cand=cand_arr, tri_start=start, tri_count=counts,
                tris=tris, n_centers=n_centers, center_edges=center_edges,
                realizable=np.array(realizable))


#: The flat tables, built or read once per process (:func:`flat_tables`).
_FLAT = {}
_FLAT_NAMES = ("needs_values", "amb", "n_amb", "sub_base", "cfg_base", "n_cand", "cand_start",
               "cand", "tri_start", "tri_count", "tris", "n_centers", "center_edges",
               "realizable")


def flat_tables() -> dict:
    """The flat tables of :func:`_build_flat`, as read-only arrays, kept for the process.

    The derivation runs in Python over every configuration, slow next to a
    small contour, so the first process that needs the tables stores them as
    ``__pycache__/mc_flat_<hash>.npz`` next to this module (``<hash>``: of
    this module's source, so an edited module never reads stale tables);
    later processes load that file. Any problem with the file (missing,
    unreadable, read-only directory, foreign content) falls back to the
    derivation.
    """
    if _FLAT:
        return _FLAT
    import hashlib
    import os

    tables = None
    path = None
    try:
        with open(__file__, "rb") as f:
            key = hashlib.sha256(f.read()).hexdigest()[:20]
        path = os.path.join(os.path.dirname(__file__), "__pycache__", f"mc_flat_{key}.npz")
        with np.load(path, allow_pickle=False) as z:
            tables = {name: z[name] for name in z.files}
    except Exception:                    # noqa: BLE001 - any failure: build them
        tables = None
    if tables is None or set(tables) != set(_FLAT_NAMES):
        tables = _build_flat()
        if path is not None:
            tmp = f"{path}.{os.getpid()}.tmp"
            try:
                os.makedirs(os.path.dirname(path), exist_ok=True)
                with open(tmp, "wb") as f:
                    np.savez(f, **tables)
                os.replace(tmp, path)    # atomic: readers never see half a file
            except OSError:
                try:
                    os.remove(tmp)
                except OSError:
                    pass
    for arr in tables.values():
        read_only(arr, in_place=True)
    _FLAT.update(tables)
    return _FLAT


def cell_config(values, method: str) -> int:
    """Configuration index (into the flat table) of one cube.

    ``values`` are the 8 corner values minus the level; ``method`` is
    ``"lorensen"``, ``"asymptotic"`` or ``"topological"``.
    """
    F = flat_tables()
    case = sum(1 << c for c in range(8) if values[c] >= 0)
    if method == "lorensen":
        return case
    bits = 0
    for m in range(F["n_amb"][case]):
        if face_joined(values, int(F["amb"][case, m])):
            bits |= 1 << m
    sub = int(F["sub_base"][case]) + bits
    mask = 0
    if method == "topological" and F["n_cand"][sub]:
        pos, neg = interior_labels(values)
        s0 = int(F["cand_start"][sub])
        for m in range(int(F["n_cand"][sub])):
            a, b = (int(x) for x in F["cand"][s0 + m])
            lab = pos if values[a] >= 0 else neg
            if lab[a] == lab[b]:
                mask |= 1 << m
    return int(F["cfg_base"][sub]) + mask


def config_triangles(config: int) -> list[tuple[int, int, int]]:
    """Vertex triples of a configuration of the flat table (0..11 edges,
    12.. interior vertices)."""
    F = flat_tables()
    s, n = int(F["tri_start"][config]), int(F["tri_count"][config])
    return [tuple(int(e) for e in t) for t in F["tris"][s:s + n]]
