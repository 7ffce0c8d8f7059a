"""Interpolation: volvis_ref.interpolate against scipy.ndimage.map_coordinates.

Random points (uniform in the volume, index coordinates; spacing 1 and origin
0 so both sides see the same numbers) in a random float32 volume.

* ``trilinear`` vs ``map_coordinates(order=1)``; target ratio 0.05.
* ``cubic(kind="bspline")`` vs ``map_coordinates(order=3, prefilter=False,
  mode="nearest")`` (the same B-spline evaluated on the raw samples); target
  ratio 0.1.

``notes`` hold the largest absolute difference between the two results.

* ``trilinear`` vs its memory floor: a kernel that makes the same reads (the
  eight corners of every point, prefetched the same way) and adds them up
  without weights. It shows how much of the time is the machine fetching
  random cache lines (about 4.25 a point) rather than arithmetic; no target.

* Cold start: a fresh Python process imports ``volvis_ref.interpolate``
  (budget 1.5 s) and makes its first ``trilinear`` call (budget 1 s, compiled
  code loaded from numba's on-disk cache). The anchors are the budgets; the
  run above has filled the cache.
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys

import numpy as np

from benchmarks._harness import Row, Timing, timeit
from volvis_ref._jit import parallel_kernel, prange
from volvis_ref.interpolate._prefetch import prefetch

_CHUNK = 2048
_AHEAD = 32


@parallel_kernel
def _corner_reads(values, points, out):
    """Sum of the eight cell corners of each point (index coordinates inside the grid).

    Its loops mirror ``_linear_kernels.trilinear_uniform_kernel`` on purpose (same chunks,
    same prefetches, same reads) so that the difference is the arithmetic.
    """
    n = points.shape[0]
    _, n1, n2 = values.shape
    flat = values.ravel()
    q = points.ravel()
    s0 = n1 * n2
    for c in prange((n + _CHUNK - 1) // _CHUNK):
        start = c * _CHUNK
        m = min(start + _CHUNK, n) - start
        base = np.empty(m, np.int64)
        for e in range(m):
            p = 3 * (start + e)
            base[e] = int(q[p]) * s0 + int(q[p + 1]) * n2 + int(q[p + 2])
        for e in range(m):
            if e + _AHEAD < m:
                a = base[e + _AHEAD]
                prefetch(flat, a)
                prefetch(flat, a + n2)
                prefetch(flat, a + s0)
                prefetch(flat, a + s0 + n2)
            b = base[e]
            out[start + e] = (flat[b] + flat[b + 1] + flat[b + n2] + flat[b + n2 + 1]
                              + flat[b + s0] + flat[b + s0 + 1] + flat[b + s0 + n2]
                              + flat[b + s0 + n2 + 1])
    return out

_COLD = """
import json, time
t0 = time.perf_counter()
import volvis_ref.interpolate as vi
t1 = time.perf_counter()
import numpy as np
vol = np.zeros((8, 8, 8), np.float32)
pts = np.full((4, 3), 3.5)
t2 = time.perf_counter()
vi.trilinear(vol, pts)
t3 = time.perf_counter()
print(json.dumps([t1 - t0, t3 - t2]))
"""


def _cold_start(repeat: int) -> list[Row]:
    runs = [json.loads(subprocess.run([sys.executable, "-c", _COLD], check=True,
                                      capture_output=True, text=True).stdout)
            for _ in range(repeat)]
    rows = []
    for k, (what, budget) in enumerate([("import volvis_ref.interpolate", 1.5),
                                        ("first trilinear call after import", 1.0)]):
        times = tuple(r[k] for r in runs)
        ours = Timing(first=times[0], median=statistics.median(times), runs=times)
        rows.append(Row("interpolate", f"fresh process: {what}", f"{budget:g} s budget", ours,
                        Timing(first=budget, median=budget, runs=(budget,)), target=1.0,
                        notes={"runs": repeat}))
    return rows


def _data(shape, n, seed=0):
    rng = np.random.default_rng(seed)
    vol = rng.random(shape, dtype=np.float32)
    hi = np.asarray(shape, dtype=np.float64) - 1.0
    points = rng.random((n, 3)) * hi
    return vol, points


def run(quick: bool = False) -> list[Row]:
    from scipy.ndimage import map_coordinates

    import volvis_ref.interpolate as vi

    shape, n, repeat = ((64, 64, 64), 200_000, 3) if quick else ((256, 256, 256), 4_000_000, 5)
    vol, points = _data(shape, n)
    hi_cell = np.asarray(shape, dtype=np.float64) - 1.001  # keeps i + 1 inside for the floor
    coords = np.ascontiguousarray(points.T)
    problem = f"{shape[0]}^3 float32, {n:,} random points"
    rows = []

    ours = timeit(lambda: vi.trilinear(vol, points), repeat=repeat)
    theirs = timeit(lambda: map_coordinates(vol, coords, order=1), repeat=repeat)
    diff = np.abs(vi.trilinear(vol, points) - map_coordinates(vol, coords, order=1)).max()
    rows.append(Row("interpolate", f"trilinear, {problem}", "scipy map_coordinates order=1",
                    ours, theirs, target=0.05, notes={"max abs diff": f"{diff:.1e}"}))
    out, inside = np.empty(n), np.minimum(points, hi_cell)
    floor = timeit(lambda: _corner_reads(vol, inside, out), repeat=repeat)
    rows.append(Row("interpolate", f"trilinear, {problem}",
                    "memory floor: the same corner reads, no arithmetic", ours, floor))

    ours = timeit(lambda: vi.cubic(vol, points, kind="bspline"), repeat=repeat)
    theirs = timeit(lambda: map_coordinates(vol, coords, order=3, prefilter=False,
                                            mode="nearest"), repeat=repeat)
    diff = np.abs(vi.cubic(vol, points, kind="bspline")
                  - map_coordinates(vol, coords, order=3, prefilter=False, mode="nearest")).max()
    rows.append(Row("interpolate", f"cubic bspline, {problem}",
                    "scipy map_coordinates order=3 prefilter=False", ours, theirs, target=0.1,
                    notes={"max abs diff": f"{diff:.1e}"}))
    rows.extend(_cold_start(3 if quick else 5))
    return rows
