"""Marching squares against scikit-image and VTK on a 2048^2 field.

The field is ``sin(20 x) cos(20 y)`` sampled on ``[-1, 1]^2`` (axis 0 is x),
contoured at level 0.1. Targets: at most 0.5 x the time of
``skimage.measure.find_contours`` and at most 1.0 x VTK's (pyvista
``ImageData.contour`` on a 2D image). The notes say whether our vertex set
equals scikit-image's (the same points matched one to one within 1e-9,
closing repetitions removed) and compare point counts with VTK.
"""

from __future__ import annotations

import numpy as np

from benchmarks._harness import Row, timeit


def _field(n: int) -> tuple[np.ndarray, float]:
    x = np.linspace(-1.0, 1.0, n)
    return np.sin(20 * x)[:, None] * np.cos(20 * x)[None, :], 0.1


def _vertex_set(lines, closed) -> np.ndarray:
    pts = [line[:-1] if c else line for line, c in zip(lines, closed)]
    if not pts:
        return np.empty((0, 2))
    return np.concatenate(pts)


def _same_vertices(a: np.ndarray, b: np.ndarray, tol: float = 1e-9) -> bool:
    """Whether the point sets match one to one within ``tol``.

    Sorting alone is not enough: coordinates equal in exact arithmetic may
    differ in the last bits and sort differently, so pair nearest neighbours.
    """
    from scipy.spatial import cKDTree

    if a.shape != b.shape:
        return False
    if a.shape[0] == 0:
        return True
    dist, idx = cKDTree(b).query(a)
    return bool(dist.max() <= tol and np.unique(idx).shape[0] == a.shape[0])


def run(quick: bool = False) -> list[Row]:
    import pyvista as pv
    from skimage import measure

    from volvis_ref.contour import marching_squares

    n = 512 if quick else 2048
    repeat = 3 if quick else 7
    image, level = _field(n)
    problem = f"isoline of sin(20x)cos(20y), {n}^2, level {level}"

    ours = timeit(lambda: marching_squares(image, level), repeat=repeat)
    sk = timeit(lambda: measure.find_contours(image, level), repeat=repeat)

    lines = marching_squares(image, level)
    theirs = measure.find_contours(image, level)
    sk_closed = [len(c) > 2 and np.array_equal(c[0], c[-1]) for c in theirs]
    ours_v = _vertex_set(list(lines), lines.closed)
    sk_v = _vertex_set(theirs, sk_closed)
    same = _same_vertices(ours_v, sk_v)

    grid = pv.ImageData(dimensions=(n, n, 1))
    # VTK's x index runs fastest: Fortran order puts image[i, j] at (x=i, y=j)
    grid.point_data["f"] = image.ravel(order="F")
    vtk_t = timeit(lambda: grid.contour([level], scalars="f"), repeat=repeat)
    vtk_out = grid.contour([level], scalars="f")

    common = {"lines": len(lines), "points": len(ours_v)}
    return [
        Row("contour2d", problem, "skimage.measure.find_contours", ours, sk, target=0.5,
            notes={**common, "same vertex set as skimage (1e-9)": same,
                   "skimage lines": len(theirs)}),
        Row("contour2d", problem, "VTK (pyvista ImageData.contour)", ours, vtk_t, target=1.0,
            notes={**common, "VTK points": int(vtk_out.n_points)}),
    ]


if __name__ == "__main__":
    from benchmarks._harness import format_table

    print(format_table(run()))
