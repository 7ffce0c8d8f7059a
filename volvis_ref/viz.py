"""3D views of the library's objects with PyVista (VTK): depth-buffered, interactive
in JupyterLab, and a deterministic off-screen picture everywhere else.

* :func:`show` draws one object or a list of them in one scene and shows it: in
  JupyterLab with PyVista's ``trame`` backend when that is installed
  (``pip install 'volvis[jupyter]'``), in a window when a display is available,
  and otherwise (off-screen, ``PYVISTA_OFF_SCREEN=true``, no display, no trame)
  as a picture, the one :func:`screenshot` takes.
* :func:`screenshot` renders off-screen and returns the picture as an
  ``(H, W, 3)`` uint8 array; the same input gives the same array.
* :func:`plotter` builds the scene and returns the ``pyvista.Plotter``
  without showing it, to add to it with PyVista's own calls.

What can be drawn
-----------------
=========================================  ==============================================
object                                     drawn as
=========================================  ==============================================
:class:`~volvis_ref.mesh.Mesh`             smooth-shaded triangles (Gouraud with the
                                           mesh's normals when it has them)
:class:`~volvis_ref.Field`, 3D             ``mode="slices"``: three orthogonal slices
                                           through ``point`` coloured by value, not lit;
                                           ``"isosurface"``: the surface ``value = level``
                                           (:func:`volvis_ref.contour.marching_cubes`);
                                           ``"volume"``: VTK's volume rendering; each with
                                           the outline of the grid's box
:class:`~volvis_ref.Field`, 2D             the image in the plane axis 2 = 0, coloured by
                                           value, seen from above
:class:`~volvis_ref.mesh.Polylines`        lines (2D ones in the plane axis 2 = 0), e.g.
                                           what :func:`~volvis_ref.contour.marching_squares`
                                           returns (a list of them for several levels)
``(n, 3)`` ndarray                         a point cloud; ``normals=`` adds one arrow
                                           per point
:class:`~volvis_ref.render.Camera`         its viewing frustum: the eye, the edges to the
                                           image's corners at the focal distance, the
                                           image rectangle and a tick on its top edge
                                           (the ``up`` direction)
``pyvista.DataSet``                        as PyVista draws it; a ``PolyData`` of vertices
                                           only is a point cloud (its ``"Normals"`` drawn
                                           as arrows, as :mod:`volvis_ref.interop` stores
                                           them)
list or tuple of the above                 all of them in one scene
=========================================  ==============================================

``camera=`` (a :class:`~volvis_ref.render.Camera`) views the scene through that
camera instead of the automatic view: the same position, focal point, up
direction, projection, view angle and parallel scale (the Camera follows VTK's
conventions, so a point lands on the pixel :meth:`Camera.project
<volvis_ref.render.Camera.project>` gives), and by default its image size.

Axes and colours
----------------
The library's axis order is kept: a point ``(p0, p1, p2)`` (and the sample
``values[i, j, k]`` at ``origin + (i, j, k) * spacing``) is drawn at PyVista's
``x = p0, y = p1, z = p2``; nothing is flipped. The axes are labelled
``axis 0``, ``axis 1``, ``axis 2`` with ticks in physical coordinates (with
``units=``, e.g. ``"mm"``, in the labels), and a small triad in the corner
shows the three directions (0, 1, 2).

Geometry takes the colours of :data:`PALETTE` in turn, in the order the
objects are given (the colour-blind-safe palette of Okabe and Ito); scalar
values use :data:`CMAP` (viridis) with a colour bar, NaN samples are
:data:`NAN_COLOR`; outlines, axes, text and cameras are :data:`INK` on a
:data:`BACKGROUND` background. A 3D scene is seen from the direction
(1, 0.55, 0.45) (from the side where all three coordinates are large, a little
off the diagonal so that no two box edges overlap) with axis 2 up; a flat
scene (2D fields and lines) from above, axis 0 to the right and axis 1 up.

PyVista is imported when a function is called, so ``import volvis_ref`` does
not load it.

References
----------
.. [1] Okabe, M. and Ito, K. (2008). Color Universal Design (CUD): how to make
   figures and presentations that are friendly to colorblind people.
   https://jfly.uni-koeln.de/color/
.. [2] Sullivan, C. B. and Kaszynski, A. (2019). PyVista: 3D plotting and mesh
   analysis through a streamlined interface for the Visualization Toolkit
   (VTK). Journal of Open Source Software 4(37), 1450.
   https://doi.org/10.21105/joss.01450
"""

