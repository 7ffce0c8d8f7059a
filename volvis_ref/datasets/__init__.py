"""Synthetic scalar fields, point clouds and range scans for the lessons, and one real MRI.

Nothing is downloaded.

Every field is computed from a closed-form function and returned as a
:class:`~volvis_ref.field.Field` whose ``function`` attribute is that function,
``f(points (n, d) float64) -> (n,) float64`` in physical coordinates, so a
sample can always be compared with the exact value it approximates. The same
arguments always give the same array, bit for bit.

Sign convention
---------------
Each implicit function is signed so that **values >= level are inside** the
object, the convention of the whole library (a grid point with
``value >= level`` is "inside/positive"). The sphere, for example, is
``radius - |x - center|`` with ``level = 0``: positive inside, zero on the
surface, negative outside. The natural isovalue is stored in ``Field.level``.

Shape and spacing
-----------------
Each function has a natural domain (``[-1, 1]^3`` for the volumes,
``[-1, 1]^2`` for the images). ``shape`` is the number of samples per axis.
With the default ``spacing=None`` the grid spans the domain exactly, from
``lo`` to ``hi`` with ``spacing = (hi - lo) / (shape - 1)``. If you give
``spacing``, the grid keeps that spacing and is centred on the centre of the
domain (the coordinate origin): ``origin = -(shape - 1) * spacing / 2``. It
may then cover less or more than the domain; the function is defined
everywhere. Axis order is ``[i, j, k]`` and the physical coordinates called
x, y, z below are those of axes i, j, k (nothing is flipped).

Volumes default to float32 (``dtype=np.float64`` for double precision),
2D images to float64. Values are always computed in float64 and rounded once.

One real scan
-------------
:func:`mni152` is the exception to all of the above: a real MRI (the MNI
ICBM152 2009a T1 template) shipped with the package as a NIfTI file, so it too
needs no download. It has no formula (``function`` is None), its grid is the
file's (1 mm voxels, origin in MNI millimetres) and its ``level`` is an
isovalue measured to show the surface of the brain.

Modules
-------
``analytic``
    The closed-form volumes (sphere, ellipsoid, torus, gyroid, tangle,
    Marschner-Lobb) and images (topography, saddle, sincos).
``phantom``
    The CT-like head phantom and its materials.
``mri``
    The MNI152 template shipped in ``volvis_ref/data``.
``samples``
    Points sampled on a sphere, a torus and a trefoil-knot tube, with normals.
``scans``
    Range scans of a bunny-like blob and a bumpy torus from several views.
``box``
    The exact signed distance to a box.
"""

from __future__ import annotations

from volvis_ref.datasets.analytic import TANGLE_SCALE as TANGLE_SCALE
from volvis_ref.datasets.analytic import (
    ellipsoid,
    gyroid,
    marschner_lobb,
    saddle,
    sincos,
    sphere,
    tangle,
    topography,
    torus,
)
from volvis_ref.datasets.box import box_distance
from volvis_ref.datasets.mri import MNI152_BRAIN_LEVEL, MNI152_PATH, mni152
from volvis_ref.datasets.phantom import PHANTOM_MATERIALS, phantom
from volvis_ref.datasets.samples import (
    KnotTubeDistance,
    sample_knot_tube,
    sample_sphere,
    sample_torus,
)
from volvis_ref.datasets.samples import _trefoil_frame as _trefoil_frame
from volvis_ref.datasets.scans import SCAN_SHAPES, scan_surface, scan_views

__all__ = [
    "sphere",
    "ellipsoid",
    "torus",
    "gyroid",
    "tangle",
    "marschner_lobb",
    "phantom",
    "PHANTOM_MATERIALS",
    "mni152",
    "MNI152_PATH",
    "MNI152_BRAIN_LEVEL",
    "topography",
    "saddle",
    "sincos",
    "sample_sphere",
    "sample_torus",
    "sample_knot_tube",
    "KnotTubeDistance",
    "box_distance",
    "SCAN_SHAPES",
    "scan_surface",
    "scan_views",
]
