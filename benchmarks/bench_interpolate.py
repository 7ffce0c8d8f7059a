"""Interpolation: volvis_ref.interpolate against scipy.ndimage.map_coordinates.

Random points (uniform in the volume, index coordinates; spacing 1 and origin
0 so both sides see the same numbers) in a random float32 volume.

* ``trilinear`` vs ``map_coordinates(order=1)``; target ratio 0.05.
* ``cubic(kind="bspline")`` vs ``map_coordinates(order=3, prefilter=False,
  mode="nearest")`` (the same B-spline evaluated on the raw samples); target
  ratio 0.1.

``notes`` hold the largest absolute difference between the two results.
"""

from __future__ import annotations

import numpy as np

from benchmarks._harness import Row, timeit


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
    coords = np.ascontiguousarray(points.T)
    problem = f"{shape[0]}^3 float32, {n:,} random points"
    rows = []

    ours = timeit(lambda: vi.trilinear(vol, points), repeat=repeat)
    theirs = timeit(lambda: map_coordinates(vol, coords, order=1), repeat=repeat)
    diff = np.abs(vi.trilinear(vol, points) - map_coordinates(vol, coords, order=1)).max()
    rows.append(Row("interpolate", f"trilinear, {problem}", "scipy map_coordinates order=1",
                    ours, theirs, target=0.05, notes={"max abs diff": f"{diff:.1e}"}))

    ours = timeit(lambda: vi.cubic(vol, points, kind="bspline"), repeat=repeat)
    theirs = timeit(lambda: map_coordinates(vol, coords, order=3, prefilter=False,
                                            mode="nearest"), repeat=repeat)
    diff = np.abs(vi.cubic(vol, points, kind="bspline")
                  - map_coordinates(vol, coords, order=3, prefilter=False, mode="nearest")).max()
    rows.append(Row("interpolate", f"cubic bspline, {problem}",
                    "scipy map_coordinates order=3 prefilter=False", ours, theirs, target=0.1,
                    notes={"max abs diff": f"{diff:.1e}"}))
    return rows