from __future__ import annotations

import io as _io
import os
import sys

import numpy as np

from volvis_ref._validate import as_choice, as_points, as_scalar, as_shape, as_vector, describe
from volvis_ref.field import Field
from volvis_ref.mesh import Mesh, Polylines

__all__ = ["show", "screenshot", "plotter", "side_by_side", "wireframe", "PALETTE", "CMAP", "INK",
           "BACKGROUND", "NAN_COLOR", "MODES", "BACKENDS"]

#: Colours of geometry, taken in turn (Okabe and Ito's: orange, sky blue, bluish green,
#: vermillion, blue, reddish purple, yellow).
PALETTE = ("#E69F00", "#56B4E9", "#009E73", "#D55E00", "#0072B2", "#CC79A7", "#F0E442")
#: Colour map of scalar values (slices, 2D fields, volume rendering).
CMAP = "viridis"
#: Colour of outlines, axes, text and cameras.
INK = "#333333"
#: Background of every view.
BACKGROUND = "white"
#: Colour of NaN samples in slices and 2D fields.
NAN_COLOR = "#bbbbbb"
#: How a 3D Field is drawn.
MODES = ("slices", "isosurface", "volume")
#: Where :func:`show` shows: chosen by itself, PyVista's trame widget, a window, a picture.
BACKENDS = ("auto", "trame", "window", "static")

_DEFAULT_SIZE = (640, 480)
_POINT_SIZE = 5.0
#: Clouds up to this many points are drawn as small spheres, larger ones as dots.
_MAX_SPHERES = 20_000
#: Sphere radius of a point, as a fraction of the diagonal of the cloud's box.
_SPHERE_FRACTION = 0.018
#: Direction from the scene's centre towards the eye of the automatic 3D view.
_VIEW_VECTOR = (1.0, 0.55, 0.45)
_LINE_WIDTH = 3.0
#: Arrow length for normals, as a fraction of the diagonal of the cloud's box.
_ARROW_FRACTION = 0.08


# --------------------------------------------------------------------------- scene items
def _is_camera(obj) -> bool:
    from volvis_ref.render.camera import Camera

    return isinstance(obj, Camera)


def _is_dataset(obj) -> bool:
    if "pyvista" not in sys.modules:
        return False
    import pyvista as pv

    return isinstance(obj, pv.DataSet)


def _items(obj) -> list:
    """The objects of the scene, each checked for its type."""
    items = list(obj) if isinstance(obj, (list, tuple)) else [obj]
    if not items:
        raise ValueError("obj must hold at least one object to draw, got an empty "
                         f"{type(obj).__name__}")
    for n, item in enumerate(items):
        name = f"obj[{n}]" if isinstance(obj, (list, tuple)) else "obj"
        if isinstance(item, (Mesh, Field, Polylines)) or _is_camera(item) or _is_dataset(item):
            continue
        if isinstance(item, np.ndarray):
            if item.ndim != 2 or item.shape[1] != 3:
                raise ValueError(f"{name}: a point cloud must have shape (n, 3), "
                                 f"got {describe(item)}")
            continue
        raise TypeError(f"{name} must be a Mesh, Field, Polylines, (n, 3) ndarray of points, "
                        f"Camera, pyvista dataset or a list of them, got {describe(item)}")
    return items


def _is_flat(items) -> bool:
    """Whether the scene lies in the plane axis 2 = 0 (2D fields and 2D lines only)."""
    return all((isinstance(i, Field) and i.ndim == 2) or (isinstance(i, Polylines) and i.dim == 2)
               for i in items)


def _units(items, units):
    """The unit of the axis labels: ``units``, else the one the objects agree on."""
    if units is not None:
        if not isinstance(units, str):
            raise TypeError(f"units must be a str or None, got {describe(units)}")
        return units
    found = {getattr(i, "units", None) for i in items}
    found = {u for u in found if isinstance(u, str) and u}
    return found.pop() if len(found) == 1 else None


