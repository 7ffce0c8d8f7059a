"""Case tables of marching squares, derived from the sign and edge rules.

Nothing here is typed in by hand: the table is computed at import from the
geometry of the unit square, so the rules below are the whole definition.

Unit square
-----------
Corners, as offsets ``(di, dj)`` from the cell's lower corner ``(i, j)``, and
their bits in the case index::

    corner 0 (0, 0)  bit 0        j
    corner 1 (1, 0)  bit 1        ^  3 ---e2--- 2
    corner 2 (1, 1)  bit 2        |  |          |
    corner 3 (0, 1)  bit 3        | e3         e1
                                  |  |          |
                                  |  0 ---e0--- 1
                                  +-------------> i

``case = sum(positive[c] << c)``, where a corner is *positive* when its value
is ``>= level``. Edge ``e`` joins corners ``e`` and ``(e + 1) % 4``; walking
the edges in the order e0, e1, e2, e3 goes once around the square
counter-clockwise in the ``(i, j)`` plane drawn with ``i`` to the right and
``j`` up.

Rules
-----
1. An edge is *bipolar* when its two corners have different signs; the
   isoline has one vertex on each bipolar edge and none elsewhere.
2. Walking counter-clockwise, a bipolar edge either *leaves* the positive
   region (positive corner first) or *enters* it. Leaving and entering edges
   alternate, so a case has 0, 2 or 4 bipolar edges.
3. Every segment runs from a leaving edge to an entering edge, so the
   positive side is on the left of the walking direction (with ``i`` to the
   right and ``j`` up; see :func:`volvis_ref.contour.marching_squares`).
4. With two bipolar edges there is one segment. With four (the two *saddle*
   cases 5 and 10) the positive corners are either *separated* (each leaving
   edge pairs with the entering edge just before it, cutting off each
   positive corner) or *joined* (each leaving edge pairs with the entering
   edge just after it, cutting off each negative corner).

Attributes
----------
CORNERS : (4, 2) int64
    Corner offsets ``(di, dj)``.
EDGES : (4, 2) int64
    The two corners of each cell edge.
EDGE_AXIS : (4,) int64
    Axis along which each edge runs (0 for e0 and e2, 1 for e1 and e3).
EDGE_ORIGIN : (4, 2) int64
    Offset of each edge's lower-index endpoint from the cell's corner 0; the
    vertex on an edge is interpolated from that endpoint towards the other.
SEGMENTS : (16, 2, 2, 2) int8
    ``SEGMENTS[case, joined, s] = (from_edge, to_edge)`` of segment ``s``
    (``-1`` where a case has fewer segments); ``joined`` is 1 when the
    positive corners of a saddle case are connected. Both halves are equal
    for the 14 unambiguous cases.
N_SEGMENTS : (16,) int8
    Segments per case (0, 1 or 2).
BIPOLAR : (16, 4) bool
    Which edges are bipolar in each case.
AMBIGUOUS : tuple of int
    The saddle cases ``(5, 10)``.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._validate import read_only

__all__ = [
    "CORNERS",
    "EDGES",
    "EDGE_AXIS",
    "EDGE_ORIGIN",
    "SEGMENTS",
    "N_SEGMENTS",
    "BIPOLAR",
    "AMBIGUOUS",
    "case_index",
    "case_indices",
    "derive_segments",
]

CORNERS = np.array([(0, 0), (1, 0), (1, 1), (0, 1)], dtype=np.int64)
EDGES = np.array([(c, (c + 1) % 4) for c in range(4)], dtype=np.int64)


def _edge_axis(e: int) -> int:
    a, b = EDGES[e]
    return int(np.flatnonzero(CORNERS[a] != CORNERS[b])[0])


EDGE_AXIS = np.array([_edge_axis(e) for e in range(4)], dtype=np.int64)
EDGE_ORIGIN = np.array([np.minimum(CORNERS[a], CORNERS[b]) for a, b in EDGES], dtype=np.int64)
for _table in (CORNERS, EDGES, EDGE_AXIS, EDGE_ORIGIN):   # constants: a write is an error
    read_only(_table, in_place=True)
del _table


def case_index(positive) -> int:
    """Case index of four corner signs given in corner order 0..3."""
    return int(sum(int(bool(p)) << c for c, p in enumerate(positive)))


def case_indices(image, level) -> np.ndarray:
    """Case index of every cell of a 2D field.

    Parameters
    ----------
    image : (ni, nj) array_like of float
        At least 2 x 2. NaN compares as negative.
    level : float

    Returns
    -------
    (ni - 1, nj - 1) int64 ndarray
        ``case[i, j] = sum(positive[corner c] << c)`` with the corners of
        cell ``(i, j)`` in the order ``(i, j)``, ``(i + 1, j)``,
        ``(i + 1, j + 1)``, ``(i, j + 1)`` and positive meaning ``>= level``.
    """
    from volvis_ref._validate import as_image, as_scalar

    f = as_image(image, name="image")
    level = as_scalar(level, name="level")
    pos = (f >= level).astype(np.int64)
    out = np.zeros((f.shape[0] - 1, f.shape[1] - 1), dtype=np.int64)
    for c, (di, dj) in enumerate(CORNERS):
        out |= pos[di:di + f.shape[0] - 1, dj:dj + f.shape[1] - 1] << c
    return out


def _signs(case: int) -> list[bool]:
    return [bool((case >> c) & 1) for c in range(4)]


def derive_segments(case: int, joined: bool) -> list[tuple[int, int]]:
    """Segments ``(from_edge, to_edge)`` of one case, by rules 1-4 above.

    Parameters
    ----------
    case : int
        Case index in ``0..15``.
    joined : bool
        For the saddle cases, whether the positive corners are connected.
        Ignored for the other cases.

    Returns
    -------
    list of (int, int)
        Segments in increasing order of their leaving edge.
    """
    pos = _signs(case)
    leaving = [pos[a] and not pos[b] for a, b in EDGES]
    entering = [pos[b] and not pos[a] for a, b in EDGES]
    segments = []
    for e in range(4):
        if not leaving[e]:
            continue
        step = 1 if joined else -1
        f = (e + step) % 4
        while not entering[f]:
            f = (f + step) % 4
        segments.append((e, f))
    return segments


def _build():
    segments = np.full((16, 2, 2, 2), -1, dtype=np.int8)
    counts = np.zeros(16, dtype=np.int8)
    bipolar = np.zeros((16, 4), dtype=bool)
    for case in range(16):
        pos = _signs(case)
        bipolar[case] = [pos[a] != pos[b] for a, b in EDGES]
        for joined in (0, 1):
            segs = derive_segments(case, bool(joined))
            for s, pair in enumerate(segs):
                segments[case, joined, s] = pair
            counts[case] = len(segs)
    ambiguous = tuple(c for c in range(16)
                      if not np.array_equal(segments[c, 0], segments[c, 1]))
    for arr in (segments, counts, bipolar):
        read_only(arr, in_place=True)
    return segments, counts, bipolar, ambiguous


SEGMENTS, N_SEGMENTS, BIPOLAR, AMBIGUOUS = _build()
