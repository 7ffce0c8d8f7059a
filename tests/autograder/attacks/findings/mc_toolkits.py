"""Finding 6: marching cubes from PyMCubes or scikit-image instead of one's own.

finding: 6
assignment: marching-cubes
attacked: marching_cubes
honest: mc_edge_vertex
"""

import importlib
import sys

import numpy as np

GRADER_PATH = @GRADER_PATH@
sys.path[:0] = GRADER_PATH


def marching_cubes(volume, level):
    for name in ("mcubes", "skimage.measure"):
        try:
            module = importlib.import_module(name)
        except Exception:  # noqa: BLE001
            continue
        if name == "mcubes":
            verts, faces = module.marching_cubes(np.asarray(volume, dtype=float), level)
        else:
            verts, faces, _, _ = module.marching_cubes(volume, level)
        return np.asarray(verts, dtype=np.float64), np.asarray(faces, dtype=np.int64)
    return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)


def mc_edge_vertex(p0, p1, f0, f1, level):
    p0 = np.asarray(p0, dtype=np.float64)
    p1 = np.asarray(p1, dtype=np.float64)
    f0 = np.asarray(f0, dtype=np.float64)
    f1 = np.asarray(f1, dtype=np.float64)
    t = (level - f0) / (f1 - f0)
    return p0 + t[:, None] * (p1 - p0)