def _cloud_arrays(points, normals, *, name: str):
    pts = as_points(points, name=name, dim=3, min_points=1)
    if normals is None:
        return pts, None
    nrm = as_points(normals, name="normals", dim=3, min_points=0)
    if nrm.shape[0] != pts.shape[0]:
        raise ValueError(f"normals must have one row per point ({pts.shape[0]}), "
                         f"got {nrm.shape[0]} rows")
    return pts, nrm


def _is_vertex_cloud(dataset) -> bool:
    import pyvista as pv

    return (isinstance(dataset, pv.PolyData) and dataset.n_points > 0
            and dataset.n_cells == dataset.n_verts)


# --------------------------------------------------------------------------- drawing
def _add_points(p, points, normals, color):
    import pyvista as pv

    from volvis_ref.interop import points_to_pyvista

    cloud = points_to_pyvista(points)
    lo, hi = points.min(0), points.max(0)
    diag = float(np.linalg.norm(hi - lo))
    if points.shape[0] <= _MAX_SPHERES:
        radius = _SPHERE_FRACTION * (diag if diag > 0 else 1.0)
        balls = cloud.glyph(geom=pv.Sphere(radius=radius, theta_resolution=10,
                                           phi_resolution=10), scale=False, orient=False)
        p.add_mesh(balls, color=color, smooth_shading=True)
    else:
        p.add_points(cloud, color=color, point_size=_POINT_SIZE, scalars=None,
                     show_scalar_bar=False)
    if normals is not None:
        length = _ARROW_FRACTION * (diag if diag > 0 else 1.0)
        unit = np.linalg.norm(normals, axis=1)
        keep = unit > 0
        if np.any(keep):
            arrows = pv.PolyData(points[keep])
            arrows.point_data["Normals"] = normals[keep] / unit[keep, None]
            glyphs = arrows.glyph(orient="Normals", scale=False, factor=length,
                                  geom=pv.Arrow(tip_length=0.3, tip_radius=0.12,
                                                shaft_radius=0.04))
            p.add_mesh(glyphs, color=color, show_scalar_bar=False)


#: Longest colour-bar title; a longer Field name is cut (the bar is narrow).
_MAX_BAR_TITLE = 16


def _scalar_bar(title):
    if len(title) > _MAX_BAR_TITLE:
        title = title[:_MAX_BAR_TITLE - 3].rstrip() + "..."
    return dict(title=title, color=INK, n_labels=3, fmt="%.3g", vertical=True,
                position_x=0.86, position_y=0.25, height=0.5, width=0.06,
                title_font_size=14, label_font_size=12)


def _scalars_range(field: Field, clim):
    if clim is not None:
        lo, hi = (float(v) for v in as_vector(clim, 2, name="clim"))
        if not lo < hi:
            raise ValueError(f"clim must be (low, high) with low < high, got {[lo, hi]}")
        return lo, hi
    values = np.asarray(field.values)
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return 0.0, 1.0
    lo, hi = float(finite.min()), float(finite.max())
    return (lo, hi) if hi > lo else (lo - 0.5, hi + 0.5)


