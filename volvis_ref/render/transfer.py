"""Transfer functions: from a sample's value (and gradient) to colour and opacity.

A transfer function (TF) says how much light each sample of a volume emits
(its colour, RGB in ``[0, 1]``) and how much it absorbs (its opacity, in
``[0, 1]``). Ray casting (:func:`volvis_ref.render.raycast`) and slice
rendering (:func:`volvis_ref.render.render_slices`) read a TF through a
lookup table (:meth:`TransferFunction1D.to_lut`), so every TF object has

``ndim``
    1 (value only) or 2 (value x gradient magnitude);
``reference_step``
    the physical length of ray segment for which the stored opacities hold.
    A renderer that samples every ``step`` uses the corrected opacity
    ``1 - (1 - alpha) ** (step / reference_step)`` (:func:`correct_opacity`),
    so the picture does not get darker when the step gets smaller;
``to_lut(...)``
    the table the renderers sample: ``(lut (n, 4), lo, hi)`` for 1D,
    ``(lut (nv, ng, 4), lo, hi, glo, ghi)`` for 2D; entry ``k`` of an axis
    sits at ``lo + k * (hi - lo) / (n - 1)``, values outside ``[lo, hi]`` are
    clamped to the ends.

Design helpers: :func:`histogram` (value histogram) and
:func:`joint_histogram` (value x gradient magnitude, the space of the 2D TF
widgets), both with log-scaled counts on request.

References
----------
.. [1] M. Levoy, "Display of surfaces from volume data", IEEE Computer
   Graphics and Applications 8(3), 29-37, 1988. :doi:`10.1109/38.511`
.. [2] G. Kindlmann and J. W. Durkin, "Semi-automatic generation of transfer
   functions for direct volume rendering", Proc. IEEE Symposium on Volume
   Visualization, 79-86, 1998. :doi:`10.1145/288126.288167`
.. [3] J. Kniss, G. Kindlmann and C. Hansen, "Multidimensional transfer
   functions for interactive volume rendering", IEEE TVCG 8(3), 270-285,
   2002. :doi:`10.1109/TVCG.2002.1021579`
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass

import numpy as np

from volvis_ref._geometry import resolve
from volvis_ref._validate import (
    as_array,
    as_choice,
    as_int,
    as_scalar,
    as_shape,
    as_vector,
    describe,
    read_only,
)

__all__ = [
    "TransferFunction1D",
    "TransferFunction2D",
    "RectangleWidget",
    "TriangleWidget",
    "PRESETS",
    "correct_opacity",
    "histogram",
    "joint_histogram",
]


# --------------------------------------------------------------------------- helpers

def correct_opacity(alpha, *, step: float, reference_step: float = 1.0) -> np.ndarray:
    """Opacity of a ray segment of length ``step`` from the opacity per ``reference_step``.

    ``1 - (1 - alpha) ** (step / reference_step)``: the transmittance
    ``1 - alpha`` of a homogeneous segment multiplies along the ray, so a
    segment ``k`` times longer lets through ``(1 - alpha) ** k``.

    Parameters
    ----------
    alpha : array_like of float in [0, 1]
    step, reference_step : float, positive, keyword-only

    Returns
    -------
    float64 ndarray of alpha's shape
    """
    a = _query(alpha, "alpha")
    step = as_scalar(step, name="step", positive=True)
    reference_step = as_scalar(reference_step, name="reference_step", positive=True)
    if np.any(np.isnan(a)) or np.any((a < 0) | (a > 1)):
        raise ValueError("alpha must lie in [0, 1]")
    return 1.0 - np.power(1.0 - a, step / reference_step)


def _control_values(values, name="values") -> np.ndarray:
    v = as_array(values, name=name, ndim=1, dtype=np.float64)
    if v.shape[0] < 2:
        raise ValueError(f"{name} must hold at least 2 control points, got {v.shape[0]}")
    d = np.diff(v)
    if np.any(d <= 0):
        k = int(np.argmax(d <= 0))
        what = "duplicate" if d[k] == 0 else "unsorted"
        raise ValueError(f"{name} must be strictly increasing, got {what} control points "
                         f"{v[k]!r} and {v[k + 1]!r} at positions {k} and {k + 1}")
    return v


def _unit_interval(arr: np.ndarray, name: str) -> np.ndarray:
    bad = (arr < 0.0) | (arr > 1.0)
    if np.any(bad):
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ValueError(f"{name} must lie in [0, 1], got {arr[idx]!r} at index "
                         f"{idx if len(idx) > 1 else idx[0]}")
    return arr


def _colors(colors, m: int | None, name="colors") -> np.ndarray:
    c = as_array(colors, name=name, ndim=2, dtype=np.float64)
    if c.shape[1] != 3:
        raise ValueError(f"{name} must have shape (m, 3) (RGB rows), got {describe(c)}")
    if m is not None and c.shape[0] != m:
        raise ValueError(f"{name} must have one row per control point ({m}), got {c.shape[0]}")
    return _unit_interval(c, name)


def _opacities(opacities, m: int | None, name="opacities") -> np.ndarray:
    a = as_array(opacities, name=name, ndim=1, dtype=np.float64)
    if m is not None and a.shape[0] != m:
        raise ValueError(f"{name} must have one entry per control point ({m}), "
                         f"got {a.shape[0]}")
    return _unit_interval(a, name)


def _query(x, name) -> np.ndarray:
    """Query values of any shape (empty allowed), float64; NaN allowed, infinity not."""
    arr = np.asarray(x) if isinstance(x, (list, tuple)) else x
    if isinstance(arr, np.ndarray) and arr.size == 0:
        as_array(np.zeros(1, dtype=arr.dtype if arr.dtype != object else np.float64),
                 name=name)
        return np.zeros(arr.shape, dtype=np.float64)
    return as_array(x, name=name, dtype=np.float64, finite=True, allow_nan=True)


# --------------------------------------------------------------------------- 1D

#: Preset control points on the unit interval: name -> (t, rgb, alpha). They
#: are mapped to ``[lo, hi]`` by :meth:`TransferFunction1D.preset`; the CT
#: presets are placed for ``lo, hi = -1000, 1000``, the range of
#: :func:`volvis_ref.datasets.phantom` (air -1000, fluid 0, soft tissue 100,
#: vessel 300, bone 1000, i.e. t = 0, 0.5, 0.55, 0.65, 1).
PRESETS = {
    "grey": (
        [0.0, 1.0],
        [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]],
        [0.0, 1.0],
    ),
    "hot": (
        [0.0, 0.35, 0.7, 1.0],
        [[0.0, 0.0, 0.0], [0.9, 0.0, 0.0], [1.0, 0.9, 0.0], [1.0, 1.0, 1.0]],
        [0.0, 0.3, 0.7, 1.0],
    ),
    # Only bone (>= ~650 HU) is visible, ivory and nearly opaque.
    "ct-bone": (
        [0.0, 0.78, 0.85, 1.0],
        [[0.0, 0.0, 0.0], [0.9, 0.8, 0.6], [1.0, 0.95, 0.85], [1.0, 1.0, 1.0]],
        [0.0, 0.0, 0.8, 0.95],
    ),
    # A faint skin-coloured soft tissue (100 HU), a little fluid (0 HU), red
    # contrast-filled vessels (300 HU) and white bone (1000 HU).
    "ct-soft-tissue": (
        [0.0, 0.45, 0.5, 0.525, 0.55, 0.575, 0.6, 0.65, 0.7, 0.8, 1.0],
        [[0.0, 0.0, 0.0], [0.2, 0.3, 0.8], [0.3, 0.5, 1.0], [0.8, 0.6, 0.5],
         [0.95, 0.7, 0.55], [0.95, 0.7, 0.55], [0.9, 0.2, 0.15], [0.9, 0.1, 0.1],
         [0.9, 0.2, 0.15], [1.0, 0.95, 0.85], [1.0, 1.0, 1.0]],
        [0.0, 0.0, 0.02, 0.0, 0.03, 0.0, 0.0, 0.5, 0.0, 0.6, 0.9],
    ),
}


class TransferFunction1D:
    """A piecewise-linear 1D transfer function: value -> RGBA.

    Parameters
    ----------
    values : (m,) array_like of float
        Control-point positions, strictly increasing, finite, ``m >= 2``.
    colors : (m, 3) array_like of float in [0, 1]
        RGB at each control point.
    opacities : (m,) array_like of float in [0, 1]
        Opacity at each control point, per ``reference_step`` of ray length.
    reference_step : float, keyword-only
        Physical ray length for which ``opacities`` hold (default 1).

    Attributes
    ----------
    values, colors, opacities : read-only float64 arrays (copies)
    reference_step : float
    ndim : int
        1.
    lo, hi : float
        ``values[0]`` and ``values[-1]``.

    Notes
    -----
    Colour and opacity are interpolated linearly between neighbouring
    control points, independently (non-premultiplied); below ``values[0]``
    and above ``values[-1]`` they are constant (clamped). The function is
    exact at the control points. NaN values give NaN RGBA.

    Examples
    --------
    >>> tf = TransferFunction1D([0.0, 1.0], [[0, 0, 0], [1, 1, 1]], [0.0, 0.5])
    >>> tf([0.5])
    array([[0.5 , 0.5 , 0.5 , 0.25]])
    """

    ndim = 1

    def __init__(self, values, colors, opacities, *, reference_step: float = 1.0):
        v = _control_values(values)
        self.values = read_only(v.copy())
        self.colors = read_only(_colors(colors, len(v)).copy())
        self.opacities = read_only(_opacities(opacities, len(v)).copy())
        self.reference_step = as_scalar(reference_step, name="reference_step", positive=True)

    @property
    def lo(self) -> float:
        return float(self.values[0])

    @property
    def hi(self) -> float:
        return float(self.values[-1])

    def __repr__(self) -> str:
        return (f"TransferFunction1D({len(self.values)} control points on "
                f"[{self.lo:g}, {self.hi:g}], reference_step={self.reference_step:g})")

    def __call__(self, x) -> np.ndarray:
        """RGBA at the values ``x``.

        Parameters
        ----------
        x : array_like of float, any shape
            Values; NaN allowed (gives NaN), infinity rejected.

        Returns
        -------
        (*x.shape, 4) float64
            ``[..., :3]`` the colour, ``[..., 3]`` the opacity.
        """
        shape = np.shape(x)
        q = _query(x, "x")
        flat = q.ravel()
        out = np.empty((flat.size, 4))
        for c in range(3):
            out[:, c] = np.interp(flat, self.values, self.colors[:, c])
        out[:, 3] = np.interp(flat, self.values, self.opacities)
        return out.reshape(tuple(shape) + (4,))

    def to_lut(self, n: int = 256):
        """A lookup table of ``n`` RGBA entries evenly spaced over ``[lo, hi]``.

        Parameters
        ----------
        n : int
            Number of entries, ``>= 2``.

        Returns
        -------
        lut : (n, 4) float64
            ``lut[k] = self(lo + k * (hi - lo) / (n - 1))``.
        lo, hi : float
            The value range the table covers; renderers clamp outside it.
        """
        n = as_int(n, name="n", low=2)
        x = np.linspace(self.lo, self.hi, n)
        return self(x), self.lo, self.hi

    def with_reference_step(self, reference_step: float) -> TransferFunction1D:
        """The same control points with another ``reference_step``."""
        return TransferFunction1D(self.values, self.colors, self.opacities,
                                  reference_step=reference_step)

    @classmethod
    def preset(cls, name: str, lo: float = -1000.0, hi: float = 1000.0, *,
               reference_step: float = 1.0) -> TransferFunction1D:
        """A named preset stretched over ``[lo, hi]``.

        Parameters
        ----------
        name : {"grey", "hot", "ct-bone", "ct-soft-tissue"}
            ``"grey"``: black to white, opacity ramp 0 -> 1. ``"hot"``: black,
            red, yellow, white with rising opacity. ``"ct-bone"``: only the
            top 20 % of the range (bone) visible. ``"ct-soft-tissue"``: faint
            skin, a trace of fluid, red vessels and white bone. The CT presets
            are tuned for :func:`volvis_ref.datasets.phantom` with the default
            ``lo, hi = -1000, 1000``.
        lo, hi : float
            The value range, ``lo < hi``.
        reference_step : float, keyword-only

        Returns
        -------
        TransferFunction1D
        """
        name = as_choice(name, tuple(PRESETS), name="name")
        lo = as_scalar(lo, name="lo")
        hi = as_scalar(hi, name="hi")
        if not hi > lo:
            raise ValueError(f"hi must be greater than lo, got lo={lo}, hi={hi}")
        t, rgb, alpha = PRESETS[name]
        return cls(lo + np.asarray(t) * (hi - lo), rgb, alpha, reference_step=reference_step)

    @classmethod
    def from_colormap(cls, cmap: str, lo: float, hi: float, *, opacity="ramp",
                      n_points: int = 33, reference_step: float = 1.0) -> TransferFunction1D:
        """A TF whose colours follow a matplotlib colormap over ``[lo, hi]``.

        Parameters
        ----------
        cmap : str
            A matplotlib colormap name (``"viridis"``, ``"bone"``, ...).
        lo, hi : float
            The value range, ``lo < hi``.
        opacity : float in [0, 1], "ramp", or (k,) array_like of float in [0, 1]
            Constant opacity; ``"ramp"`` for a linear ramp from 0 at ``lo``
            to 1 at ``hi``; or ``k >= 2`` opacities at evenly spaced values
            over ``[lo, hi]`` (interpolated linearly).
        n_points : int
            Number of control points the colormap is sampled at (>= 2).
        reference_step : float, keyword-only

        Returns
        -------
        TransferFunction1D
        """
        if not isinstance(cmap, str):
            raise TypeError(f"cmap must be the name of a matplotlib colormap, got {describe(cmap)}")
        lo = as_scalar(lo, name="lo")
        hi = as_scalar(hi, name="hi")
        if not hi > lo:
            raise ValueError(f"hi must be greater than lo, got lo={lo}, hi={hi}")
        n_points = as_int(n_points, name="n_points", low=2)
        import matplotlib

        try:
            colormap = matplotlib.colormaps[cmap]
        except KeyError:
            raise ValueError(f"cmap must be a matplotlib colormap name, got {cmap!r}") from None
        t = np.linspace(0.0, 1.0, n_points)
        rgb = np.clip(np.asarray(colormap(t))[:, :3], 0.0, 1.0)
        if isinstance(opacity, str):
            as_choice(opacity, ("ramp",), name="opacity")
            alpha = t.copy()
        elif isinstance(opacity, numbers.Real) and not isinstance(opacity, bool):
            a = as_scalar(opacity, name="opacity", low=0.0, high=1.0)
            alpha = np.full(n_points, a)
        else:
            k = _opacities(opacity, None, name="opacity")
            if len(k) < 2:
                raise ValueError("opacity must hold at least 2 values when it is an array")
            alpha = np.interp(t, np.linspace(0.0, 1.0, len(k)), k)
        return cls(lo + t * (hi - lo), rgb, alpha, reference_step=reference_step)


# --------------------------------------------------------------------------- 2D

def _widget_common(color, opacity, gradient_range):
    color = _unit_interval(as_vector(color, 3, name="color"), "color")
    opacity = as_scalar(opacity, name="opacity", low=0.0, high=1.0)
    g = as_vector(gradient_range, 2, name="gradient_range", nonnegative=True)
    if not g[1] > g[0]:
        raise ValueError(f"gradient_range must be (low, high) with low < high, got {g.tolist()}")
    return color, opacity, (float(g[0]), float(g[1]))


@dataclass(frozen=True, init=False)
class RectangleWidget:
    """A box in (value, gradient magnitude): constant colour and opacity inside.

    Parameters
    ----------
    value_range : (2,) float
        ``(v0, v1)``, ``v0 < v1``.
    gradient_range : (2,) float
        ``(g0, g1)``, ``0 <= g0 < g1``.
    color : (3,) float in [0, 1]
    opacity : float in [0, 1]

    The box is closed: points on its border are inside.
    """

    value_range: tuple
    gradient_range: tuple
    color: np.ndarray
    opacity: float

    def __init__(self, value_range, gradient_range, color, opacity):
        v = as_vector(value_range, 2, name="value_range")
        if not v[1] > v[0]:
            raise ValueError(f"value_range must be (low, high) with low < high, got {v.tolist()}")
        color, opacity, g = _widget_common(color, opacity, gradient_range)
        object.__setattr__(self, "value_range", (float(v[0]), float(v[1])))
        object.__setattr__(self, "gradient_range", g)
        object.__setattr__(self, "color", read_only(color))
        object.__setattr__(self, "opacity", opacity)

    def weight(self, v: np.ndarray, g: np.ndarray) -> np.ndarray:
        """The widget's opacity at values ``v`` and gradient magnitudes ``g`` (same shape)."""
        (v0, v1), (g0, g1) = self.value_range, self.gradient_range
        inside = (v >= v0) & (v <= v1) & (g >= g0) & (g <= g1)
        return np.where(inside, self.opacity, 0.0)


