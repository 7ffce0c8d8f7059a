"""Multi-view alignment: absolute poses from pairwise registrations, with a loop check.

A set of views is registered pairwise; each registration is an edge of the
*view graph*. Composing transforms along a spanning tree gives every view's
pose, but a single wrong edge in the tree misplaces a whole branch. Around a
cycle of the graph the composed transforms must give the identity, so a cycle
whose composition is far from it contains a wrong edge; an edge on an
inconsistent cycle and on no consistent one is removed before the tree is
built (Zach, Klopschitz & Pollefeys 2010).

Conventions
-----------
``pairwise[(i, j)] = T_ij`` maps points of view ``i`` into view ``j``'s
frame (the result of registering source ``i`` onto target ``j``). A pose
``P_i`` maps view ``i`` into the frame of the root view, so ``P_root = I``
and ``P_i = P_j @ T_ij``.
"""

from __future__ import annotations

import math
import numbers
import warnings
from dataclasses import dataclass

import numpy as np

from volvis_ref import _union_find
from volvis_ref._validate import as_int, as_scalar, describe
from volvis_ref.registration.rigid import _project_rotation, as_transform

__all__ = ["PairResult", "CycleError", "AlignResult", "align_views", "cycle_errors",
           "spanning_tree"]


@dataclass(frozen=True)
class PairResult:
    """One pairwise registration: ``transform`` maps view i into view j.

    A higher ``score`` is better.
    """

    transform: np.ndarray
    score: float


@dataclass(frozen=True)
class CycleError:
    """How far the transforms around one cycle of the view graph are from composing to I.

    Attributes
    ----------
    views : tuple of int
        The cycle ``v0 -> v1 -> ... -> v0``, starting at its smallest view.
    edges : tuple of (int, int)
        The keys of ``pairwise`` it uses, in order.
    rotation : float
        Angle (degrees) of the composed transform.
    translation : float
        Length of its translation.
    """

    views: tuple
    edges: tuple
    rotation: float
    translation: float


@dataclass(frozen=True)
class AlignResult:
    """What :func:`align_views` found.

    Attributes
    ----------
    poses : (n_views, 4, 4) float64
        ``P_i`` maps view ``i`` into the root's frame; NaN for views the kept
        edges do not connect to the root.
    tree : tuple of (int, int)
        The spanning-tree edges (keys of ``pairwise``).
    removed : tuple of (int, int)
        Edges dropped by the cycle check.
    cycles : tuple of CycleError
        Every cycle checked (empty without ``check_cycles``).
    inconsistent : tuple of CycleError
        The cycles above the thresholds.
    """

    poses: np.ndarray
    tree: tuple
    removed: tuple
    cycles: tuple
    inconsistent: tuple


def _as_pairwise(pairwise) -> dict:
    if not isinstance(pairwise, dict) or not pairwise:
        raise TypeError(f"pairwise must be a non-empty dict {{(i, j): (T_ij, score)}}, got "
                        f"{describe(pairwise)}")
    out = {}
    for key, value in pairwise.items():
        if (not isinstance(key, tuple) or len(key) != 2
                or not all(isinstance(v, numbers.Integral) and not isinstance(v, bool)
                           for v in key)):
            raise TypeError(f"pairwise keys must be pairs of view indices (i, j), got {key!r}")
        i, j = int(key[0]), int(key[1])
        if i < 0 or j < 0 or i == j:
            raise ValueError(f"pairwise key {key!r} must be two different non-negative views")
        if (j, i) in out:
            raise ValueError(f"pairwise has both ({i}, {j}) and ({j}, {i}); give one edge per pair")
        if hasattr(value, "transform"):
            transform = value.transform
            score = getattr(value, "score", getattr(value, "fitness", None))
        elif isinstance(value, tuple) and len(value) == 2:
            transform, score = value
        else:
            raise TypeError(f"pairwise[{key!r}] must be (T_ij, score) or a PairResult, got "
                            f"{describe(value)}")
        t = as_transform(transform, name=f"pairwise[{key!r}] transform")
        s = as_scalar(score, name=f"pairwise[{key!r}] score")
        out[(i, j)] = (t, s)
    return out