def _add_field(p, field: Field, *, mode, level, point, clim, cmap, opacity, color, flat_shift,
               scalar_bar, name):
    title = field.name or "value"
    if field.ndim == 1:
        raise ValueError(f"{name}: a 1D Field has no 3D picture; plot it with matplotlib "
                         f"(got {field!r})")
    lo, hi = _scalars_range(field, clim)
    bar = _scalar_bar(title) if scalar_bar else None
    if field.ndim == 2:
        if mode != "slices":
            raise ValueError(f"mode={mode!r} needs a 3D Field; {name} is 2D (use mode='slices', "
                             "or marching_squares for its contour lines)")
        image = field.to_pyvista()
        if flat_shift:
            image.origin = (image.origin[0], image.origin[1], image.origin[2] - flat_shift)
        p.add_mesh(image, scalars=image.point_data.active_scalars_name, cmap=cmap,
                   clim=(lo, hi), lighting=False, nan_color=NAN_COLOR,
                   show_scalar_bar=scalar_bar, scalar_bar_args=bar)
        return
    image = field.to_pyvista()
    key = image.point_data.active_scalars_name
    p.add_mesh(image.outline(), color=INK, line_width=1.5)
    if mode == "slices":
        bounds = field.bounds
        at = (bounds.mean(axis=1) if point is None
              else as_vector(point, 3, name="point"))
        if np.any(at < bounds[:, 0]) or np.any(at > bounds[:, 1]):
            raise ValueError(f"point must lie in the field's box {bounds.tolist()}, "
                             f"got {at.tolist()}")
        slices = image.slice_orthogonal(x=float(at[0]), y=float(at[1]), z=float(at[2]))
        p.add_mesh(slices, scalars=key, cmap=cmap, clim=(lo, hi), lighting=False,
                   nan_color=NAN_COLOR, show_scalar_bar=scalar_bar, scalar_bar_args=bar)
    elif mode == "isosurface":
        from volvis_ref.contour import marching_cubes

        mesh = marching_cubes(field, level)
        if mesh.n_faces == 0:
            raise ValueError(f"level {level:g} gives an empty isosurface: the field's values "
                             f"range over [{lo:g}, {hi:g}]")
        actor = p.add_mesh(mesh.to_pyvista(), color=color, smooth_shading=mesh.normals is not None,
                           specular=0.3)
        actor.prop.interpolation = "gouraud" if mesh.normals is not None else "flat"
    else:
        values = np.asarray(field.values)
        if np.isnan(values).any():
            raise ValueError(f"mode='volume' cannot render NaN samples; {name} has "
                             f"{int(np.isnan(values).sum())} (fill them with a value first)")
        p.add_volume(image, scalars=key, cmap=cmap, clim=(lo, hi),
                     opacity="linear" if opacity is None else opacity,
                     show_scalar_bar=scalar_bar, scalar_bar_args=bar)


def _frustum(camera):
    """Lines of a Camera's viewing frustum (eye or near rectangle to the image rectangle)."""
    import pyvista as pv

    h, w = camera.image_size
    if camera.projection == "perspective":
        half_h = camera.distance * np.tan(np.radians(camera.view_angle) / 2.0)
    else:
        half_h = camera.parallel_scale
    half_w = half_h * w / h
    right, up = camera.right * half_w, camera.up * half_h
    signs = ((-1, -1), (1, -1), (1, 1), (-1, 1))
    far = np.array([camera.focal_point + a * right + b * up for a, b in signs])
    if camera.projection == "perspective":
        near = np.repeat(camera.position[None], 4, axis=0)
    else:
        near = np.array([camera.position + a * right + b * up for a, b in signs])
    top = camera.focal_point + up
    tick = top + 0.25 * up
    points = np.vstack([near, far, top[None], tick[None]])
    lines = []
    for c in range(4):
        lines += [2, c, 4 + c]
        lines += [2, 4 + c, 4 + (c + 1) % 4]
        if camera.projection == "parallel":
            lines += [2, c, (c + 1) % 4]
    lines += [2, 8, 9]
    return pv.PolyData(points, lines=np.array(lines, dtype=np.int64)), camera.position


def _add_camera(p, camera):
    frustum, eye = _frustum(camera)
    p.add_mesh(frustum, color=INK, line_width=2.0)
    p.add_points(np.asarray(eye, dtype=np.float64)[None], color=INK, point_size=12.0,
                 render_points_as_spheres=True)


def _add_dataset(p, dataset, color):
    if _is_vertex_cloud(dataset):
        from volvis_ref.interop import points_from_pyvista

        pts, nrm = points_from_pyvista(dataset)
        _add_points(p, pts, nrm, color)
        return
    # colour by the active scalars only when they are one value per point or cell: a
    # vector array (normals made active by a filter) is geometry, not a colour
    scalars = dataset.active_scalars
    if scalars is not None and (scalars.ndim == 1 or scalars.shape[1] == 1):
        p.add_mesh(dataset, cmap=CMAP, nan_color=NAN_COLOR)
    else:
        p.add_mesh(dataset, color=color, scalars=None)


def _set_camera(p, camera):
    p.camera.position = tuple(camera.position.tolist())
    p.camera.focal_point = tuple(camera.focal_point.tolist())
    p.camera.up = tuple(camera.up.tolist())
    p.camera.view_angle = float(camera.view_angle)
    if camera.projection == "parallel":
        p.camera.enable_parallel_projection()
        p.camera.parallel_scale = float(camera.parallel_scale)
    else:
        p.camera.disable_parallel_projection()
    p.renderer.ResetCameraClippingRange()


