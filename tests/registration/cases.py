"""Shared inputs of the registration tests."""

from __future__ import annotations

import numpy as np

from volvis_ref import datasets
from volvis_ref.registration import apply_transform, rotation_about

#: Bounding-box diagonal of the bunny-like scans (datasets.scan_views).
OBJECT_SIZE = 3.3


def random_transform(rng, *, max_angle=180.0, max_shift=1.0):
    axis = rng.normal(size=3)
    return rotation_about(axis, rng.uniform(0.0, max_angle),
                          translation=rng.uniform(-max_shift, max_shift, 3))


def scan_pair(*, points=3000, noise=0.0, rng=0, views=(0, 1)):
    """Two overlapping views and the true transform of the first into the second."""
    scans = datasets.scan_views(n_views=6, points_per_view=points, noise=noise, rng=rng)
    (a, pa), (b, pb) = scans[views[0]], scans[views[1]]
    return a, b, np.linalg.inv(pb) @ pa


def moved_copy(points, transform, *, noise=0.0, rng=0):
    gen = np.random.default_rng(rng)
    out = apply_transform(transform, points)
    return out + gen.normal(0.0, noise, out.shape) if noise else out
