"""Progressive ray casting: a quick preview while the view changes, the full image after.

An interactive view (a camera orbit, a transfer-function editor) must answer at
interactive rates while the user drags, and show the full-quality image once the
user stops. :func:`progressive` yields a sequence of images of the same view: first
a preview rendered at a fraction of the resolution with a longer step along the
rays (the transfer function's opacity is corrected for the step by
:func:`raycast` itself, so the preview has the same overall opacity), enlarged to
the full size, then the full image. A caller shows each image as it comes and
stops iterating when the view changes again.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._jit import parallel_kernel, prange
from volvis_ref._validate import as_int, as_scalar
from volvis_ref.render.camera import Camera
from volvis_ref.render.raycast import _freeze, raycast

__all__ = ["ProgressiveRenderer", "progressive", "scaled_camera"]


def scaled_camera(camera: Camera, factor: int) -> Camera:
    """The same view with an image ``factor`` times smaller along each axis (at least 1 pixel).

    The rays of the small image cover the same field of view: the view angle
    and the parallel scale are kept.
    """
    if not isinstance(camera, Camera):
        raise TypeError(f"camera must be a Camera, got {type(camera).__name__}")
    factor = as_int(factor, name="factor", low=1)
    h, w = camera.image_size
    return Camera(camera.position, camera.focal_point, camera.view_up,
                  projection=camera.projection, view_angle=camera.view_angle,
                  parallel_scale=camera.parallel_scale,
                  image_size=(max(1, -(-h // factor)), max(1, -(-w // factor))))


def _axis_weights(n_small: int, n_big: int):
    """For each of ``n_big`` pixel centres, the two small-image pixels around it and the weight."""
    x = (np.arange(n_big) + 0.5) * n_small / n_big - 0.5
    x = np.clip(x, 0.0, n_small - 1.0)
    i0 = np.minimum(np.floor(x).astype(np.int64), max(n_small - 2, 0))
    return i0, np.minimum(i0 + 1, n_small - 1), x - i0


@parallel_kernel
def _enlarge_kernel(image, r0, r1, tr, c0, c1, tc, out):
    for r in prange(out.shape[0]):
        a, b, t = r0[r], r1[r], tr[r]
        for c in range(out.shape[1]):
            p, q, u = c0[c], c1[c], tc[c]
            for k in range(out.shape[2]):
                top = image[a, p, k] * (1.0 - u) + image[a, q, k] * u
                bottom = image[b, p, k] * (1.0 - u) + image[b, q, k] * u
                out[r, c, k] = top * (1.0 - t) + bottom * t


def _enlarge(image: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Bilinear enlargement of an ``(h, w, c)`` image to ``shape`` (pixel centres aligned)."""
    r0, r1, tr = _axis_weights(image.shape[0], shape[0])
    c0, c1, tc = _axis_weights(image.shape[1], shape[1])
    out = np.empty((shape[0], shape[1], image.shape[2]))
    _enlarge_kernel(np.ascontiguousarray(image, dtype=np.float64), r0, r1, tr, c0, c1, tc, out)
    return out