def _nice_bounds(bounds):
    """Bounds widened to round tick values on each axis, and the number of ticks.

    The tick step is the largest of 1, 2, 2.5 or 5 times a power of ten that
    is at most a quarter of the range, so an axis has 5 to 9 ticks.
    """
    out, counts = [], []
    for a in range(3):
        lo, hi = float(bounds[2 * a]), float(bounds[2 * a + 1])
        if not hi > lo:
            out += [lo, hi]
            counts.append(1)
            continue
        raw = (hi - lo) / 4.0
        power = 10.0 ** np.floor(np.log10(raw))
        step = max(m * power for m in (1.0, 2.0, 2.5, 5.0, 10.0) if m * power <= raw * (1 + 1e-9))
        first = np.floor(lo / step + 1e-9) * step
        last = np.ceil(hi / step - 1e-9) * step
        out += [float(first), float(last)]
        counts.append(int(round((last - first) / step)) + 1)
    return tuple(out), counts


def _window_size(window_size, camera):
    if window_size is None:
        if camera is not None:
            h, w = camera.image_size
            return (int(w), int(h))
        return _DEFAULT_SIZE
    w, h = as_shape(window_size, name="window_size", ndim=2, min_size=1)
    return (w, h)


# --------------------------------------------------------------------------- public
def plotter(obj, *, mode="slices", level=None, point=None, normals=None, camera=None,
            window_size=None, cmap=None, clim=None, opacity=None, axes=True, scalar_bar=True,
            units=None, title=None, off_screen=True, notebook=False):
    """The scene of ``obj`` in a new ``pyvista.Plotter``, not yet shown.

    Parameters
    ----------
    obj : Mesh, Field, Polylines, (n, 3) ndarray, Camera, pyvista.DataSet, or a list/tuple of them
        What to draw (see the table in :mod:`volvis_ref.viz`). Nothing is
        modified: every object is copied into VTK.
    mode : {"slices", "isosurface", "volume"}, keyword-only
        How a 3D Field is drawn. A 2D Field is always an image.
    level : float, optional, keyword-only
        The isovalue of ``mode="isosurface"``; default the Field's own
        ``level``, else the middle of its value range. Only with that mode.
    point : (3,) array_like of float, optional, keyword-only
        Physical point where the three slices of ``mode="slices"`` cross,
        inside the Field's box; default the box's centre.
    normals : (n, 3) array_like of float, optional, keyword-only
        One normal per point when ``obj`` is a single point cloud, drawn as
        arrows of a fixed length (8% of the diagonal of the cloud's box);
        a zero normal draws no arrow. In a list, pass
        ``volvis_ref.interop.points_to_pyvista(points, normals)`` instead.
    camera : Camera, optional, keyword-only
        View the scene through this camera (position, focal point, up,
        projection, view angle, parallel scale); default an automatic view
        that frames everything.
    window_size : (2,) int, optional, keyword-only
        ``(width, height)`` in pixels; default the camera's image size
        ``(W, H)``, or (640, 480).
    cmap : str, optional, keyword-only
        A matplotlib colour map name for scalar values; default :data:`CMAP`.
    clim : (2,) float, optional, keyword-only
        The value range of the colour map; default the finite values' range.
    opacity : str or array_like, optional, keyword-only
        The opacity transfer function of ``mode="volume"`` (PyVista's
        names, e.g. ``"linear"``, ``"sigmoid"``, ``"geom"``, or values over
        the colour range); default ``"linear"``.
    axes : bool, keyword-only
        Label the axes ("axis 0", "axis 1", "axis 2", with ticks in physical
        coordinates) and draw the orientation triad.
    scalar_bar : bool, keyword-only
        Draw the colour bar of scalar values (titled with the Field's name, cut to
        16 characters, or "value").
    units : str, optional, keyword-only
        Physical unit of the coordinates, added to the axis labels; default
        the ``units`` attribute of the objects when they agree on one.
    title : str, optional, keyword-only
        Text at the top of the picture.
    off_screen : bool, keyword-only
        Render without a window (for screenshots).
    notebook : bool, keyword-only
        Make the plotter for PyVista's Jupyter backends.

    Returns
    -------
    pyvista.Plotter
        Open; call ``.show()``, ``.screenshot()`` or ``.close()`` on it.

    Raises
    ------
    TypeError
        An object of another type, or a bad option type.
    ValueError
        A bad option value, or an option that does not apply to ``obj``.
    """
    items = _items(obj)
    mode = as_choice(mode, MODES, name="mode")
    fields3 = [i for i in items if isinstance(i, Field) and i.ndim == 3]
    if level is not None:
        level = as_scalar(level, name="level")
        if mode != "isosurface" or not fields3:
            raise ValueError("level is only used with mode='isosurface' and a 3D Field, "
                             f"got mode={mode!r}")
    if point is not None and (mode != "slices" or not fields3):
        raise ValueError("point is only used with mode='slices' and a 3D Field")
    if opacity is not None and (mode != "volume" or not fields3):
        raise ValueError("opacity is only used with mode='volume' and a 3D Field")
    clouds = [i for i in items if isinstance(i, np.ndarray)]
    if normals is not None and (len(items) != 1 or len(clouds) != 1):
        raise ValueError("normals is only used when obj is one (n, 3) point cloud; in a list "
                         "pass volvis_ref.interop.points_to_pyvista(points, normals)")
    if camera is not None and not _is_camera(camera):
        raise TypeError("camera must be a volvis_ref.render.Camera or None, "
                        f"got {describe(camera)}")
    if cmap is None:
        cmap = CMAP
    elif not isinstance(cmap, str):
        raise TypeError(f"cmap must be a colour map name (str), got {describe(cmap)}")
    else:
        import matplotlib

        if cmap not in matplotlib.colormaps:
            raise ValueError(f"cmap must be a matplotlib colour map name, got {cmap!r}")
    for flag, value in (("axes", axes), ("scalar_bar", scalar_bar), ("off_screen", off_screen),
                        ("notebook", notebook)):
        if not isinstance(value, (bool, np.bool_)):
            raise TypeError(f"{flag} must be a bool, got {describe(value)}")
    if title is not None and not isinstance(title, str):
        raise TypeError(f"title must be a str or None, got {describe(title)}")
    units = _units(items, units)
    size = _window_size(window_size, camera)
    cloud_arrays = {id(c): _cloud_arrays(c, normals if len(items) == 1 else None,
                                         name="obj" if len(items) == 1 else f"obj[{k}]")
                    for k, c in enumerate(items) if isinstance(c, np.ndarray)}

    import pyvista as pv
    from vtkmodules.vtkCommonCore import vtkLogger

    vtkLogger.SetStderrVerbosity(vtkLogger.VERBOSITY_OFF)
    flat = _is_flat(items)
    p = pv.Plotter(off_screen=bool(off_screen), notebook=bool(notebook), window_size=size)
    try:
        p.set_background(BACKGROUND)
        shift = 0.0
        if flat and len(items) > 1:
            # a 2D field goes a hair below the plane, so that lines on it are not hidden
            diag = max((float(np.linalg.norm(np.ptp(i.bounds, axis=1)))
                        for i in items if isinstance(i, Field)), default=1.0)
            shift = 1e-3 * (diag if diag > 0 else 1.0)
        bar_used = False
        n_colour = 0
        for k, item in enumerate(items):
            name = f"obj[{k}]" if isinstance(obj, (list, tuple)) else "obj"
            color = PALETTE[n_colour % len(PALETTE)]
            if isinstance(item, Field):
                lv = level
                if mode == "isosurface" and item.ndim == 3 and lv is None:
                    lo, hi = _scalars_range(item, None)
                    lv = item.level if item.level is not None else 0.5 * (lo + hi)
                _add_field(p, item, mode=mode, level=lv, point=point, clim=clim, cmap=cmap,
                           opacity=opacity, color=color, flat_shift=shift,
                           scalar_bar=scalar_bar and not bar_used, name=name)
                if mode == "isosurface" and item.ndim == 3:
                    n_colour += 1
                else:
                    bar_used = True
            elif isinstance(item, Mesh):
                if item.n_faces == 0:
                    raise ValueError(f"{name} is a mesh without faces; there is nothing to draw")
                actor = p.add_mesh(item.to_pyvista(), color=color,
                                   smooth_shading=item.normals is not None, specular=0.3)
                if item.normals is None:
                    actor.prop.interpolation = "flat"
                n_colour += 1
            elif isinstance(item, Polylines):
                if len(item) == 0:
                    raise ValueError(f"{name} holds no lines; there is nothing to draw")
                p.add_mesh(item.to_pyvista(), color=color, line_width=_LINE_WIDTH)
                n_colour += 1
            elif isinstance(item, np.ndarray):
                pts, nrm = cloud_arrays[id(item)]
                _add_points(p, pts, nrm, color)
                n_colour += 1
            elif _is_camera(item):
                _add_camera(p, item)
            else:
                _add_dataset(p, item, color)
                n_colour += 1
        unit = f" ({units})" if units else ""
        if axes:
            bounds, counts = _nice_bounds(p.bounds)
            p.show_bounds(bounds=bounds, xtitle=f"axis 0{unit}", ytitle=f"axis 1{unit}",
                          ztitle=f"axis 2{unit}", show_zaxis=not flat, show_zlabels=not flat,
                          color=INK, font_size=11, location="outer", ticks="outside",
                          n_xlabels=counts[0], n_ylabels=counts[1], n_zlabels=counts[2],
                          fmt="%.3g", bold=False)
            p.add_axes(xlabel="0", ylabel="1", zlabel="2", color=INK, line_width=3,
                       labels_off=False)
        if title:
            p.add_text(title, position="upper_edge", font_size=11, color=INK)
        if camera is not None:
            _set_camera(p, camera)
        elif flat:
            p.view_xy()
        else:
            p.view_vector(_VIEW_VECTOR, viewup=(0.0, 0.0, 1.0))
            p.reset_camera()
            p.camera.zoom(0.8)
    except BaseException:
        p.close()
        raise
    return p


