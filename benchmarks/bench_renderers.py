"""Object-order renderers against the ray caster, on the same volume, camera and TF.

The float32 Gaussian blob of :mod:`benchmarks.bench_render` (128^3 on
``[-1, 1]^3``, ``"hot"`` preset), a 256 x 256 image, one parallel camera
from an oblique direction (shear-warp does parallel projection only).

* ``texture_slices`` (view-aligned planes half a voxel apart, trilinear,
  back to front),
* ``shear_warp`` (one bilinear slice per voxel layer of the principal axis,
  front to back with opaque-pixel skipping, then the 2D warp),
* ``splat`` (Gaussian footprints of radius 2 voxels, back to front by
  voxel depth, transparent voxels skipped)

each against ``raycast(..., mode="composite")`` with its defaults (step
0.5 voxel, early termination 0.99, empty-space skipping). No target: the
ray caster is the package's tuned path and these are teaching
implementations of other algorithms; the ratio says what each costs.
What to expect: texture slicing takes as many samples as the ray caster
but cannot stop early (back to front); shear-warp takes one sample per
voxel layer with constant bilinear weights per slice and stops early;
splatting touches about ``pi (2 r)^2`` pixels per voxel (``r`` the
kernel radius in pixels) and the blob leaves no voxel transparent (every
positive value has some opacity under ``"hot"``), so nothing is skipped.
``notes`` hold the mean absolute difference of the two images in
premultiplied RGB (over transparent black) and the frames per second.
"""

from __future__ import annotations

import numpy as np

from benchmarks._harness import Row, timeit
from benchmarks.bench_render import _blob


def run(quick: bool = False) -> list[Row]:
    from volvis_ref.render import Camera, raycast, shear_warp, splat, texture_slices

    n, size, repeat = (48, 96, 2) if quick else (128, 256, 3)
    vol, spacing, origin, tf = _blob(n)
    camera = Camera((2.0, -3.0, 2.5), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), projection="parallel",
                    parallel_scale=1.1, image_size=(size, size))

    def render(fn):
        return fn(vol, camera, transfer_function=tf, spacing=spacing, origin=origin)

    t_ref = timeit(lambda: render(raycast), repeat=repeat)
    ref = render(raycast)
    ref_pm = ref[..., :3] * ref[..., 3:]
    rows = []
    for name, fn in (("texture_slices", texture_slices), ("shear_warp", shear_warp),
                     ("splat", splat)):
        t = timeit(lambda fn=fn: render(fn), repeat=repeat)
        img = render(fn)
        diff = float(np.abs(img[..., :3] * img[..., 3:] - ref_pm).mean())
        rows.append(Row("renderers", f"{name}, blob {n}^3 float32, {size}x{size}, parallel oblique",
                        "volvis raycast (composite)", t, t_ref,
                        notes={"mean |premult rgb diff|": f"{diff:.5f}",
                               "frames/s ours/raycast": f"{1.0 / t.median:.2f}/"
                                                        f"{1.0 / t_ref.median:.2f}"}))
    return rows
