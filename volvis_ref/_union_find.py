"""The package's one union-find (disjoint sets over ``0 .. n-1``), for kernels and Python alike.

``find`` and ``union`` are inlined into the kernels that call them (no call
in a hot loop). A forest in an int64 array ``parent``: ``parent[x] == x`` at a root. Path
halving on every find; a union keeps the lower root, so each set's
representative is its lowest element whatever order the unions come in.
Python code (the marching-cubes table derivation, multi-view alignment)
calls the same functions through :func:`py`.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._jit import inline_kernel, kernel

__all__ = ["find", "union", "components", "py"]


@inline_kernel
def find(parent, x):
    """The root of ``x``'s set (halving the path on the way)."""
    while parent[x] != x:
        parent[x] = parent[parent[x]]
        x = parent[x]
    return x


@inline_kernel
def union(parent, a, b):
    """Join the sets of ``a`` and ``b`` under the lower of their roots; True if they were apart."""
    a = find(parent, a)
    b = find(parent, b)
    if a < b:
        parent[b] = a
    elif b < a:
        parent[a] = b
    return a != b


@kernel
def components(n, a, b):
    """Connected components of the graph on nodes ``0 .. n-1`` with edges ``(a[e], b[e])``.

    Returns ``(n_components, label)``: ``label`` (n,) int64 numbers the
    components in the order of their lowest node.
    """
    parent = np.arange(n)
    for e in range(a.shape[0]):
        union(parent, a[e], b[e])
    label = np.empty(n, dtype=np.int64)
    n_labels = 0
    for v in range(n):
        r = find(parent, v)
        if r == v:
            label[v] = n_labels
            n_labels += 1
        else:
            label[v] = label[r]
    return n_labels, label


class py:  # noqa: N801 - a namespace of the plain-Python twins
    """The same functions run by the Python interpreter (no compile), for import-time code."""

    find = staticmethod(find.py_func)
    union = staticmethod(union.py_func)
    components = staticmethod(components.py_func)
