"""Interpolation: values between the samples of a grid, or of scattered points.

Grid interpolators take the samples ``values`` (1 to 3 D, indexed
``[i, j, k]``) and query ``points`` in physical coordinates, ``(n, d)`` in the
same axis order, and return ``(n,)`` float64:

=====================  ============================================  ==========
function               what                                          continuity
=====================  ============================================  ==========
:func:`nearest`        value of the nearest sample                   none
:func:`linear`         1D linear                                     C0
:func:`bilinear`       2D, linear along each axis                    C0
:func:`trilinear`      3D, linear along each axis                    C0
:func:`cubic`          Catmull-Rom (interpolating) or cubic B-spline C1 / C2
:func:`gradient`       central differences, then (tri)linear         --
:func:`barycentric`    inside the cells of an ``UnstructuredGrid``   C0
:func:`idw`            Shepard's inverse-distance weighting          C0
=====================  ============================================  ==========

Positions are ``origin + index * spacing`` (keywords ``spacing``, ``origin``)
or come from a ``volvis_ref.grids.UniformGrid``/``RectilinearGrid``
(keyword ``grid``). Points outside the grid get ``fill_value`` (NaN by
default); NaN coordinates are rejected (``ValueError``). NaN (and infinite)
samples propagate to every result whose stencil touches them: the samples are
not scanned, so a call costs time in proportion to the number of points, not
to the size of the volume.
"""

from volvis_ref.interpolate.cubic import cubic
from volvis_ref.interpolate.gradient import gradient
from volvis_ref.interpolate.linear import bilinear, linear, trilinear
from volvis_ref.interpolate.nearest import nearest
from volvis_ref.interpolate.scattered import idw
from volvis_ref.interpolate.unstructured import barycentric

__all__ = ["nearest", "linear", "bilinear", "trilinear", "cubic", "gradient", "barycentric",
           "idw"]
