"""The one place that decides how volvis_ref compiles its kernels.

Every numba kernel in the package is decorated with one of the decorators
below, used bare (``@kernel``, ``@parallel_kernel``), never with options of its
own; a test checks that no other module calls ``numba.njit`` or ``numba.jit``.

Policy
------
cache
    Always on: compiled machine code is stored on disk, so a fresh process
    loads it instead of compiling; the first call in a new environment pays
    the compile once. Where it is stored and read from, first found wins:

    1. ``NUMBA_CACHE_DIR``, when it is writable;
    2. next to the sources (``__pycache__``), when writable (a developer's clone,
       a user's own install);
    3. ``NUMBA_CACHE_DIR`` or the sources' ``__pycache__`` read-only, for a
       kernel whose index is there: a cache filled at image build (``python -m
       volvis_ref.warmup --cache-dir DIR``) and shared by every user of a
       JupyterHub or Binder image, who then loads instead of compiling;
    4. the user's own cache folder (``~/.cache/numba``), when writable.

    A kernel compiled where its cache cannot be written (a read-only cache
    that lacks that signature) runs compiled in memory, with one warning per
    process; so does every kernel when no location at all is usable: caching
    never makes a call fail.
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
import sys
import warnings

import numba
from numba.core import caching as _caching

__all__ = ["FASTMATH", "kernel", "parallel_kernel", "exact_kernel", "inline_kernel", "prange"]

#: LLVM fast-math flags used by every kernel. Never ``nnan`` or ``ninf``.
FASTMATH = frozenset({"nsz", "arcp", "contract", "afn", "reassoc"})

_COMMON = dict(nogil=True, error_model="numpy")

_warned: set = set()


def _warn_once(key: str, message: str) -> None:
    if key not in _warned:
        _warned.add(key)
        warnings.warn(message, RuntimeWarning, stacklevel=3)


def _index_name(py_func, py_file: str) -> str:
    """The file name of a kernel's cache index, as numba names it."""
    modname = os.path.splitext(os.path.basename(py_file))[0]
    fullname = f"{modname}.{py_func.__qualname__}".replace("<", "").replace(">", "")
    return (f"{fullname}-{py_func.__code__.co_firstlineno}"
            f".py{sys.version_info[0]}{sys.version_info[1]}{getattr(sys, 'abiflags', '')}.nbi")


class _ReadOnlyLocator:
    """A cache folder read, not written: chosen only where it holds the kernel's index."""

    def ensure_cache_path(self):
        if not os.path.isdir(self.get_cache_path()):
            raise OSError(f"no cache folder {self.get_cache_path()}")

    @classmethod
    def from_function(cls, py_func, py_file):
        if not os.path.exists(py_file):
            return None
        self = cls(py_func, py_file)
        if not os.path.isfile(os.path.join(self.get_cache_path(), _index_name(py_func, py_file))):
            return None
        return self


class _SharedCacheLocator(_ReadOnlyLocator, _caching.UserProvidedCacheLocator):
    """``NUMBA_CACHE_DIR`` read-only: a cache filled once at image build."""

    @classmethod
    def from_function(cls, py_func, py_file):
        if not numba.config.CACHE_DIR:
            return None
        return super().from_function(py_func, py_file)


class _InstalledCacheLocator(_ReadOnlyLocator, _caching.InTreeCacheLocator):
    """The sources' ``__pycache__`` read-only: a warmed-up install made read-only."""


class _CacheImpl(_caching.CompileResultCacheImpl):
    _locator_classes = [
        _caching.UserProvidedCacheLocator,
        _caching.InTreeCacheLocator,
        _SharedCacheLocator,
        _InstalledCacheLocator,
        _caching.UserWideCacheLocator,
        _caching.IPythonCacheLocator,
        _caching.ZipCacheLocator,
    ]


class _Cache(_caching.FunctionCache):
    """numba's function cache with the locators above; a save that fails is not an error."""

    _impl_class = _CacheImpl

    def save_overload(self, sig, data):
        try:
            super().save_overload(sig, data)
        except OSError as exc:
            _warn_once("save", f"volvis_ref: cannot write the kernel cache ({exc}); kernels "
                       "not in the cache are compiled in memory in this process")


def _decorator(**options):
    jit = numba.njit(**options, **_COMMON)

    def decorate(fn):
        dispatcher = jit(fn)
        try:
            dispatcher._cache = _Cache(dispatcher.py_func)
        except RuntimeError as exc:  # no locator: nowhere to read or write a cache
            _warn_once("locate", f"volvis_ref: no usable kernel cache ({exc}); kernels are "
                       "compiled in memory in this process (set NUMBA_CACHE_DIR to a "
                       "writable folder to keep them)")
        return dispatcher

    return decorate


#: A serial kernel with the package's fast-math flags.
kernel = _decorator(fastmath=set(FASTMATH))

#: A serial kernel with strict IEEE arithmetic (no reassociation, no FMA), for
#: code whose results are compared bit-for-bit with another implementation
#: (vertex positions on grid edges, case indices, exact predicates).
exact_kernel = _decorator(fastmath=False)

#: A multithreaded kernel: its loops over independent items use ``prange``.
parallel_kernel = _decorator(fastmath=set(FASTMATH), parallel=True)

#: A small helper inlined into its callers at numba's IR level before type
#: inference (``inline="always"``): it costs no call, takes its caller's
#: fast-math flags and types, and is compiled as part of each caller (so a
#: caller's cache holds it). Used by :mod:`volvis_ref._stencil`.
#:
#: numba's cache does not track the callee: after editing an inline helper,
#: clear the kernel caches (``make clean-cache``) so callers are recompiled.
inline_kernel = _decorator(fastmath=set(FASTMATH), inline="always")

prange = numba.prange

# Threads: OpenMP first, TBB last. numba's default order tries TBB first, and
# wheels such as Open3D's bundle an old libtbb: imported before the first
# parallel kernel runs, it makes numba warn and fall back. A user's own choice
# (NUMBA_THREADING_LAYER or its _PRIORITY) is left alone.
if not {"NUMBA_THREADING_LAYER", "NUMBA_THREADING_LAYER_PRIORITY"} & set(os.environ):
    numba.config.THREADING_LAYER_PRIORITY = ["omp", "workqueue", "tbb"]
