"""The one place that decides how volvis_ref compiles its kernels.

Every numba kernel in the package is decorated with one of the decorators
below, used bare (``@kernel``, ``@parallel_kernel``), never with options of its
own; a test checks that no other module calls ``numba.njit`` or ``numba.jit``.

Policy
------
cache
    Always on: compiled machine code is stored next to the sources
    (``__pycache__``), so a fresh process loads it instead of compiling. The
    first call in a new environment pays the compile once.
fastmath
    A fixed set of LLVM flags that lets loops vectorise and contract
    multiply-adds but keeps IEEE semantics for NaN and infinity: ``nnan`` and
    ``ninf`` are never set, because kernels test for NaN (masked cells, points
    outside the domain get ``fill_value``) and must see it.
parallel
    Only kernels decorated with ``parallel_kernel`` use ``prange``. Such a
    kernel writes only to output slots that belong to its iteration (one
    output row per point, per-thread buffers followed by a reduction), so its
    result does not depend on the number of threads.
error_model
    ``"numpy"``: division by zero gives inf/NaN like NumPy instead of raising,
    which removes a branch from every division in a hot loop. Kernels that
    divide check their denominators explicitly where it matters.
"""

from __future__ import annotations

import os

import numba

__all__ = ["FASTMATH", "kernel", "parallel_kernel", "exact_kernel", "prange"]

#: LLVM fast-math flags used by every kernel. Never ``nnan`` or ``ninf``.
FASTMATH = frozenset({"nsz", "arcp", "contract", "afn", "reassoc"})

_COMMON = dict(cache=True, nogil=True, error_model="numpy")

#: A serial kernel with the package's fast-math flags.
kernel = numba.njit(fastmath=set(FASTMATH), **_COMMON)

#: A serial kernel with strict IEEE arithmetic (no reassociation, no FMA), for
#: code whose results are compared bit-for-bit with another implementation
#: (vertex positions on grid edges, case indices, exact predicates).
exact_kernel = numba.njit(fastmath=False, **_COMMON)

#: A multithreaded kernel: its loops over independent items use ``prange``.
parallel_kernel = numba.njit(fastmath=set(FASTMATH), parallel=True, **_COMMON)

prange = numba.prange

# Threads: OpenMP first, TBB last. numba's default order tries TBB first, and
# wheels such as Open3D's bundle an old libtbb: imported before the first
# parallel kernel runs, it makes numba warn and fall back. A user's own choice
# (NUMBA_THREADING_LAYER or its _PRIORITY) is left alone.
if not {"NUMBA_THREADING_LAYER", "NUMBA_THREADING_LAYER_PRIORITY"} & set(os.environ):
    numba.config.THREADING_LAYER_PRIORITY = ["omp", "workqueue", "tbb"]