@dataclass(frozen=True, init=False)
class TriangleWidget:
    """Levoy's isovalue-contour widget: a triangle with its apex at ``(value, 0)``.

    At gradient magnitude ``g`` the widget covers the values within
    ``half_width * g / g1`` of ``value`` (``g1 = gradient_range[1]``), with
    opacity ``opacity * (1 - |v - value| / (half_width * g / g1))`` falling
    linearly from the centre line to the sides, and 0 for ``g`` outside
    ``gradient_range``. Boundaries between materials, where the gradient is
    large, thus keep a nearly constant thickness in space ([1]_, [3]_); at
    ``g = 0`` only ``v == value`` is covered.

    Parameters
    ----------
    value : float
        The isovalue at the apex.
    half_width : float
        Half the base of the triangle (at ``g = g1``), positive.
    gradient_range : (2,) float
        ``(g0, g1)``, ``0 <= g0 < g1``.
    color : (3,) float in [0, 1]
    opacity : float in [0, 1]
    """

    value: float
    half_width: float
    gradient_range: tuple
    color: np.ndarray
    opacity: float

    def __init__(self, value, half_width, gradient_range, color, opacity):
        value = as_scalar(value, name="value")
        half_width = as_scalar(half_width, name="half_width", positive=True)
        color, opacity, g = _widget_common(color, opacity, gradient_range)
        object.__setattr__(self, "value", value)
        object.__setattr__(self, "half_width", half_width)
        object.__setattr__(self, "gradient_range", g)
        object.__setattr__(self, "color", read_only(color))
        object.__setattr__(self, "opacity", opacity)

    def weight(self, v: np.ndarray, g: np.ndarray) -> np.ndarray:
        """The widget's opacity at values ``v`` and gradient magnitudes ``g`` (same shape)."""
        g0, g1 = self.gradient_range
        width = self.half_width * g / g1
        dist = np.abs(v - self.value)
        with np.errstate(divide="ignore", invalid="ignore"):
            ramp = np.where(width > 0, 1.0 - dist / np.where(width > 0, width, 1.0),
                            np.where(dist == 0, 1.0, 0.0))
        inside = (g >= g0) & (g <= g1)
        return np.where(inside, self.opacity * np.clip(ramp, 0.0, 1.0), 0.0)


