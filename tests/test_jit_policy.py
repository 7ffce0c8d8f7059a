"""_jit.py owns every numba option: no module compiles kernels on its own."""

import re
from pathlib import Path

import pytest

from volvis_ref import _jit

ROOT = Path(__file__).resolve().parents[1]
LIBRARY = sorted((ROOT / "volvis_ref").rglob("*.py"))

STRAY = re.compile(
    r"numba\.(njit|jit|vectorize|guvectorize|cfunc)\b"
    r"|from\s+numba\s+import\s+[^\n]*\b(njit|jit|vectorize|guvectorize|cfunc)\b"
    r"|@\s*(njit|jit)\b"
)


@pytest.mark.parametrize("path", LIBRARY, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_numba_options_outside_jit_module(path):
    if path.name == "_jit.py":
        return
    hits = [f"{i}: {line.strip()}" for i, line in enumerate(path.read_text().splitlines(), 1)
            if STRAY.search(line)]
    assert not hits, f"{path.name} compiles with its own numba options:\n" + "\n".join(hits)


def test_fastmath_keeps_nan_and_inf_semantics():
    assert "nnan" not in _jit.FASTMATH and "ninf" not in _jit.FASTMATH
    assert "fast" not in _jit.FASTMATH


def _probe(x):
    return x != x  # NaN test that nnan would fold to False


def test_kernels_see_nan():
    import numpy as np

    for deco in (_jit.kernel, _jit.exact_kernel, _jit.parallel_kernel):
        fn = deco(_probe)
        assert fn(np.nan) is True or fn(np.nan) == True  # noqa: E712
        assert fn(1.0) == False  # noqa: E712


def test_every_kernel_is_cached():
    for deco in (_jit.kernel, _jit.exact_kernel, _jit.parallel_kernel):
        dispatcher = deco(_probe)
        assert dispatcher._cache.__class__.__name__ != "NullCache"
