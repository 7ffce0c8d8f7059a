"""A CT-like head phantom: five materials with sharp boundaries, for transfer functions.

Each material has its own value (:data:`PHANTOM_MATERIALS`), far enough from
the others that a 1D transfer function can pick any of them, also with
moderate noise; the Field keeps the label of every sample.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._validate import as_float_dtype, as_rng, as_scalar
from volvis_ref.datasets import _grid
from volvis_ref.field import Field

__all__ = ["PHANTOM_MATERIALS", "phantom"]

#: Materials of :func:`phantom`: name -> (label, Hounsfield-like value).
#: Neighbouring values differ by at least 100, so each material has its own
#: value range (also with moderate noise) and a 1D transfer function can
#: pick any of them.
PHANTOM_MATERIALS = {
    "air": (0, -1000.0),
    "soft_tissue": (1, 100.0),
    "bone": (2, 1000.0),
    "fluid": (3, 0.0),
    "vessel": (4, 300.0),
}

_HU = np.array([v for _, v in sorted(PHANTOM_MATERIALS.values())])


def _inside_ellipsoid(x, y, z, center, semi):
    q = ((x - center[0]) / semi[0]) ** 2 + ((y - center[1]) / semi[1]) ** 2
    return q + ((z - center[2]) / semi[2]) ** 2 <= 1.0


def _phantom_labels(x, y, z):
    """Material label at broadcastable coordinates (later materials win)."""
    lab = {name: label for name, (label, _) in PHANTOM_MATERIALS.items()}
    shape = np.broadcast_shapes(np.shape(x), np.shape(y), np.shape(z))
    out = np.zeros(shape, dtype=np.uint8)
    body = _inside_ellipsoid(x, y, z, (0.0, 0.0, 0.0), (0.9, 0.75, 0.9))
    out[body] = lab["soft_tissue"]
    skull = (_inside_ellipsoid(x, y, z, (0.0, 0.0, 0.15), (0.6, 0.55, 0.6))
             & ~_inside_ellipsoid(x, y, z, (0.0, 0.0, 0.15), (0.52, 0.47, 0.52)))
    out[skull] = lab["bone"]
    out[_inside_ellipsoid(x, y, z, (0.05, -0.05, 0.15), (0.22, 0.15, 0.28))] = lab["fluid"]
    tube = 0.05
    ring = (np.sqrt(x * x + y * y) - 0.3) ** 2 + (z + 0.15) ** 2 <= tube * tube
    trunks = ((((x - 0.3) ** 2 + y * y) <= tube * tube)
              | (((x + 0.3) ** 2 + y * y) <= tube * tube)) & (z <= -0.15)
    out[(ring | trunks) & body] = lab["vessel"]
    return out


def _phantom_f(x, y, z):
    return _HU[_phantom_labels(x, y, z)]


@_grid.with_docs
def phantom(*, shape=(128, 128, 128), noise: float = 0.0, rng=0, spacing=None,
            dtype=np.float32) -> Field:
    """A CT-like head phantom with five materials and sharp boundaries.

    In ``[-1, 1]^3``: air outside an ellipsoidal body of soft tissue; inside
    it a bone shell (a "skull", centred at ``(0, 0, 0.15)``) enclosing a
    fluid-filled cavity; a ring of contrast-filled vessels inside the skull
    (in the plane ``z = -0.15``) fed by two vertical vessels at
    ``(x, y) = (+-0.3, 0)`` that pierce the bottom of the skull. Each grid
    point takes the value of its material (voxel model, no partial volume):

    ==============  =====  ======
    material        label  value
    ==============  =====  ======
    air               0    -1000
    soft_tissue       1      100
    bone              2     1000
    fluid             3        0
    vessel            4      300
    ==============  =====  ======

    (also in :data:`PHANTOM_MATERIALS`), plus Gaussian noise of standard
    deviation ``noise`` if it is positive.

    Parameters
    ----------
    noise : float
        Standard deviation of the added noise, in value units; 0 for none.
        Materials keep disjoint value ranges while ``noise`` stays below
        about 15 (the closest materials are 100 apart).
    rng : numpy.random.Generator or int or None
        Source of the noise (default seed 0: reproducible).
    %(volume_grid)s

    Returns
    -------
    Field
        ``labels`` (uint8, the material of each sample), ``level = -500``
        (the skin surface), ``function`` the noise-free value at any point.
    """
    noise = as_scalar(noise, name="noise", nonnegative=True)
    gen = as_rng(rng, name="rng")
    dt = as_float_dtype(dtype)
    shape, spacing, origin, axes = _grid.layout(shape, spacing, _grid.CUBE)
    labels = np.ascontiguousarray(_grid.on_axes(_phantom_labels, axes, {}))
    values = _HU[labels].astype(dt)
    if noise > 0.0:
        values += gen.normal(0.0, noise, size=shape).astype(dt)
    return Field._wrap(values, spacing=spacing, origin=origin, name="phantom",
                       function=_grid.Analytic("phantom", 3, _phantom_f, {}), level=-500.0,
                       labels=labels)