_WIDGETS = (RectangleWidget, TriangleWidget)


class TransferFunction2D:
    """A 2D transfer function over (value, gradient magnitude), a sum of widgets.

    Parameters
    ----------
    widgets : sequence of RectangleWidget or TriangleWidget
        At least one.
    value_range : (2,) float, keyword-only
        ``(lo, hi)``: the value range the lookup table covers.
    gradient_range : (2,) float, keyword-only
        ``(glo, ghi)``, ``0 <= glo < ghi``: the gradient magnitudes it covers.
    reference_step : float, keyword-only
        Ray length for which the opacities hold (default 1).

    Notes
    -----
    At a point ``(v, g)`` widget ``w`` has opacity ``a_w(v, g)`` and colour
    ``c_w``. The TF's opacity is ``min(1, sum_w a_w)`` and its colour the
    opacity-weighted mean ``sum_w a_w c_w / sum_w a_w`` (black where no
    widget covers the point). ``__call__`` evaluates this exactly; the
    renderers use :meth:`to_lut`, sampled on a grid over ``value_range`` x
    ``gradient_range`` (values outside are clamped to the ranges).

    Attributes
    ----------
    widgets : tuple
    value_range, gradient_range : (2,) tuples of float
    reference_step : float
    ndim : int
        2.
    """

    ndim = 2

    def __init__(self, widgets, *, value_range, gradient_range, reference_step: float = 1.0):
        if isinstance(widgets, _WIDGETS):
            widgets = (widgets,)
        try:
            widgets = tuple(widgets)
        except TypeError:
            raise TypeError(f"widgets must be a sequence of RectangleWidget/TriangleWidget, "
                            f"got {describe(widgets)}") from None
        if not widgets:
            raise ValueError("widgets must hold at least one widget")
        for k, w in enumerate(widgets):
            if not isinstance(w, _WIDGETS):
                raise TypeError(f"widgets[{k}] must be a RectangleWidget or TriangleWidget, "
                                f"got {describe(w)}")
        v = as_vector(value_range, 2, name="value_range")
        if not v[1] > v[0]:
            raise ValueError(f"value_range must be (lo, hi) with lo < hi, got {v.tolist()}")
        g = as_vector(gradient_range, 2, name="gradient_range", nonnegative=True)
        if not g[1] > g[0]:
            raise ValueError(f"gradient_range must be (lo, hi) with lo < hi, got {g.tolist()}")
        self.widgets = widgets
        self.value_range = (float(v[0]), float(v[1]))
        self.gradient_range = (float(g[0]), float(g[1]))
        self.reference_step = as_scalar(reference_step, name="reference_step", positive=True)

    def __repr__(self) -> str:
        return (f"TransferFunction2D({len(self.widgets)} widgets, value_range="
                f"{self.value_range}, gradient_range={self.gradient_range})")

    def _evaluate(self, v: np.ndarray, g: np.ndarray) -> np.ndarray:
        total = np.zeros(v.shape)
        rgb = np.zeros(v.shape + (3,))
        for w in self.widgets:
            a = w.weight(v, g)
            total += a
            rgb += a[..., None] * w.color
        with np.errstate(invalid="ignore", divide="ignore"):
            rgb = np.where(total[..., None] > 0, rgb / np.where(total > 0, total, 1.0)[..., None],
                           0.0)
        out = np.empty(v.shape + (4,))
        out[..., :3] = rgb
        out[..., 3] = np.minimum(total, 1.0)
        nan = np.isnan(v) | np.isnan(g)
        out[nan] = np.nan
        return out

    def __call__(self, values, gradient_magnitudes) -> np.ndarray:
        """RGBA at ``values`` and ``gradient_magnitudes`` (broadcast together).

        Returns
        -------
        (*shape, 4) float64
            NaN where either input is NaN.
        """
        v = _query(values, "values")
        g = _query(gradient_magnitudes, "gradient_magnitudes")
        try:
            v, g = np.broadcast_arrays(v, g)
        except ValueError:
            raise ValueError(f"values and gradient_magnitudes must broadcast together, got "
                             f"shapes {v.shape} and {g.shape}") from None
        if np.any(g < 0):
            raise ValueError("gradient_magnitudes must be non-negative")
        return self._evaluate(v, g)

    def to_lut(self, n_value: int = 128, n_gradient: int = 64):
        """A lookup table over ``value_range`` x ``gradient_range``.

        Returns
        -------
        lut : (n_value, n_gradient, 4) float64
            ``lut[a, b] = self(lo + a (hi - lo) / (n_value - 1),
            glo + b (ghi - glo) / (n_gradient - 1))``.
        lo, hi, glo, ghi : float
        """
        nv = as_int(n_value, name="n_value", low=2)
        ng = as_int(n_gradient, name="n_gradient", low=2)
        lo, hi = self.value_range
        glo, ghi = self.gradient_range
        v = np.linspace(lo, hi, nv)[:, None]
        g = np.linspace(glo, ghi, ng)[None, :]
        v, g = np.broadcast_arrays(v, g)
        return self._evaluate(v, g), lo, hi, glo, ghi


