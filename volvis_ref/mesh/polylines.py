"""Polylines: open and closed lines of points in 2D or 3D, as marching squares returns them.

A closed line ends on its first point (the point is repeated), so its
segments include the closing one.
"""

from __future__ import annotations

import numbers
from collections.abc import Iterator, Sequence

import numpy as np

from volvis_ref._validate import as_int, as_points, describe, read_only

__all__ = ["Polylines"]


class Polylines:
    """A set of open and closed polylines in 2D or 3D.

    Parameters
    ----------
    lines : sequence of (n_i, d) array_like of float, or Polylines
        Points of each line in physical coordinates (axis order ``[i, j]`` or
        ``[i, j, k]``), all with the same ``d`` in {2, 3}, finite. A closed
        line ends on its first point (the point is repeated).
    closed : bool or sequence of bool, optional
        Which lines are closed. ``None`` (default) infers it: a line with at
        least 3 points whose last point equals its first exactly is closed.
        A line flagged closed whose last point differs from its first gets
        the first point appended.
    dim : int, optional
        ``d``, needed only to build an empty set (default 2 then).

    Notes
    -----
    Open lines need at least 2 points, closed ones at least 3 (the repeated
    point included). Arrays are copied and stored read-only.
    """

    __slots__ = ("_lines", "_closed", "_dim", "_segments")

    def __init__(self, lines, *, closed=None, dim: int | None = None):
        if isinstance(lines, Polylines):
            if closed is None:
                closed = lines.closed
            lines = list(lines)
        if isinstance(lines, np.ndarray) or not isinstance(lines, Sequence) or isinstance(
                lines, (str, bytes)):
            raise TypeError("lines must be a list of (n, d) arrays (wrap a single line in "
                            f"a list), got {describe(lines)}")
        if dim is not None:
            dim = as_int(dim, name="dim", low=2, high=3)
        n_lines = len(lines)
        if closed is None:
            flags = None
        elif isinstance(closed, (bool, np.bool_)):
            flags = np.full(n_lines, bool(closed))
        else:
            flags = np.asarray(closed)
            if flags.dtype != bool or flags.shape != (n_lines,):
                raise ValueError(f"closed must be a bool or {n_lines} bools, "
                                 f"got {describe(closed)}")
        out = []
        closed_out = np.empty(n_lines, dtype=bool)
        for i, line in enumerate(lines):
            name = f"lines[{i}]"
            pts = as_points(line, name=name, min_points=1)
            if pts.shape[1] not in (2, 3):
                raise ValueError(f"{name} must have 2 or 3 columns, got {describe(pts)}")
            if dim is None:
                dim = pts.shape[1]
            elif pts.shape[1] != dim:
                raise ValueError(f"{name} has {pts.shape[1]} columns; the other lines have {dim}")
            ends_on_start = pts.shape[0] >= 2 and bool(np.all(pts[0] == pts[-1]))
            if flags is None:
                is_closed = ends_on_start and pts.shape[0] >= 3
            else:
                is_closed = bool(flags[i])
                if is_closed and not ends_on_start:
                    pts = np.concatenate([pts, pts[:1]], axis=0)
            need = 3 if is_closed else 2
            if pts.shape[0] < need:
                kind = "a closed" if is_closed else "an open"
                raise ValueError(f"{name} is {kind} line of {pts.shape[0]} point(s); "
                                 f"it needs at least {need}")
            out.append(read_only(np.array(pts, dtype=np.float64, order="C", copy=True)))
            closed_out[i] = is_closed
        self._lines = tuple(out)
        self._closed = read_only(closed_out)
        self._dim = 2 if dim is None else int(dim)
        self._segments = None

    @property
    def closed(self) -> np.ndarray:
        """(k,) bool, read-only: which lines are closed."""
        return self._closed

    @property
    def dim(self) -> int:
        """Number of coordinates per point (2 or 3)."""
        return self._dim

    @property
    def n_points(self) -> int:
        """Total number of stored points (a closed line's repeated end counts)."""
        return int(sum(line.shape[0] for line in self._lines))

    def _offsets(self) -> np.ndarray:
        sizes = np.array([line.shape[0] for line in self._lines], dtype=np.int64)
        return np.concatenate([[0], np.cumsum(sizes)])

    @property
    def segments(self) -> np.ndarray:
        """(s, 2, d) float64, read-only: every segment of every line, in order
        (a closed line's closing segment included)."""
        if self._segments is None:
            if not self._lines:
                seg = np.empty((0, 2, self._dim), dtype=np.float64)
            else:
                pts = np.concatenate(self._lines, axis=0)
                last = self._offsets()[1:] - 1
                starts = np.setdiff1d(np.arange(pts.shape[0] - 1), last[:-1])
                seg = np.stack([pts[starts], pts[starts + 1]], axis=1)
            self._segments = read_only(np.ascontiguousarray(seg))
        return self._segments

    def length(self, *, per_line: bool = False):
        """Total length, or ``(k,)`` float64 lengths of each line if
        ``per_line``."""
        seg = self.segments
        seg_len = np.sqrt(((seg[:, 1] - seg[:, 0]) ** 2).sum(axis=1))
        if not per_line:
            return float(seg_len.sum())
        counts = np.array([line.shape[0] - 1 for line in self._lines], dtype=np.int64)
        line_id = np.repeat(np.arange(len(self._lines)), counts)
        return np.bincount(line_id, weights=seg_len, minlength=len(self._lines))

    def __len__(self) -> int:
        return len(self._lines)

    def __iter__(self) -> Iterator[np.ndarray]:
        return iter(self._lines)

    def __getitem__(self, index):
        if isinstance(index, slice):
            picked = list(range(len(self._lines)))[index]
            return Polylines([self._lines[i] for i in picked],
                             closed=self._closed[picked] if picked else False, dim=self._dim)
        if isinstance(index, (bool, np.bool_)) or not isinstance(index, numbers.Integral):
            raise TypeError(f"index must be an integer or a slice, got {describe(index)}")
        return self._lines[index]

    def __repr__(self) -> str:
        return (f"Polylines({len(self)} lines, {int(self._closed.sum())} closed, "
                f"{self.n_points} points, dim={self._dim})")

    def to_pyvista(self):
        """A ``pyvista.PolyData`` with one polyline cell per line.

        2D points get a third coordinate 0; a closed line's cell reuses its
        first point id at the end instead of storing the point twice.
        """
        import pyvista as pv

        if not self._lines:
            return pv.PolyData()
        points, cells, base = [], [], 0
        for line, is_closed in zip(self._lines, self._closed):
            own = line[:-1] if is_closed else line
            ids = np.arange(base, base + own.shape[0])
            if is_closed:
                ids = np.append(ids, base)
            cells.append(np.concatenate([[ids.shape[0]], ids]))
            points.append(own)
            base += own.shape[0]
        pts = np.concatenate(points, axis=0)
        if self._dim == 2:
            pts = np.column_stack([pts, np.zeros(pts.shape[0])])
        return pv.PolyData(pts, lines=np.concatenate(cells).astype(np.int64))