def screenshot(obj, *, window_size=None, **options) -> np.ndarray:
    """An off-screen picture of ``obj``: ``(H, W, 3)`` uint8, row 0 at the top.

    Deterministic: the same objects and options give the same array (in
    the same process and VTK build). It is what :func:`show` displays
    where there is no interactive view.

    Parameters
    ----------
    obj
        As :func:`plotter`.
    window_size : (2,) int, optional, keyword-only
        ``(width, height)``; the array has ``height`` rows and ``width``
        columns. Default as :func:`plotter`.
    **options
        The keyword options of :func:`plotter` (``mode``, ``level``,
        ``normals``, ``camera``, ``axes``, ...), except ``off_screen`` and
        ``notebook``.

    Returns
    -------
    (H, W, 3) uint8
    """
    for key in ("off_screen", "notebook"):
        if key in options:
            raise TypeError(f"screenshot() renders off-screen; it takes no {key}= option")
    p = plotter(obj, window_size=window_size, off_screen=True, **options)
    try:
        image = p.screenshot(return_img=True)
    finally:
        p.close()
    return np.ascontiguousarray(np.asarray(image)[..., :3], dtype=np.uint8)


def _in_notebook() -> bool:
    ipython = sys.modules.get("IPython")
    if ipython is None:
        return False
    shell = ipython.get_ipython()
    return shell is not None and getattr(shell, "kernel", None) is not None


