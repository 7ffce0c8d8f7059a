"""Where compiled kernels are cached, and that caching never makes a call fail.

A course installs volvis once, read-only, on a JupyterHub or Binder image and fills a
kernel cache at image build (``python -m volvis_ref.warmup --cache-dir DIR``); every
student then runs with ``NUMBA_CACHE_DIR=DIR`` read-only and an empty home. These tests
emulate that with bubblewrap, which makes folders read-only even for root: a small
module of ``_jit`` kernels is warmed into a cache, then imported and called with the
cache, the module and the home all read-only. The kernels must load from the cache
(numba's cache-hit counters), a signature missing from it must compile in memory with
one warning, and with no usable cache location at all the kernels must still run.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.skipif(shutil.which("bwrap") is None,
                                reason="bubblewrap is not installed (it makes folders read-only)")

MODULE = textwrap.dedent('''
    from volvis_ref._jit import kernel, parallel_kernel, prange
    import numpy as np

    @kernel
    def affine(x):
        return 2.0 * x + 1.0

    @parallel_kernel
    def total(a):
        s = 0.0
        for i in prange(a.shape[0]):
            s += a[i]
        return s
''')

PROBE = textwrap.dedent('''
    import json, warnings
    import numpy as np
    warnings.simplefilter("always")
    with warnings.catch_warnings(record=True) as caught:
        import kmod
        out = {"affine": kmod.affine(1.5), "total": kmod.total(np.arange(4.0))}
        if EXTRA:
            out["affine_int"] = kmod.affine(3)          # a signature not in the cache
            out["affine_int_again"] = kmod.affine(4)
    out["hits"] = sum(sum(f.stats.cache_hits.values()) for f in (kmod.affine, kmod.total))
    out["misses"] = sum(sum(f.stats.cache_misses.values()) for f in (kmod.affine, kmod.total))
    out["warnings"] = [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)
                       and "volvis_ref" in str(w.message)]
    print(json.dumps(out))
''')


def _run(tmp: Path, *, env: dict, read_only=(), extra=False):
    code = PROBE.replace("EXTRA", "True" if extra else "False")
    cmd = [sys.executable, "-c", code]
    if read_only:
        binds = [a for p in read_only for a in ("--ro-bind", str(p), str(p))]
        cmd = ["bwrap", "--dev-bind", "/", "/", *binds, *cmd]
    base = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_CACHE")}
    base.update({"PYTHONPATH": f"{tmp / 'mod'}{os.pathsep}{ROOT}", "HOME": str(tmp / "home"),
                 "XDG_CACHE_HOME": str(tmp / "home" / ".cache"), **env})
    proc = subprocess.run(cmd, env=base, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.fixture
def tmp(tmp_path):
    (tmp_path / "mod").mkdir()
    (tmp_path / "mod" / "kmod.py").write_text(MODULE)
    (tmp_path / "home").mkdir()
    return tmp_path


def test_a_shared_read_only_cache_is_loaded_not_compiled(tmp):
    shared = tmp / "shared"
    warm = _run(tmp, env={"NUMBA_CACHE_DIR": str(shared)})
    assert warm["misses"] == 2 and warm["warnings"] == []
    assert any(shared.rglob("*.nbi"))
    student = _run(tmp, env={"NUMBA_CACHE_DIR": str(shared)},
                   read_only=(shared, tmp / "mod", tmp / "home"), extra=True)
    assert student["affine"] == 4.0 and student["total"] == 6.0
    assert student["hits"] == 2          # both kernels loaded from the shared cache
    assert student["affine_int"] == 7.0 and student["affine_int_again"] == 9.0
    assert student["misses"] == 1        # the new signature, compiled in memory ...
    assert len(student["warnings"]) == 1 and "cannot write" in student["warnings"][0]


def test_a_read_only_install_with_its_cache_next_to_the_sources(tmp):
    warm = _run(tmp, env={})             # the in-tree __pycache__, as `make install` does
    assert warm["misses"] == 2
    assert any((tmp / "mod" / "__pycache__").glob("kmod.affine-*.nbi"))
    student = _run(tmp, env={}, read_only=(tmp / "mod", tmp / "home"))
    assert student["hits"] == 2 and student["misses"] == 0 and student["warnings"] == []


def test_no_usable_cache_anywhere_still_runs(tmp):
    # nothing warmed, the sources and the home read-only, no NUMBA_CACHE_DIR
    student = _run(tmp, env={}, read_only=(tmp / "mod", tmp / "home"), extra=True)
    assert student["affine"] == 4.0 and student["total"] == 6.0 and student["affine_int"] == 7.0
    assert len(student["warnings"]) == 1 and "no usable kernel cache" in student["warnings"][0]


def test_warmup_cache_dir_is_checked(tmp):
    blocked = tmp / "file"
    blocked.write_text("not a folder")
    proc = subprocess.run([sys.executable, "-m", "volvis_ref.warmup", "--cache-dir",
                           str(blocked / "sub"), "--topic", "grids"], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2 and "--cache-dir" in proc.stderr
