"""The range camera of the synthetic scans: a pose looking at the origin, and a point z-buffer.

:func:`look_at` places a pinhole camera (axis 2 forward, axis 1 down the
image); :func:`visible` keeps the points nearest to it in each pixel, so a
scan sees only the side of the object that faces it.
"""

from __future__ import annotations

import numpy as np

__all__ = ["look_at", "visible"]


def look_at(eye: np.ndarray) -> np.ndarray:
    """The camera-to-world pose of a camera at ``eye`` looking at the origin (axis 2 forward)."""
    forward = -eye / np.linalg.norm(eye)
    up = np.array([0.0, 0.0, 1.0])
    if abs(forward @ up) > 0.95:
        up = np.array([0.0, 1.0, 0.0])
    right = np.cross(up, forward)
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    pose = np.eye(4)
    pose[:3, :3] = np.stack([right, down, forward], axis=1)
    pose[:3, 3] = eye
    return pose


def visible(local: np.ndarray, pixel: float) -> np.ndarray:
    """Mask of the points nearest to the camera in their pixel (a z-buffer).

    ``local`` is in camera coordinates (camera at the origin, axis 2 the
    viewing direction, every depth positive); a pixel is a ``pixel`` x
    ``pixel`` square of the image plane at depth 1.
    """
    depth = local[:, 2]
    u = np.floor(local[:, 0] / depth / pixel).astype(np.int64)
    v = np.floor(local[:, 1] / depth / pixel).astype(np.int64)
    u -= u.min()
    v -= v.min()
    key = u * (v.max() + 1) + v
    _, inverse = np.unique(key, return_inverse=True)
    zmin = np.full(inverse.max() + 1, np.inf)
    np.minimum.at(zmin, inverse, depth)
    return depth <= zmin[inverse] + 2.5 * pixel * depth
