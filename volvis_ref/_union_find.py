"""The package's one union-find (disjoint sets over ``0 .. n-1``), for kernels and Python alike.

``find`` and ``union`` are inlined into the kernels that call them (no call
in a hot loop). A forest in an int64 array ``parent``: ``parent[x] == x`` at a root. Path
halving on every find; a union keeps the lower root, so each set's
representative is its lowest element whatever order the unions come in.
Python code (the marching-cubes table derivation, multi-view alignment)
calls the same functions through :func:`py`.
"""

from __future__ import annotations

import types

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


def _interpreted(fn, **callees):
    """``fn``'s own code run by the interpreter, calling the interpreted ``callees``."""
    code = fn.py_func
    scope = dict(code.__globals__, **callees)
    return types.FunctionType(code.__code__, scope, code.__name__, code.__defaults__)


_py_union = _interpreted(union, find=find.py_func)

#: The same functions run by the Python interpreter (no compile), for import-time
#: code; they take a list or an array for ``parent``.
py = types.SimpleNamespace(find=find.py_func, union=_py_union,
                           components=_interpreted(components, find=find.py_func,
                                                   union=_py_union))