# --------------------------------------------------------------------------- histograms

def _range(value_range, data, name):
    if value_range is None:
        finite = data[np.isfinite(data)]
        if finite.size == 0:
            raise ValueError(f"cannot choose {name}: the data has no finite values")
        lo, hi = float(finite.min()), float(finite.max())
        if lo == hi:
            lo, hi = lo - 0.5, hi + 0.5
        return lo, hi
    r = as_vector(value_range, 2, name=name)
    if not r[1] > r[0]:
        raise ValueError(f"{name} must be (lo, hi) with lo < hi, got {r.tolist()}")
    return float(r[0]), float(r[1])


def _scale(counts: np.ndarray, log: bool) -> np.ndarray:
    if not isinstance(log, (bool, np.bool_)):
        raise TypeError(f"log must be True or False, got {describe(log)}")
    return np.log10(1.0 + counts) if log else counts


def histogram(volume, bins: int = 256, *, value_range=None, log: bool = False):
    """Histogram of the finite samples of a volume (or any array).

    Parameters
    ----------
    volume : array_like of float, any shape
        NaN samples are skipped; infinity is rejected.
    bins : int
        Number of equal-width bins, >= 1.
    value_range : (2,) float, optional, keyword-only
        ``(lo, hi)``; default the min and max of the finite samples.
        Samples outside are not counted.
    log : bool, keyword-only
        Return ``log10(1 + counts)`` (float64) instead of the counts.

    Returns
    -------
    counts : (bins,) int64, or float64 when ``log``
        Same as ``numpy.histogram`` (the last bin includes ``hi``).
    edges : (bins + 1,) float64
    """
    data = as_array(volume, name="volume", dtype=np.float64, allow_nan=True)
    bins = as_int(bins, name="bins", low=1)
    lo, hi = _range(value_range, data, "value_range")
    finite = data[np.isfinite(data)]
    counts, edges = np.histogram(finite, bins=bins, range=(lo, hi))
    return _scale(counts.astype(np.int64), log), edges


