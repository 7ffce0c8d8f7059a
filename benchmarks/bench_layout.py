"""Memory layout: a Fortran-ordered volume against the same volume in C order.

nibabel (and anything written by Fortran or MATLAB code) hands out
Fortran-ordered arrays: the first index varies fastest. ``trilinear`` reads
such a volume in place with its own strides, ``marching_cubes`` and
``raycast`` work on its transpose (a C-ordered view) with the axes reversed;
none of them copies it. Each row times one call on the Fortran-ordered
array, as nibabel returns it, against the same call on a C-ordered copy
(the anchor), in the same process, the two calls alternating round by round
so that both see the same load: the target is a ratio of at most 1.2.

Data: the MNI ICBM152 2009a T1 template shipped with volvis_ref
(197 x 233 x 189, 1 mm), as float32.

* trilinear: 4 million random points inside the head's bounding box.
* marching_cubes: ``method="topological"`` at isovalue 80 (skin and skull).
* raycast: composite through a 1D transfer function, 256 x 256, perspective.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from benchmarks._harness import Row, interleaved

_FILE = (Path(__file__).resolve().parents[1] / "volvis_ref" / "data"
         / "mni_icbm152_t1_tal_nlin_sym_09a_converted.nii.gz")


def _volumes(quick):
    import nibabel

    image = nibabel.load(_FILE)
    fortran = np.asanyarray(image.dataobj).astype(np.float32, order="F")
    if quick:
        fortran = np.asfortranarray(fortran[::2, ::2, ::2])
    spacing = np.abs(np.diag(image.affine)[:3]) * (2 if quick else 1)
    origin = image.affine[:3, 3].copy()
    assert fortran.flags.f_contiguous and not fortran.flags.c_contiguous
    return fortran, np.ascontiguousarray(fortran), spacing, origin


def run(quick: bool = False) -> list[Row]:
    from volvis_ref.contour import marching_cubes
    from volvis_ref.interpolate import trilinear
    from volvis_ref.render import Camera, TransferFunction1D, raycast

    f_vol, c_vol, spacing, origin = _volumes(quick)
    repeat = 3 if quick else 15
    lo = origin
    hi = origin + (np.array(c_vol.shape) - 1) * spacing
    rng = np.random.default_rng(0)
    points = rng.uniform(lo, hi, size=(400_000 if quick else 4_000_000, 3))
    common = {"volume": f"{c_vol.shape} float32 (MNI ICBM152 T1)"}

    rows = []
    t = interleaved({"F": lambda: trilinear(f_vol, points, spacing=spacing, origin=origin),
                     "C": lambda: trilinear(c_vol, points, spacing=spacing, origin=origin)},
                    repeat=repeat)
    ours, theirs = t["F"], t["C"]
    same = np.array_equal(trilinear(f_vol, points[:10000], spacing=spacing, origin=origin),
                          trilinear(c_vol, points[:10000], spacing=spacing, origin=origin))
    rows.append(Row("layout", f"trilinear, {len(points):,} points, Fortran order",
                    "the same call on a C-ordered copy", ours, theirs, target=1.2,
                    notes={**common, "identical results": same}))

    t = interleaved({"F": lambda: marching_cubes(f_vol, 80.0, spacing=spacing, origin=origin),
                     "C": lambda: marching_cubes(c_vol, 80.0, spacing=spacing, origin=origin)},
                    repeat=repeat)
    ours, theirs = t["F"], t["C"]
    a = marching_cubes(c_vol, 80.0, spacing=spacing, origin=origin)
    b = marching_cubes(f_vol, 80.0, spacing=spacing, origin=origin)
    rows.append(Row("layout", "marching_cubes topological, level 80, Fortran order",
                    "the same call on a C-ordered copy", ours, theirs, target=1.2,
                    notes={**common, "faces F/C": f"{b.n_faces}/{a.n_faces}",
                           "area F/C": f"{b.area() / a.area():.5f}"}))

    centre = 0.5 * (lo + hi)
    size = (128, 128) if quick else (256, 256)
    camera = Camera(centre + np.array([0.0, -2.2, 0.6]) * np.max(hi - lo), centre,
                    (0.0, 0.0, 1.0), image_size=size)
    tf = TransferFunction1D([0.0, 60.0, 110.0, 255.0],
                            [[0, 0, 0], [0.8, 0.5, 0.4], [1, 0.9, 0.8], [1, 1, 1]],
                            [0.0, 0.0, 0.05, 0.4])
    kw = dict(transfer_function=tf, spacing=spacing, origin=origin)
    t = interleaved({"F": lambda: raycast(f_vol, camera, **kw),
                     "C": lambda: raycast(c_vol, camera, **kw)}, repeat=repeat)
    ours, theirs = t["F"], t["C"]
    diff = float(np.abs(raycast(f_vol, camera, **kw) - raycast(c_vol, camera, **kw)).max())
    rows.append(Row("layout", f"raycast composite {size[0]}x{size[1]}, Fortran order",
                    "the same call on a C-ordered copy", ours, theirs, target=1.2,
                    notes={**common, "max |RGBA F - C|": f"{diff:.1e}"}))
    return rows