def _inverse(t: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = t[:3, :3].T
    out[:3, 3] = -t[:3, :3].T @ t[:3, 3]
    return out


def _step(edges: dict, a: int, b: int) -> np.ndarray:
    """The transform from view ``a``'s frame into view ``b``'s along the edge between them."""
    if (a, b) in edges:
        return edges[(a, b)][0]
    return _inverse(edges[(b, a)][0])


def _key(edges: dict, a: int, b: int) -> tuple:
    return (a, b) if (a, b) in edges else (b, a)


def _adjacency(edges: dict) -> dict:
    adj: dict = {}
    for i, j in edges:
        adj.setdefault(i, set()).add(j)
        adj.setdefault(j, set()).add(i)
    return {v: sorted(n) for v, n in adj.items()}


def spanning_tree(pairwise) -> list:
    """The maximum spanning forest of the view graph by score (Kruskal).

    Ties are broken by the edge key, so the tree is unique.

    Parameters
    ----------
    pairwise : dict {(i, j): (T_ij, score) or PairResult}

    Returns
    -------
    list of (int, int)
        Keys of ``pairwise``, by decreasing score.
    """
    return _max_spanning_tree(_as_pairwise(pairwise))


def _max_spanning_tree(edges: dict) -> list:
    """Kruskal on ``{(i, j): (T_ij, score)}``: edges by decreasing score, then by key."""
    views = sorted({v for key in edges for v in key})
    number = {v: k for k, v in enumerate(views)}
    parent = np.arange(len(views))
    tree = []
    for i, j in sorted(edges, key=lambda key: (-edges[key][1], key)):
        if _union_find.py.union(parent, number[i], number[j]):
            tree.append((i, j))
    return tree


def _canonical(cycle: list) -> tuple:
    k = cycle.index(min(cycle))
    c = cycle[k:] + cycle[:k]
    if c[1] > c[-1]:
        c = [c[0]] + c[1:][::-1]
    return tuple(c)


def _short_cycles(adj: dict, max_length: int) -> set:
    """All simple cycles of 3 to ``max_length`` views (each once, canonical)."""
    found = set()
    for start in sorted(adj):
        stack = [(start, [start])]
        while stack:
            v, path = stack.pop()
            for w in adj[v]:
                if w == start and len(path) >= 3:
                    found.add(_canonical(path))
                elif w > start and w not in path and len(path) < max_length:
                    stack.append((w, path + [w]))
    return found


def _fundamental_cycles(edges: dict, tree: list) -> set:
    """The cycle each non-tree edge closes with the tree path between its ends."""
    tree_adj = _adjacency({e: None for e in tree})
    found = set()
    tree_set = set(tree)
    for i, j in edges:
        if (i, j) in tree_set:
            continue
        # Path from j to i in the tree (BFS), then the edge i -> j closes it.
        prev = {j: None}
        queue = [j]
        while queue and i not in prev:
            v = queue.pop(0)
            for w in tree_adj.get(v, ()):
                if w not in prev:
                    prev[w] = v
                    queue.append(w)
        if i not in prev:
            continue
        path = [i]
        while prev[path[-1]] is not None:
            path.append(prev[path[-1]])
        found.add(_canonical(path))
    return found


def _cycle_error(edges: dict, views: tuple) -> CycleError:
    total = np.eye(4)
    keys = []
    for a, b in zip(views, views[1:] + views[:1]):
        total = _step(edges, a, b) @ total
        keys.append(_key(edges, a, b))
    c = (np.trace(total[:3, :3]) - 1.0) / 2.0
    angle = math.degrees(math.acos(min(1.0, max(-1.0, c))))
    return CycleError(views=tuple(views), edges=tuple(keys), rotation=angle,
                      translation=float(np.linalg.norm(total[:3, 3])))


def _cycles(edges: dict, max_length: int) -> list:
    cycles = _short_cycles(_adjacency(edges), max_length)
    cycles |= _fundamental_cycles(edges, _max_spanning_tree(edges))
    return [_cycle_error(edges, c) for c in sorted(cycles, key=lambda c: (len(c), c))]


def cycle_errors(pairwise, *, max_length: int = 4) -> list:
    """Compose the pairwise transforms around the cycles of the view graph.

    The cycles checked are every simple cycle of 3 to ``max_length`` views
    plus the fundamental cycles of the maximum spanning tree (one per edge
    outside the tree, so every edge that lies on any cycle is checked even
    when its shortest cycle is long). Around a cycle
    ``v0 -> v1 -> ... -> v0`` the composition
    ``T_{v_{k-1} v0} ... T_{v1 v2} T_{v0 v1}`` (an edge walked backwards uses
    its inverse) is the identity for exact registrations; its rotation angle
    and translation length measure the inconsistency.

    Parameters
    ----------
    pairwise : dict {(i, j): (T_ij, score) or PairResult}
        ``T_ij`` (4, 4) maps view ``i`` into view ``j``'s frame.
    max_length : int
        Longest cycle enumerated exhaustively, >= 3.

    Returns
    -------
    list of CycleError
        Sorted by length, then views.

    References
    ----------
    Zach, C., Klopschitz, M., Pollefeys, M. "Disambiguating visual relations
    using loop constraints", *CVPR* 2010, 1426-1433,
    DOI 10.1109/CVPR.2010.5539801.
    """
    edges = _as_pairwise(pairwise)
    max_length = as_int(max_length, name="max_length", low=3)
    return _cycles(edges, max_length)


def _average_poses(poses: dict, edges: dict, root: int, iterations: int) -> dict:
    """Gauss-Seidel sweeps: each pose becomes the score-weighted mean of its neighbours' votes."""
    adj = _adjacency(edges)
    for _ in range(iterations):
        for v in sorted(poses):
            if v == root:
                continue
            rot = np.zeros((3, 3))
            tr = np.zeros(3)
            wsum = 0.0
            for u in adj.get(v, ()):
                if u not in poses:
                    continue
                vote = poses[u] @ _step(edges, v, u)  # P_v = P_u T_vu
                w = max(edges[_key(edges, u, v)][1], 1e-12)
                rot += w * vote[:3, :3]
                tr += w * vote[:3, 3]
                wsum += w
            if wsum > 0:
                new = np.eye(4)
                new[:3, :3] = _project_rotation(rot / wsum)
                new[:3, 3] = tr / wsum
                poses[v] = new
    return poses


def align_views(pairwise, *, root: int = 0, check_cycles: bool = True, n_views: int | None = None,
                max_rotation: float = 2.0, max_translation: float | None = None,
                max_length: int = 4, refine_iterations: int = 0) -> AlignResult:
    """Absolute poses of every view from pairwise registrations.

    1. With ``check_cycles``, :func:`cycle_errors` composes the transforms
       around the graph's cycles; a cycle is inconsistent when its rotation
       exceeds ``max_rotation`` degrees or its translation exceeds
       ``max_translation``. Every edge that lies on at least one inconsistent
       cycle and on no consistent cycle is removed (an edge on no cycle at
       all cannot be checked and is kept).
    2. The maximum spanning tree of the remaining edges by score (Kruskal,
       ties by edge key) is walked from ``root``: ``P_j = P_i @ inv(T_ij)``
       for a tree edge ``(i, j)`` reached from ``i``, ``P_i = P_j @ T_ij``
       from ``j``.
    3. Optionally, ``refine_iterations`` sweeps of pose averaging over all
       remaining edges (each non-root pose replaced by the score-weighted
       average of what its neighbours predict, the rotation projected back
       onto SO(3)) spread the loop-closure error over the cycles.

    Parameters
    ----------
    pairwise : dict {(i, j): (T_ij, score) or PairResult}
        ``T_ij`` (4, 4) rigid, maps view ``i`` into view ``j``'s frame; ``score``
        (higher is better: fitness, inlier count) ranks the edges. At most one
        of ``(i, j)`` and ``(j, i)``. Objects with ``transform`` and ``score``
        or ``fitness`` attributes (:class:`PairResult`, an ``IcpResult``, a
        ``RansacResult``) are accepted as values.
    root : int
        The view whose frame is the common frame.
    check_cycles : bool
    n_views : int, optional
        Number of views (default: the largest index in ``pairwise`` plus one).
    max_rotation : float
        Degrees, > 0.
    max_translation : float, optional
        > 0. Default: what a rotation of ``max_rotation`` displaces at the
        median edge translation length, ``radians(max_rotation) * median |t_ij|``.
    max_length : int
        See :func:`cycle_errors`.
    refine_iterations : int
        Pose-averaging sweeps, >= 0.

    Returns
    -------
    AlignResult

    Warns
    -----
    UserWarning
        When some views are not connected to the root (their poses are NaN).

    References
    ----------
    Huber, D. *Automatic Three-dimensional Modeling from Reality*, PhD thesis,
    CMU-RI-TR-02-35, Carnegie Mellon University, 2002 (spanning-tree
    alignment).
    Zach, C., Klopschitz, M., Pollefeys, M. (2010), DOI 10.1109/CVPR.2010.5539801.
    """
    edges = _as_pairwise(pairwise)
    largest = max(max(k) for k in edges)
    n = largest + 1 if n_views is None else as_int(n_views, name="n_views", low=largest + 1)
    root = as_int(root, name="root", low=0, high=n - 1)
    if not isinstance(check_cycles, (bool, np.bool_)):
        raise TypeError(f"check_cycles must be True or False, got {describe(check_cycles)}")
    max_rotation = as_scalar(max_rotation, name="max_rotation", positive=True)
    if max_translation is None:
        lengths = [np.linalg.norm(t[:3, 3]) for t, _ in edges.values()]
        max_translation = math.radians(max_rotation) * float(np.median(lengths))
        max_translation = max_translation if max_translation > 0 else math.inf
    else:
        max_translation = as_scalar(max_translation, name="max_translation", positive=True)
    max_length = as_int(max_length, name="max_length", low=3)
    refine_iterations = as_int(refine_iterations, name="refine_iterations", low=0)

    cycles, bad, removed = [], [], []
    kept = dict(edges)
    if check_cycles:
        cycles = _cycles(edges, max_length)
        good_count = {e: 0 for e in edges}
        bad_count = {e: 0 for e in edges}
        for c in cycles:
            ok = c.rotation <= max_rotation and c.translation <= max_translation
            if not ok:
                bad.append(c)
            for e in c.edges:
                (good_count if ok else bad_count)[e] += 1
        removed = [e for e in sorted(edges) if bad_count[e] > 0 and good_count[e] == 0]
        for e in removed:
            del kept[e]

    tree = _max_spanning_tree(kept)
    tree_adj = _adjacency({e: None for e in tree})
    poses = {root: np.eye(4)}
    queue = [root]
    while queue:
        v = queue.pop(0)
        for w in tree_adj.get(v, ()):
            if w not in poses:
                poses[w] = poses[v] @ _step(kept, w, v)  # P_w = P_v T_wv
                queue.append(w)
    if refine_iterations:
        poses = _average_poses(poses, kept, root, refine_iterations)
    out = np.full((n, 4, 4), np.nan)
    for v, p in poses.items():
        out[v] = p
    missing = sorted(set(range(n)) - set(poses))
    if missing:
        warnings.warn(f"views {missing} are not connected to the root view {root} by the kept "
                      "edges; their poses are NaN", UserWarning, stacklevel=2)
    return AlignResult(poses=out, tree=tuple(tree), removed=tuple(removed), cycles=tuple(cycles),
                       inconsistent=tuple(bad))
