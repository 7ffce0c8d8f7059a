"""Closed-form scalar fields: volumes on ``[-1, 1]^3`` and images on ``[-1, 1]^2``.

Each generator samples its formula on the grid of :mod:`volvis_ref.datasets`
(``shape``, ``spacing``) and returns a Field whose ``function`` is the exact
formula and whose ``level`` is its natural isovalue; values ``>= level`` are
inside.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._validate import as_int, as_rng, as_scalar, as_vector
from volvis_ref.datasets import _grid
from volvis_ref.field import Field

__all__ = ["sphere", "ellipsoid", "torus", "gyroid", "tangle", "marschner_lobb", "TANGLE_SCALE",
           "topography", "saddle", "sincos"]


def _sphere_f(x, y, z, *, radius, center):
    d = (x - center[0]) ** 2 + (y - center[1]) ** 2
    d = d + (z - center[2]) ** 2
    np.sqrt(d, out=d)
    np.subtract(radius, d, out=d)
    return d


@_grid.with_docs
def sphere(*, shape=(64, 64, 64), radius: float = 0.8, center=(0.0, 0.0, 0.0),
           spacing=None, dtype=np.float32) -> Field:
    """A ball, as its signed distance ``radius - |x - center|`` (level 0).

    Parameters
    ----------
    radius : float
        Positive radius.
    center : (3,) array_like of float
        Centre of the ball.
    %(volume_grid)s

    Returns
    -------
    Field
        ``values`` of shape ``shape``; positive inside, 0 on the sphere,
        ``level = 0``; ``function`` is the exact signed distance.
    """
    radius = as_scalar(radius, name="radius", positive=True)
    center = as_vector(center, 3, name="center")
    return _grid.make("sphere", _sphere_f, dict(radius=radius, center=center), shape=shape,
                       spacing=spacing, dtype=dtype, domain=_grid.CUBE, level=0.0)


def _ellipsoid_f(x, y, z, *, semi_axes, center):
    q = ((x - center[0]) / semi_axes[0]) ** 2 + ((y - center[1]) / semi_axes[1]) ** 2
    q = q + ((z - center[2]) / semi_axes[2]) ** 2
    np.sqrt(q, out=q)
    np.subtract(1.0, q, out=q)
    return q


@_grid.with_docs
def ellipsoid(*, shape=(64, 64, 64), semi_axes=(0.9, 0.6, 0.4), center=(0.0, 0.0, 0.0),
              spacing=None, dtype=np.float32) -> Field:
    """An ellipsoid ``1 - sqrt(sum(((x - c) / a)^2))`` (level 0).

    Parameters
    ----------
    semi_axes : (3,) array_like of float
        Positive semi-axis lengths along axes i, j, k.
    center : (3,) array_like of float
    %(volume_grid)s

    Returns
    -------
    Field
        Positive inside, exactly 0 on the surface (the values are not a
        distance unless all semi-axes are equal), ``level = 0``. Its volume is
        ``4/3 pi a b c``.
    """
    semi_axes = as_vector(semi_axes, 3, name="semi_axes", positive=True)
    center = as_vector(center, 3, name="center")
    return _grid.make("ellipsoid", _ellipsoid_f, dict(semi_axes=semi_axes, center=center),
                       shape=shape, spacing=spacing, dtype=dtype, domain=_grid.CUBE, level=0.0)


def _torus_f(x, y, z, *, R, r, center):
    rho = np.sqrt((x - center[0]) ** 2 + (y - center[1]) ** 2) - R
    d = rho * rho + (z - center[2]) ** 2
    np.sqrt(d, out=d)
    np.subtract(r, d, out=d)
    return d


@_grid.with_docs
def torus(*, shape=(64, 64, 64), R: float = 0.6, r: float = 0.25, center=(0.0, 0.0, 0.0),
          spacing=None, dtype=np.float32) -> Field:
    """A ring torus around the k axis, as its signed distance (level 0).

    The value is ``r - sqrt((sqrt(x^2 + y^2) - R)^2 + z^2)`` (coordinates
    relative to ``center``): the exact signed distance to the torus, positive
    inside the tube.

    Parameters
    ----------
    R : float
        Distance from the centre to the centre line of the tube.
    r : float
        Tube radius, ``0 < r < R`` (a ring torus, genus 1).
    center : (3,) array_like of float
    %(volume_grid)s

    Returns
    -------
    Field
        ``level = 0``; area ``4 pi^2 R r``, volume ``2 pi^2 R r^2``.
    """
    R, r = torus_radii(R, r)
    center = as_vector(center, 3, name="center")
    return _grid.make("torus", _torus_f, dict(R=R, r=r, center=center), shape=shape,
                       spacing=spacing, dtype=dtype, domain=_grid.CUBE, level=0.0)


def torus_radii(R, r):
    R = as_scalar(R, name="R", positive=True)
    r = as_scalar(r, name="r", positive=True)
    if r >= R:
        raise ValueError(f"r must be smaller than R for a ring torus, got R={R}, r={r}")
    return R, r


def _gyroid_f(x, y, z, *, frequency):
    sx, cx = np.sin(frequency * x), np.cos(frequency * x)
    sy, cy = np.sin(frequency * y), np.cos(frequency * y)
    sz, cz = np.sin(frequency * z), np.cos(frequency * z)
    return sx * cy + sy * cz + sz * cx


@_grid.with_docs
def gyroid(*, shape=(64, 64, 64), frequency: float = 6.0, spacing=None,
           dtype=np.float32) -> Field:
    """The gyroid ``sin(a x) cos(a y) + sin(a y) cos(a z) + sin(a z) cos(a x)``.

    A triply periodic minimal-like surface (level 0) with a period of
    ``2 pi / a`` along each axis; it splits space into two congruent
    labyrinths, and "inside" is the one where the value is positive.

    Parameters
    ----------
    frequency : float
        The angular frequency ``a`` (``a = 6`` gives about two periods
        across the domain).
    %(volume_grid)s

    Returns
    -------
    Field
        Values in ``[-1.5, 1.5]``, ``level = 0``.
    """
    frequency = as_scalar(frequency, name="frequency", positive=True)
    return _grid.make("gyroid", _gyroid_f, dict(frequency=frequency), shape=shape,
                       spacing=spacing, dtype=dtype, domain=_grid.CUBE, level=0.0)


def _tangle_f(x, y, z, *, scale):
    u, v, w = scale * x, scale * y, scale * z
    u2, v2, w2 = u * u, v * v, w * w
    return -((u2 * u2 - 5.0 * u2 + 11.8) + (v2 * v2 - 5.0 * v2) + (w2 * w2 - 5.0 * w2))


#: The tangle cube is drawn at ``scale * x`` so that its surface (which
#: reaches ``|u| = 2.27``) fits in ``[-1, 1]^3`` with a margin.
TANGLE_SCALE = 2.5


@_grid.with_docs
def tangle(*, shape=(64, 64, 64), spacing=None, dtype=np.float32) -> Field:
    """The tangle cube ``u^4 - 5u^2 + v^4 - 5v^2 + w^4 - 5w^2 + 11.8 = 0``.

    Evaluated at ``(u, v, w) = 2.5 * (x, y, z)`` so that the surface fits in
    the domain ``[-1, 1]^3``, and negated so that the solid (where the
    quartic is negative) has positive values: the value is
    ``-(u^4 - 5u^2 + v^4 - 5v^2 + w^4 - 5w^2 + 11.8)``, ``level = 0``. The
    solid is a rounded cubic frame pierced by a tunnel through the centre of
    each face, the six tunnels meeting in the middle: one closed surface of
    genus 5, a test of topology for marching cubes.

    Parameters
    ----------
    %(volume_grid)s

    Returns
    -------
    Field
    """
    return _grid.make("tangle", _tangle_f, dict(scale=TANGLE_SCALE), shape=shape,
                       spacing=spacing, dtype=dtype, domain=_grid.CUBE, level=0.0)


def _marschner_lobb_f(x, y, z, *, f_m, alpha):
    r = np.sqrt(x * x + y * y)
    rho_r = np.cos(2.0 * np.pi * f_m * np.cos(0.5 * np.pi * r))
    return (1.0 - np.sin(0.5 * np.pi * z) + alpha * (1.0 + rho_r)) / (2.0 * (1.0 + alpha))


@_grid.with_docs
def marschner_lobb(*, shape=(41, 41, 41), f_m: float = 6.0, alpha: float = 0.25,
                   spacing=None, dtype=np.float32) -> Field:
    """The Marschner–Lobb test signal for reconstruction filters.

    .. math::

        \\rho(x, y, z) = \\frac{1 - \\sin(\\pi z / 2) + \\alpha (1 + \\rho_r(\\sqrt{x^2 + y^2}))}
                              {2 (1 + \\alpha)},
        \\qquad \\rho_r(r) = \\cos(2 \\pi f_M \\cos(\\pi r / 2))

    on ``[-1, 1]^3`` (x, y, z are the coordinates along axes i, j, k). The
    default 41^3 samples (spacing 0.05) are the paper's sampling. The radial
    rings have a local frequency of ``f_M (pi / 2) sin(pi r / 2)`` cycles per
    unit, up to about 9.4 for ``f_M = 6``: just below the Nyquist frequency
    (10 cycles per unit) of that lattice, so reconstruction filters that blur
    or alias show up as visible errors in the ``level = 0.5`` isosurface.

    Parameters
    ----------
    f_m : float
        Modulation frequency ``f_M`` (6 in the paper).
    alpha : float
        Modulation amplitude (0.25 in the paper), non-negative.
    %(volume_grid)s

    Returns
    -------
    Field
        Values in ``[0, 1]``, ``level = 0.5``.

    References
    ----------
    .. [1] S. R. Marschner and R. J. Lobb, "An evaluation of reconstruction
       filters for volume rendering", Proc. IEEE Visualization '94,
       pp. 100-107, 1994. :doi:`10.1109/VISUAL.1994.346331`
    """
    f_m = as_scalar(f_m, name="f_m", positive=True)
    alpha = as_scalar(alpha, name="alpha", nonnegative=True)
    return _grid.make("marschner_lobb", _marschner_lobb_f, dict(f_m=f_m, alpha=alpha),
                       shape=shape, spacing=spacing, dtype=dtype, domain=_grid.CUBE, level=0.5)


def _topography_f(x, y, *, centers, widths, heights):
    out = 0.0
    for (cx, cy), s, h in zip(centers, widths, heights):
        out = out + h * np.exp(-0.5 * ((x - cx) / s) ** 2) * np.exp(-0.5 * ((y - cy) / s) ** 2)
    return out


@_grid.with_docs
def topography(*, shape=(128, 128), n_hills: int = 12, rng=0, spacing=None,
               dtype=np.float64) -> Field:
    """A terrain: a sum of Gaussian hills and valleys on ``[-1, 1]^2``.

    ``f(x, y) = sum_m h_m exp(-((x - a_m)^2 + (y - b_m)^2) / (2 s_m^2))`` with
    centres ``(a_m, b_m)`` uniform in ``[-0.9, 0.9]^2``, widths ``s_m`` uniform
    in ``[0.1, 0.35]`` and heights ``h_m`` of random sign and magnitude in
    ``[0.3, 1]``, all drawn from ``rng``. ``level = 0`` is "sea level".

    Parameters
    ----------
    n_hills : int
        Number of hills and valleys, >= 1.
    rng : numpy.random.Generator or int or None
        Draws the terrain (default seed 0: the same terrain every call).
    %(image_grid)s

    Returns
    -------
    Field
    """
    n_hills = as_int(n_hills, name="n_hills", low=1)
    gen = as_rng(rng, name="rng")
    centers = gen.uniform(-0.9, 0.9, size=(n_hills, 2))
    widths = gen.uniform(0.1, 0.35, size=n_hills)
    heights = gen.uniform(0.3, 1.0, size=n_hills) * gen.choice([-1.0, 1.0], size=n_hills)
    params = dict(centers=centers, widths=widths, heights=heights)
    return _grid.make("topography", _topography_f, params, shape=shape, spacing=spacing,
                       dtype=dtype, domain=_grid.SQUARE, level=0.0)


def _saddle_f(x, y, *, frequency):
    return np.sin(np.pi * frequency * x) * np.sin(np.pi * frequency * y)


@_grid.with_docs
def saddle(*, shape=(32, 32), frequency: float = 2.0, spacing=None,
           dtype=np.float64) -> Field:
    """A field full of saddles: ``sin(pi a x) sin(pi a y)`` on ``[-1, 1]^2``.

    Its zero set is a grid of straight lines ``x = m / a``, ``y = n / a``
    crossing at saddle points, surrounded by alternating hills and pits. The
    bilinear interpolant of a cell around a crossing is a product too, so
    its saddle value is exactly 0 as well; the level is therefore set just
    above it (``level = 0.01``). With the default grid the 9 crossings inside
    the domain each fall inside a cell (no grid line hits a zero line) whose
    two diagonally opposite corners are above the level and the other two
    below: the ambiguous case of marching squares, 9 times. (A grid whose
    lines pass through the zero lines, such as 33 x 33, has corners on the
    level instead.)

    Parameters
    ----------
    frequency : float
        ``a``: the zero lines are ``1 / a`` apart.
    %(image_grid)s

    Returns
    -------
    Field
        Values in ``[-1, 1]``, ``level = 0.01``.
    """
    frequency = as_scalar(frequency, name="frequency", positive=True)
    return _grid.make("saddle", _saddle_f, dict(frequency=frequency), shape=shape,
                       spacing=spacing, dtype=dtype, domain=_grid.SQUARE, level=0.01)


def _sincos_f(x, y, *, frequency):
    return np.sin(frequency * x) * np.cos(frequency * y)


@_grid.with_docs
def sincos(*, shape=(64, 64), frequency: float = 6.0, spacing=None,
           dtype=np.float64) -> Field:
    """``sin(a x) cos(a y)`` on ``[-1, 1]^2`` (level 0).

    Parameters
    ----------
    frequency : float
        The angular frequency ``a``.
    %(image_grid)s

    Returns
    -------
    Field
        Values in ``[-1, 1]``, ``level = 0``.
    """
    frequency = as_scalar(frequency, name="frequency", positive=True)
    return _grid.make("sincos", _sincos_f, dict(frequency=frequency), shape=shape,
                       spacing=spacing, dtype=dtype, domain=_grid.SQUARE, level=0.0)