def _off_screen() -> bool:
    """Whether no window can be opened: PyVista told so, or no display on Linux."""
    import pyvista as pv

    if pv.OFF_SCREEN or os.environ.get("PYVISTA_OFF_SCREEN", "").lower() in ("true", "1", "yes"):
        return True
    if sys.platform.startswith("linux"):
        return not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return False


def _trame_available() -> bool:
    """Whether PyVista's trame Jupyter backend can be loaded."""
    import importlib.util

    for module in ("trame", "trame_vtk", "trame_vuetify", "ipywidgets"):
        if importlib.util.find_spec(module) is None:
            return False
    try:
        import pyvista.trame  # noqa: F401
    except Exception:  # noqa: BLE001 a broken or incompatible installation: use the picture
        return False
    return True


def _png(image: np.ndarray) -> bytes:
    from matplotlib.image import imsave

    buffer = _io.BytesIO()
    imsave(buffer, image, format="png")
    return buffer.getvalue()


def _choose_backend(backend: str) -> str:
    if backend != "auto":
        return backend
    if _off_screen():
        return "static"
    if _in_notebook():
        return "trame" if _trame_available() else "static"
    return "window"


def show(obj, *, backend="auto", window_size=None, **options):
    """Draw ``obj`` in 3D and show it, interactively where possible.

    Parameters
    ----------
    obj
        As :func:`plotter`: a Mesh, Field, Polylines, (n, 3) point cloud,
        Camera, pyvista dataset, or a list of them in one scene.
    backend : {"auto", "trame", "window", "static"}, keyword-only
        ``"auto"`` (default): off-screen (``PYVISTA_OFF_SCREEN=true``, or
        no display on Linux) a picture; in a notebook PyVista's ``trame``
        widget (rotate, zoom) when trame is installed and loads, else a
        picture; elsewhere a window. ``"static"`` always makes the picture
        (:func:`screenshot`), shown in a notebook as a PNG. ``"trame"``
        needs ``pip install 'volvis[jupyter]'``.
    window_size : (2,) int, optional, keyword-only
        ``(width, height)`` in pixels.
    **options
        The keyword options of :func:`plotter` (``mode``, ``level``,
        ``point``, ``normals``, ``camera``, ``cmap``, ``clim``,
        ``opacity``, ``axes``, ``scalar_bar``, ``units``, ``title``).

    Returns
    -------
    pyvista.Plotter
        The plotter shown. After ``"static"`` it is still open, off-screen,
        and its ``image`` is the picture shown (close it when done).

    Raises
    ------
    ImportError
        ``backend="trame"`` without trame installed.
    TypeError, ValueError
        As :func:`plotter`.
    """
    backend = as_choice(backend, BACKENDS, name="backend")
    for key in ("off_screen", "notebook"):
        if key in options:
            raise TypeError(f"show() chooses off_screen and notebook itself (see backend=); "
                            f"it takes no {key}= option")
    chosen = _choose_backend(backend)
    if chosen == "trame":
        if not _trame_available():
            raise ImportError("backend='trame' needs trame, trame-vtk, trame-vuetify and "
                              "ipywidgets: pip install 'volvis[jupyter]'")
        p = plotter(obj, window_size=window_size, off_screen=False, notebook=True, **options)
        p.show(jupyter_backend="trame")
        return p
    if chosen == "window":
        p = plotter(obj, window_size=window_size, off_screen=False, **options)
        p.show(auto_close=False)
        return p
    p = plotter(obj, window_size=window_size, off_screen=True, **options)
    image = np.asarray(p.screenshot(return_img=True))[..., :3]
    if _in_notebook():
        from IPython.display import Image, display

        display(Image(data=_png(np.ascontiguousarray(image, dtype=np.uint8)), format="png"))
    return p