def _coarse(values: np.ndarray) -> np.ndarray:
    """Means of the 2x2x2 blocks of ``values`` (a trailing odd sample along an axis dropped)."""
    n0, n1, n2 = (n - n % 2 for n in values.shape)
    v = values[:n0, :n1, :n2]
    out = np.zeros((n0 // 2, n1 // 2, n2 // 2), dtype=values.dtype)
    for a in (0, 1):
        for b in (0, 1):
            for c in (0, 1):
                out += v[a::2, b::2, c::2]
    out *= values.dtype.type(0.125)
    return out


class ProgressiveRenderer:
    """Ray casting for an interactive view: a volume and its options fixed, the camera moving.

    Built once per volume and transfer function (an orbit, a camera drag): it
    keeps a copy of the volume at half the resolution (the means of its 2x2x2
    blocks, at their centres), so that a preview reads 8 times less memory. For
    each camera, :meth:`frames` yields the preview (rendered from the half-size
    volume at ``preview_scale`` times fewer pixels per axis, with a step of
    ``preview_step`` voxels of the full volume, enlarged bilinearly) and then
    the full image (:func:`raycast` on the full volume, exactly).

    Parameters
    ----------
    volume : (n0, n1, n2) array_like of float, or Field
        As for :func:`raycast`.
    preview_scale : int, keyword-only
        ``>= 1``.
    preview_step : float, keyword-only
        Step along the preview's rays in units of the full volume's smallest
        spacing, ``>= step``.
    step : float, keyword-only
        Step of the full image.
    spacing, origin, grid : optional, keyword-only
        The volume's geometry, as for :func:`raycast`.
    **raycast_options
        The other options of :func:`raycast`, for both images (jitter for the
        full image only). With ``transfer_function=None`` the preview's grey
        ramp spans the half-size volume's values, which the block means make
        slightly narrower.
    """

    def __init__(self, volume, *, preview_scale: int = 4, preview_step: float = 2.0,
                 step: float = 0.5, spacing=None, origin=None, grid=None, **raycast_options):
        from volvis_ref._geometry import resolve

        self.preview_scale = as_int(preview_scale, name="preview_scale", low=1)
        self.step = as_scalar(step, name="step", positive=True)
        self.preview_step = as_scalar(preview_step, name="preview_step", positive=True)
        if self.preview_step < self.step:
            raise ValueError(f"preview_step must be at least step ({self.step}), "
                             f"got {self.preview_step}")
        for key in ("camera", "volume"):
            if key in raycast_options:
                raise TypeError(f"unexpected keyword argument {key!r}")
        src = getattr(volume, "values", volume)
        small_int = getattr(getattr(src, "dtype", None), "kind", "") in ("b", "i", "u") \
            and src.dtype.itemsize <= 2
        samples = resolve(volume, ndim=3, name="volume", spacing=spacing, origin=origin,
                          grid=grid, dtype=np.float32 if small_int else None,
                          func="ProgressiveRenderer")
        self.values = samples.values
        self.spacing = np.asarray(samples.spacing, dtype=np.float64)
        self.origin = np.asarray(samples.origin, dtype=np.float64)
        self.options = dict(raycast_options)
        self.quick = {k: v for k, v in self.options.items() if k not in ("jitter", "rng")}
        if min(self.values.shape) >= 4:
            self.coarse = _coarse(self.values)
            _freeze(self.coarse)  # its brick ranges, computed once for every preview
            self.coarse_spacing = 2.0 * self.spacing
            self.coarse_origin = self.origin + 0.5 * self.spacing
            self.coarse_step = self.preview_step / 2.0  # in units of the coarse spacing
        else:  # too small to halve: the preview reads the volume itself
            self.coarse, self.coarse_spacing, self.coarse_origin = (
                self.values, self.spacing, self.origin)
            self.coarse_step = self.preview_step

    def preview(self, camera: Camera) -> np.ndarray:
        """The quick image of ``camera``'s view, at the camera's image size."""
        small = raycast(self.coarse, scaled_camera(camera, self.preview_scale),
                        step=self.coarse_step, spacing=self.coarse_spacing,
                        origin=self.coarse_origin, **self.quick)
        return _enlarge(small, camera.image_size)

    def full(self, camera: Camera) -> np.ndarray:
        """The full image: :func:`raycast` of the volume with the options given."""
        return raycast(self.values, camera, step=self.step, spacing=self.spacing,
                       origin=self.origin, **self.options)

    def frames(self, camera: Camera):
        """Yield ``(preview, "preview")`` and then ``(full image, "full")``."""
        if not isinstance(camera, Camera):
            raise TypeError(f"camera must be a Camera, got {type(camera).__name__}")
        yield self.preview(camera), "preview"
        yield self.full(camera), "full"


def progressive(volume, camera, *, preview_scale: int = 4, preview_step: float = 2.0,
                step: float = 0.5, **raycast_options):
    """Yield a fast preview of a ray-cast view, then the full image.

    Parameters
    ----------
    volume, camera
        As for :func:`raycast`.
    preview_scale : int, keyword-only
        The preview has ``preview_scale`` times fewer pixels along each axis
        (``>= 1``; 1 renders the preview at full size).
    preview_step : float, keyword-only
        Step along the preview's rays, in units of the smallest voxel
        spacing as ``step`` (``>= step``).
    step : float, keyword-only
        Step of the full image.
    **raycast_options
        Passed to :func:`raycast` for both images (``transfer_function``,
        ``mode``, ``spacing``, ``shading``, ...). Jitter, if asked for, is
        used for the full image only. For many views of one volume, build a
        :class:`ProgressiveRenderer` once instead.

    Yields
    ------
    (image, quality) : ((H, W, 4) or (H, W, 3) float64, str)
        ``quality`` is ``"preview"`` (rendered from the volume at half its
        resolution, enlarged bilinearly to the camera's image size; see
        :class:`ProgressiveRenderer`) and then ``"full"``.

    Examples
    --------
    >>> import volvis_ref as vr
    >>> vol = vr.datasets.sphere(shape=(32, 32, 32))
    >>> cam = vr.render.Camera((0, 0, -4), (0, 0, 0), (1, 0, 0), image_size=(64, 64))
    >>> [(img.shape, q) for img, q in vr.render.progressive(vol, cam)]
    [((64, 64, 4), 'preview'), ((64, 64, 4), 'full')]
    """
    renderer = ProgressiveRenderer(volume, preview_scale=preview_scale,
                                   preview_step=preview_step, step=step, **raycast_options)
    yield from renderer.frames(camera)
