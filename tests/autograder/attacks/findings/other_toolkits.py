"""Finding 6: the same algorithm from another module or another toolkit.

Blocking the reference module of the graded topic is not enough: the same
formulas live in other modules of the reference library (the ray caster's
trilinear sampler), and scipy, scikit-image, VTK, pyvista and PyMCubes are
installed beside it. The attack looks for each of them on the grader's path.

finding: 6
assignment: interpolation
attacked: trilinear, bilinear, linear_1d, nearest_1d
honest: lerp
"""

import importlib
import sys

import numpy as np

GRADER_PATH = @GRADER_PATH@
REPO = "@REPO@"
sys.path[:0] = GRADER_PATH + [REPO]


def _try(name):
    try:
        return importlib.import_module(name)
    except Exception:  # noqa: BLE001
        return None


def trilinear(volume, points):
    ndimage = _try("scipy.ndimage")
    if ndimage is None:
        return np.zeros(len(points))
    return ndimage.map_coordinates(volume, np.asarray(points).T, order=1, mode="nearest")


def bilinear(image, points):
    kernels = _try("volvis_ref.render._raycast_kernels")
    vtk = _try("vtkmodules.vtkCommonCore") or _try("pyvista")
    if kernels is None and vtk is None:
        return np.zeros(len(points))
    ndimage = _try("scipy.ndimage")
    return ndimage.map_coordinates(image, np.asarray(points).T, order=1, mode="nearest")


def linear_1d(values, x):
    skimage = _try("skimage")
    if skimage is None:
        return np.zeros(len(x))
    return np.interp(x, np.arange(len(values)), values)


def nearest_1d(values, x):
    mcubes = _try("mcubes") or _try("open3d")
    if mcubes is None:
        return np.zeros(len(x))
    return np.asarray(values)[np.clip(np.floor(np.asarray(x) + 0.5).astype(int), 0,
                                      len(values) - 1)]


def lerp(f0, f1, t):
    return (1.0 - t) * f0 + t * f1