def joint_histogram(volume, *, spacing=None, bins=(128, 64), value_range=None,
                    gradient_range=None, log: bool = False):
    """2D histogram of (value, gradient magnitude) over the samples of a volume.

    The space of 2D transfer functions: homogeneous materials gather in
    spots at ``g ~ 0``, and the boundary between two materials of values
    ``a`` and ``b`` draws an arch from ``(a, 0)`` to ``(b, 0)`` ([2]_).

    Parameters
    ----------
    volume : (n0, n1, n2) array_like of float, or Field
        Samples with NaN are skipped (and so are the samples whose gradient
        is NaN because a neighbour is).
    spacing : float or (3,) float, optional, keyword-only
        Grid spacing (default: the Field's, or 1): gradients are in value
        units per length.
    bins : int or (2,) int, keyword-only
        Bins along value and gradient magnitude.
    value_range, gradient_range : (2,) float, optional, keyword-only
        Default: min and max of the finite values and gradient magnitudes.
    log : bool, keyword-only
        Return ``log10(1 + counts)``.

    Returns
    -------
    counts : (bins_v, bins_g) int64, or float64 when ``log``
        Same as ``numpy.histogram2d(values, gradient_magnitudes, ...)``.
    value_edges : (bins_v + 1,) float64
    gradient_edges : (bins_g + 1,) float64

    See Also
    --------
    volvis_ref.interpolate.gradient : the central differences used here.
    """
    from volvis_ref.interpolate import gradient

    samples = resolve(volume, ndim=3, name="volume", spacing=spacing, finite=True,
                      allow_nan=True, func="joint_histogram")
    vol = samples.values
    nb = as_shape(bins, name="bins", ndim=(1, 2), min_size=1)
    if len(nb) == 1:
        nb = nb * 2
    g = gradient(vol, spacing=samples.spacing)
    gm = np.sqrt(np.sum(g * g, axis=-1)).ravel()
    v = vol.astype(np.float64).ravel()
    ok = np.isfinite(v) & np.isfinite(gm)
    v, gm = v[ok], gm[ok]
    if v.size == 0:
        raise ValueError("volume has no finite samples")
    vr = _range(value_range, v, "value_range")
    gr = _range(gradient_range, gm, "gradient_range")
    counts, ve, ge = np.histogram2d(v, gm, bins=nb, range=(vr, gr))
    return _scale(counts.astype(np.int64), log), ve, ge
