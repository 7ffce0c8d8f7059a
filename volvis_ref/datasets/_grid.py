"""The grid under every synthetic field: its layout over a domain, and the closed-form function.

:func:`make` samples a formula on the grid that ``shape`` and ``spacing``
give over a domain (see :mod:`volvis_ref.datasets` for the rule) and wraps
it as a Field whose ``function`` is the formula itself (:class:`Analytic`).
:data:`DOCS` holds the descriptions of the parameters every generator takes
alike, put in place by :func:`volvis_ref._docstrings.fill`.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._docstrings import fill
from volvis_ref._validate import as_float_dtype, as_points, as_shape, as_vector
from volvis_ref.field import Field

__all__ = ["CUBE", "SQUARE", "DOCS", "with_docs", "Analytic", "layout",
           "on_axes", "make"]

#: The natural domains: ``[-1, 1]^3`` for the volumes, ``[-1, 1]^2`` for the images.
CUBE = np.array([[-1.0, 1.0]] * 3)
SQUARE = np.array([[-1.0, 1.0]] * 2)

_GRID = """
    shape : ({d},) tuple of int
        Samples per axis over the domain ``[-1, 1]^{d}`` (see :mod:`volvis_ref.datasets`).
    spacing : ({d},) array_like of float, optional
        Grid spacing; the grid is then centred on the coordinate origin.
    dtype : float32 or float64
        Type of the values (computed in float64, rounded once)."""

#: Parameter descriptions shared by the generators (``%(key)s`` in their docstrings).
DOCS = {
    "volume_grid": _GRID.format(d=3),
    "image_grid": _GRID.format(d=2),
    "rng": """
    rng : numpy.random.Generator or int or None
        Source of the random draws; the default seed 0 gives the same result
        on every call, a Generator fresh draws.""",
}

#: The decorator that puts :data:`DOCS` in place.
with_docs = fill(DOCS)


class Analytic:
    """A closed-form field ``f(points (n, ndim)) -> (n,)`` float64.

    ``formula(x, y[, z], **params)`` works on broadcastable coordinate arrays,
    so the same code evaluates scattered points (columns of ``points``) and a
    whole grid (per-axis coordinates broadcast against each other).
    """

    __slots__ = ("name", "ndim", "_formula", "_params")

    def __init__(self, name: str, ndim: int, formula, params: dict):
        self.name = name
        self.ndim = ndim
        self._formula = formula
        self._params = params

    def __call__(self, points) -> np.ndarray:
        p = as_points(points, name="points", dim=self.ndim)
        out = self._formula(*(p[:, a] for a in range(self.ndim)), **self._params)
        return np.ascontiguousarray(np.broadcast_to(np.asarray(out, dtype=np.float64), (len(p),)))

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={_short(v)}" for k, v in self._params.items())
        return f"<analytic {self.name}({args})>"


def _short(v):
    if isinstance(v, np.ndarray):
        return f"array{v.shape}" if v.size > 3 else repr(v.tolist())
    return repr(v)


def layout(shape, spacing, domain: np.ndarray):
    """Validated ``(shape, spacing, origin, axes)`` of a grid over ``domain`` (d, 2)."""
    d = len(domain)
    shape = as_shape(shape, name="shape", ndim=d, min_size=2)
    n = np.asarray(shape, dtype=np.float64)
    lo, hi = domain[:, 0], domain[:, 1]
    if spacing is None:
        spacing = (hi - lo) / (n - 1)
        origin = lo.copy()
    else:
        spacing = as_vector(spacing, d, name="spacing", positive=True)
        origin = 0.5 * (lo + hi) - 0.5 * (n - 1) * spacing
    axes = [origin[a] + np.arange(m) * spacing[a] for a, m in enumerate(shape)]
    return shape, spacing, origin, axes


def on_axes(formula, axes, params):
    """``formula`` on the grid spanned by the 1D coordinate arrays ``axes``."""
    d = len(axes)
    coords = [ax.reshape([-1 if b == a else 1 for b in range(d)]) for a, ax in enumerate(axes)]
    return np.broadcast_to(formula(*coords, **params), tuple(len(ax) for ax in axes))


def make(name, formula, params, *, shape, spacing, dtype, domain, level) -> Field:
    dt = as_float_dtype(dtype)
    shape, spacing, origin, axes = layout(shape, spacing, domain)
    fn = Analytic(name, len(domain), formula, params)
    values = np.ascontiguousarray(on_axes(formula, axes, params), dtype=dt)
    return Field._wrap(values, spacing=spacing, origin=origin, name=name, function=fn,
                       level=level)