def side_by_side(meshes, gap: float, *, height: int = 380):
    """Meshes in a row for one scene, and a parallel camera that frames the row.

    Copies of ``meshes`` are shifted ``gap`` apart along the direction the
    default view of :func:`show` draws left to right; returns ``(row,
    camera)`` to pass as ``show(row, camera=camera)``. ``height`` is the
    picture's height in pixels (its width follows the row's length).
    """
    from volvis_ref.render import Camera

    meshes = list(meshes)
    if not meshes or not all(isinstance(m, Mesh) for m in meshes):
        raise TypeError("meshes must be a non-empty list of volvis_ref.mesh.Mesh")
    gap = as_scalar(gap, name="gap", positive=True)
    right = np.array([-0.55, 1.0, 0.0]) / np.hypot(0.55, 1.0)
    row = [Mesh(m.vertices + n * gap * right, m.faces, m.normals) for n, m in enumerate(meshes)]
    points = np.concatenate([m.vertices for m in row if m.n_vertices])
    centre = (points.min(0) + points.max(0)) / 2
    size = max(float(np.ptp(m.vertices, axis=0).max()) for m in meshes if m.n_vertices)
    towards_eye = np.array([1.0, 0.55, 0.45]) / np.linalg.norm([1.0, 0.55, 0.45])
    width = int(height * (len(row) * gap + size) / (2 * size))
    camera = Camera(centre + 10 * size * towards_eye, centre, (0.0, 0.0, 1.0),
                    projection="parallel", parallel_scale=size, image_size=(int(height), width))
    return row, camera


def wireframe(mesh):
    """The edges of a mesh's triangles as a pyvista line dataset (:func:`show` draws it)."""
    if not isinstance(mesh, Mesh):
        raise TypeError(f"mesh must be a volvis_ref.mesh.Mesh, got {type(mesh).__name__}")
    return Mesh(mesh.vertices, mesh.faces).to_pyvista().extract_all_edges()
