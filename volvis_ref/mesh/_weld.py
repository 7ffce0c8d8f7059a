"""Groups of vertices to merge: exactly equal positions, and each group's lowest index.

Shared by :meth:`volvis_ref.mesh.Mesh.weld` and the STL reader of
:mod:`volvis_ref._mesh_io`, which both merge vertices with equal coordinates.
"""

from __future__ import annotations

import numpy as np

__all__ = ["equal_positions", "lowest_index"]


def equal_positions(vertices: np.ndarray) -> np.ndarray:
    """(n,) int64: the group of each row of ``vertices`` (n, 3), n >= 1.

    Rows with exactly equal coordinates share a group; groups are numbered
    in the lexicographic order of their coordinates.
    """
    order = np.lexsort((vertices[:, 2], vertices[:, 1], vertices[:, 0]))
    ordered = vertices[order]
    starts = np.ones(vertices.shape[0], dtype=bool)
    starts[1:] = np.any(ordered[1:] != ordered[:-1], axis=1)
    group = np.empty(vertices.shape[0], dtype=np.int64)
    group[order] = np.cumsum(starts) - 1
    return group


def lowest_index(group: np.ndarray) -> np.ndarray:
    """(g,) int64: the lowest index in each group of ``group`` (n,), numbered ``0 .. g-1``."""
    n = group.shape[0]
    first = np.full(int(group.max()) + 1, n, dtype=np.int64)
    np.minimum.at(first, group, np.arange(n, dtype=np.int64))
    return first
