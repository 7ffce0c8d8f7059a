"""Plotting helpers for the lessons: meshes in matplotlib, and off-screen pyvista pictures.

These draw; they compute nothing the lessons teach. Axes are ``i, j, k`` as
everywhere in volvis (a vertex ``(i, j, k)`` is drawn at x = i, y = j, z = k;
nothing is flipped).

* :func:`show_mesh` draws a :class:`~volvis_ref.mesh.Mesh` into a matplotlib
  3D axes, flat-shaded by a fixed light, fast enough for a few ten thousand
  triangles.
* :func:`render_mesh` renders a larger mesh off-screen with pyvista (VTK)
  and returns the picture as an ``(H, W, 3)`` uint8 array for ``imshow``.
* :func:`transfer_function` draws a transfer function in 2D: its colours
  as a strip under its opacity curve (lesson 07).
* :func:`view_graph` draws the graph of pairwise registrations in 2D, a
  spanning tree and the edges a cycle check removed marked (lesson 08).
* :func:`show_image`, :func:`draw_polylines` and :func:`draw_sign_grid` draw a
  2D field, contour lines and a grid's inside/outside signs (lesson 03).
* :func:`show_slice` and :func:`show_mpr_slice` draw a slice of a volume in
  physical coordinates; :func:`draw_grid` draws a 2D grid's cells and points
  (lessons 00 and 01).

matplotlib and pyvista are imported when a function is called, so
``import volvis_ref`` does not need them.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._validate import as_vector
from volvis_ref.mesh import Mesh

__all__ = ["draw_grid", "draw_polylines", "draw_sign_grid", "face_shading", "render_mesh",
           "show_image", "show_mesh", "show_mpr_slice", "show_slice", "transfer_function",
           "view_graph"]


def _mesh(mesh) -> Mesh:
    if not isinstance(mesh, Mesh):
        raise TypeError(f"mesh must be a volvis_ref.mesh.Mesh, got {type(mesh).__name__}")
    return mesh


def face_shading(mesh, *, light=(0.4, 0.3, 0.85), two_sided: bool = True,
                 ambient: float = 0.35) -> np.ndarray:
    """Brightness of every triangle under a directional light (Lambert, flat).

    Parameters
    ----------
    mesh : Mesh
    light : (3,) float, keyword-only
        Direction towards the light (any non-zero length).
    two_sided : bool, keyword-only
        ``|n . l|`` (both sides lit, for open surfaces and arbitrary
        winding) instead of ``max(n . l, 0)``.
    ambient : float in [0, 1], keyword-only
        The brightness of a triangle facing away from the light.

    Returns
    -------
    (n_faces,) float64 in [ambient, 1]
        ``ambient + (1 - ambient) * lambert``; a zero-area triangle gets
        ``ambient``.
    """
    mesh = _mesh(mesh)
    light = as_vector(light, 3, name="light")
    norm = float(np.linalg.norm(light))
    if not norm > 0.0:
        raise ValueError("light must be a non-zero direction, got (0, 0, 0)")
    if not 0.0 <= ambient <= 1.0:
        raise ValueError(f"ambient must lie in [0, 1], got {ambient}")
    tri = mesh.vertices[mesh.faces]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(n, axis=1)
    cos = np.zeros(len(tri))
    nonzero = length > 0
    cos[nonzero] = (n[nonzero] @ (light / norm)) / length[nonzero]
    lambert = np.abs(cos) if two_sided else np.clip(cos, 0.0, 1.0)
    return ambient + (1.0 - ambient) * lambert


def show_mesh(ax, mesh, title: str = "", *, color=(0.55, 0.7, 0.9), alpha: float = 1.0,
              edges: bool = True, light=(0.4, 0.3, 0.85), two_sided: bool = True,
              frame: bool = True, axis: bool = True):
    """Draw a triangle mesh into a matplotlib 3D axes, flat-shaded.

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.Axes3D
        From ``fig.add_subplot(projection="3d")``.
    mesh : Mesh
    title : str
    color : (3,) float in [0, 1] or str, keyword-only
        The colour of a fully lit triangle (see :func:`face_shading`); a
        string is any matplotlib colour name.
    alpha : float in [0, 1], keyword-only
        Opacity of the triangles (matplotlib sorts them by depth only
        roughly: use it for a few nested surfaces, not for exact blending).
    edges : bool, keyword-only
        Draw the triangle edges, thin and faint.
    light : (3,) float, keyword-only
    two_sided : bool, keyword-only
        See :func:`face_shading`.
    frame : bool, keyword-only
        Set equal limits on the three axes around the mesh (a cube that
        holds it), so that it is not stretched. With ``False`` the axes'
        limits are left alone (drawing into a scene set up by the caller).
    axis : bool, keyword-only
        Label the axes ``i, j, k``; ``False`` hides them.

    Returns
    -------
    mpl_toolkits.mplot3d.art3d.Poly3DCollection
        The triangles added to ``ax``.
    """
    from matplotlib.colors import to_rgb
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    mesh = _mesh(mesh)
    rgb = np.array(to_rgb(color)) if isinstance(color, str) else as_vector(color, 3, name="color")
    if np.any((rgb < 0) | (rgb > 1)):
        raise ValueError(f"color must be RGB in [0, 1], got {rgb.tolist()}")
    if not 0.0 <= alpha <= 1.0:
        raise ValueError(f"alpha must lie in [0, 1], got {alpha}")
    shade = face_shading(mesh, light=light, two_sided=two_sided)
    rgba = np.column_stack([rgb[None] * shade[:, None], np.full(len(shade), float(alpha))])
    collection = Poly3DCollection(mesh.vertices[mesh.faces], facecolors=rgba,
                                  edgecolors=(0, 0, 0, 0.2) if edges else "none",
                                  linewidths=0.3)
    ax.add_collection3d(collection)
    if frame and mesh.n_vertices:
        lo, hi = mesh.vertices.min(0), mesh.vertices.max(0)
        c, r = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 1e-12)
        ax.set(xlim=(c[0] - r, c[0] + r), ylim=(c[1] - r, c[1] + r), zlim=(c[2] - r, c[2] + r))
    ax.set_title(title, fontsize=9 if not axis else None)
    if axis:
        ax.set(xlabel="i", ylabel="j", zlabel="k")
    else:
        ax.set_axis_off()
    ax.set_box_aspect((1, 1, 1))
    return collection


def render_mesh(mesh, camera_position, *, color="ivory", opacity=1.0, size=(400, 320),
                background="white") -> np.ndarray:
    """An off-screen pyvista picture of one or several meshes, smooth-shaded.

    For meshes too large for :func:`show_mesh` (hundreds of thousands of
    triangles), and for nested surfaces drawn transparent (blended in the
    order given: list the outer, transparent surfaces last). Works
    headless: VTK's messages about a missing X server are silenced.

    Parameters
    ----------
    mesh : Mesh or sequence of Mesh
        Each mesh's ``normals`` (when present) shade its vertices (Gouraud).
    camera_position : ((3,), (3,), (3,)) float
        ``(eye, focal point, view up)`` in the meshes' coordinates, as
        pyvista's ``Plotter.camera_position``.
    color : str or (3,) float, or a sequence of them (one per mesh), keyword-only
    opacity : float in [0, 1] or sequence of float (one per mesh), keyword-only
    size : (2,) int, keyword-only
        ``(width, height)`` of the window in pixels.
    background : str or (3,) float, keyword-only

    Returns
    -------
    (height, width, 3) uint8
    """
    import pyvista as pv
    from vtkmodules.vtkCommonCore import vtkLogger

    meshes = [mesh] if isinstance(mesh, Mesh) else list(mesh)
    meshes = [_mesh(m) for m in meshes]
    n = len(meshes)
    colors = list(color) if _is_sequence_of_colors(color, n) else [color] * n
    opacities = list(np.broadcast_to(np.asarray(opacity, dtype=np.float64), (n,)))
    if len(colors) != n:
        raise ValueError(f"color must be one colour or {n} colours, got {len(colors)}")
    if any(not 0.0 <= a <= 1.0 for a in opacities):
        raise ValueError(f"opacity must lie in [0, 1], got {opacity}")
    eye, focus, up = (as_vector(p, 3, name="camera_position") for p in camera_position)
    if n == 0 or any(m.n_faces == 0 for m in meshes):
        raise ValueError("mesh has no faces to render")
    vtkLogger.SetStderrVerbosity(vtkLogger.VERBOSITY_OFF)
    plotter = pv.Plotter(off_screen=True, window_size=tuple(int(s) for s in size))
    try:
        plotter.set_background(background)
        for m, c, a in zip(meshes, colors, opacities):
            actor = plotter.add_mesh(m.to_pyvista(), color=c, opacity=float(a))
            actor.prop.interpolation = "gouraud"
        plotter.camera_position = [tuple(eye), tuple(focus), tuple(up)]
        image = plotter.screenshot(return_img=True)
    finally:
        plotter.close()
    return np.asarray(image)


def _is_sequence_of_colors(color, n: int) -> bool:
    """Whether ``color`` lists one colour per mesh (not one RGB triple or a name)."""
    if isinstance(color, str):
        return False
    items = list(color)
    return len(items) == n and all(isinstance(c, str) or np.ndim(c) == 1 for c in items)


def transfer_function(ax, tf, lo: float, hi: float, *, label: bool = True,
                      samples: int = 512):
    """Draw a transfer function into a 2D matplotlib axes.

    Parameters
    ----------
    ax : matplotlib Axes
        Where to draw (2D).
    tf : callable
        ``tf(values) -> (n, 4)`` RGBA in ``[0, 1]``, as
        :class:`volvis_ref.render.TransferFunction` is.
    lo, hi : float
        The value range shown, ``lo < hi``.
    label : bool
        Label the axes ("value", "opacity").
    samples : int
        Values sampled between ``lo`` and ``hi`` (at least 2).

    Returns
    -------
    ax
        The axes: the colours (RGB) fill the strip, the opacity is the
        curve over them (white under black, readable on any colour).
    """
    from volvis_ref._validate import as_int, as_scalar

    lo = as_scalar(lo, name="lo")
    hi = as_scalar(hi, name="hi")
    if not lo < hi:
        raise ValueError(f"lo must be below hi, got lo={lo}, hi={hi}")
    samples = as_int(samples, name="samples", low=2)
    if not callable(tf):
        raise TypeError(f"tf must be callable (values -> RGBA), got {type(tf).__name__}")
    x = np.linspace(lo, hi, samples)
    rgba = np.asarray(tf(x), dtype=float)
    if rgba.shape != (samples, 4):
        raise ValueError(f"tf must return an (n, 4) RGBA array, got shape {rgba.shape}")
    rgba = np.clip(rgba, 0.0, 1.0)
    ax.imshow(rgba[None, :, :3], extent=(lo, hi, 0, 1), aspect="auto", alpha=0.9)
    ax.plot(x, rgba[:, 3], "w-", lw=3)
    ax.plot(x, rgba[:, 3], "k-", lw=1.5)
    ax.set_xlim(lo, hi)
    ax.set_ylim(0, 1.02)
    if label:
        ax.set_xlabel("value")
        ax.set_ylabel("opacity")
    return ax


def view_graph(ax, edges, n_views: int, *, tree=(), removed=(), colors=None,
               title: str = "view graph: tree in black"):
    """Draw a graph of views (pairwise registrations) into a 2D matplotlib axes.

    Parameters
    ----------
    ax : matplotlib Axes
        Where to draw (2D).
    edges : iterable of (int, int)
        The pairs of views registered (for example the keys of the dict of
        pairwise results :func:`volvis_ref.registration.align_views` takes).
    n_views : int
        Views ``0 .. n_views - 1``, drawn on a circle.
    tree, removed : iterable of (int, int)
        Edges of the spanning tree (thick black) and edges removed by the
        cycle check (dashed red); other edges are thin grey.
    colors : sequence of colours, optional
        One per view for its node (default: matplotlib's cycle).
    title : str
        The axes' title.

    Returns
    -------
    ax
    """
    from volvis_ref._validate import as_int

    n_views = as_int(n_views, name="n_views", low=1)
    pairs = [tuple(int(v) for v in e) for e in edges]
    for u, v in pairs:
        if not (0 <= u < n_views and 0 <= v < n_views):
            raise ValueError(f"edges must join views 0..{n_views - 1}, got ({u}, {v})")
    in_tree = {tuple(sorted(map(int, e))) for e in tree}
    cut = {tuple(sorted(map(int, e))) for e in removed}
    if colors is None:
        colors = [f"C{k % 10}" for k in range(n_views)]
    elif len(colors) < n_views:
        raise ValueError(f"colors must give one colour per view ({n_views}), got {len(colors)}")
    angle = np.linspace(0.0, 2.0 * np.pi, n_views + 1)[:-1]
    xy = np.c_[np.cos(angle), np.sin(angle)]
    for u, v in pairs:
        key = (min(u, v), max(u, v))
        if key in cut:
            ax.plot(*xy[[u, v]].T, color="tab:red", lw=1.5, ls="--")
        elif key in in_tree:
            ax.plot(*xy[[u, v]].T, color="k", lw=3)
        else:
            ax.plot(*xy[[u, v]].T, color="0.8", lw=1.5)
    for k in range(n_views):
        ax.scatter(*xy[k], s=300, color=colors[k], zorder=3)
        ax.text(*xy[k], str(k), ha="center", va="center", zorder=4)
    ax.set(aspect="equal", xticks=[], yticks=[], title=title)
    return ax


def show_slice(ax, field, axis: int, index: int, **imshow_kwargs):
    """Draw slice ``index`` across ``axis`` of a 3D Field, in physical coordinates.

    The two other axes ``a < b`` go right and up (``image.T`` with
    ``origin="lower"``: nothing transposed or flipped), each pixel centred on
    its sample. Returns the ``AxesImage`` (for a colour bar); the colour map
    defaults to grey.
    """
    from volvis_ref._validate import as_int
    from volvis_ref.field import Field

    if not isinstance(field, Field) or field.ndim != 3:
        raise TypeError(f"field must be a 3D volvis_ref.Field, got {type(field).__name__}")
    axis = as_int(axis, name="axis", low=0, high=2)
    index = as_int(index, name="index", low=0, high=field.shape[axis] - 1)
    a, b = [d for d in range(3) if d != axis]
    image = np.take(field.values, index, axis=axis)
    lo, hi = field.bounds[a], field.bounds[b]
    half_a, half_b = field.spacing[a] / 2, field.spacing[b] / 2
    extent = (lo[0] - half_a, lo[1] + half_a, hi[0] - half_b, hi[1] + half_b)
    imshow_kwargs.setdefault("cmap", "gray")
    im = ax.imshow(image.T, origin="lower", extent=extent, **imshow_kwargs)
    pos = field.origin[axis] + index * field.spacing[axis]
    ax.set_xlabel("ijk"[a] + " (physical)")
    ax.set_ylabel("ijk"[b] + " (physical)")
    ax.set_title(f"{'ijk'[axis]} = {pos:.2f}")
    return im


def show_mpr_slice(ax, s, *, labels=("axis 0", "axis 1", "axis 2"), **imshow_kwargs):
    """Draw an axis-aligned slice of :func:`volvis_ref.render.mpr` in physical coordinates.

    Rows run along ``s.row_step`` (drawn to the right), columns along
    ``s.col_step`` (drawn up); ``labels`` name the three physical axes (for
    example world axes in mm). Returns the ``AxesImage``.
    """
    for attr in ("image", "row_step", "col_step", "corner"):
        if not hasattr(s, attr):
            raise TypeError(f"s must be a slice of volvis_ref.render.mpr (no {attr!r}), "
                            f"got {type(s).__name__}")
    if len(labels) != 3:
        raise ValueError(f"labels must name 3 axes, got {len(labels)}")
    a, b = int(np.argmax(np.abs(s.row_step))), int(np.argmax(np.abs(s.col_step)))
    h_a, h_b = s.row_step[a], s.col_step[b]
    first_a, first_b = s.corner[a], s.corner[b]
    last_a = first_a + (s.image.shape[0] - 1) * h_a
    last_b = first_b + (s.image.shape[1] - 1) * h_b
    imshow_kwargs.setdefault("cmap", "gray")
    im = ax.imshow(s.image.T, origin="lower",
                   extent=(first_a - h_a / 2, last_a + h_a / 2, first_b - h_b / 2,
                           last_b + h_b / 2), **imshow_kwargs)
    ax.set(xlabel=labels[a], ylabel=labels[b])
    return im


def draw_grid(ax, grid, *, highlight=None, title=None, point_size=3, edge="0.35"):
    """Draw a 2D grid of :mod:`volvis_ref.grids`: its cells as polygons, its points as dots.

    Axis ``i`` goes right, ``j`` up. ``highlight`` (a cell index) fills one
    cell. Grids without cells (scattered points) draw their points only.
    """
    from matplotlib.collections import PolyCollection

    pts = np.asarray(getattr(grid, "points", None)) if hasattr(grid, "points") else None
    if pts is None or pts.ndim != 2 or pts.shape[1] != 2:
        raise TypeError(f"grid must be a 2D volvis_ref.grids grid, got {type(grid).__name__}")
    if grid.n_cells:
        polys = pts[grid.cells]
        ax.add_collection(PolyCollection(polys, facecolors="none", edgecolors=edge,
                                         linewidths=0.8))
        if highlight is not None and highlight >= 0:
            if highlight >= grid.n_cells:
                raise ValueError(f"highlight must be a cell index below {grid.n_cells}, "
                                 f"got {highlight}")
            ax.add_collection(PolyCollection(polys[[highlight]], facecolors="tab:orange",
                                             edgecolors="tab:red", alpha=0.6, linewidths=1.5))
    ax.plot(pts[:, 0], pts[:, 1], "o", color="k", ms=point_size)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xticks([])
    ax.set_yticks([])
    if title:
        ax.set_title(title)
    return ax


def show_image(ax, values, extent, *, cmap="terrain"):
    """Draw a 2D array ``values[i, j]`` with ``i`` to the right and ``j`` up.

    ``extent`` is ``(i_lo, i_hi, j_lo, j_hi)`` in physical units; the
    picture is interpolated bilinearly for display. Returns the ``AxesImage``.
    """
    from volvis_ref._validate import as_vector

    values = np.asarray(values)
    if values.ndim != 2:
        raise ValueError(f"values must be a 2D array, got shape {values.shape}")
    extent = tuple(as_vector(extent, 4, name="extent"))
    return ax.imshow(values.T, origin="lower", extent=extent, cmap=cmap,
                     interpolation="bilinear")


def draw_polylines(ax, lines, **style):
    """Draw polylines (a list of ``(n, 2)`` arrays, or :class:`~volvis_ref.mesh.Polylines`).

    ``style`` goes to ``ax.plot`` (default black, width 1.2).
    """
    style = {"color": "k", "lw": 1.2, **style}
    for line in lines:
        line = np.asarray(line)
        if line.ndim != 2 or line.shape[1] != 2:
            raise ValueError(f"lines must hold (n, 2) arrays, got shape {line.shape}")
        ax.plot(line[:, 0], line[:, 1], **style)
    return ax


def draw_sign_grid(ax, values, level, title=None):
    """Draw a 2D grid's samples as filled (``>= level``, inside) or open dots, with their values.

    Grid lines join the samples; sample ``(i, j)`` sits at ``(i, j)``.
    """
    values = np.asarray(values, dtype=float)
    if values.ndim != 2:
        raise ValueError(f"values must be a 2D array, got shape {values.shape}")
    ni, nj = values.shape
    for i in range(ni):
        ax.plot([i, i], [0, nj - 1], color="0.8", lw=1, zorder=0)
    for j in range(nj):
        ax.plot([0, ni - 1], [j, j], color="0.8", lw=1, zorder=0)
    ii, jj = np.meshgrid(np.arange(ni), np.arange(nj), indexing="ij")
    pos = values >= level
    ax.scatter(ii[pos], jj[pos], s=90, c="k", zorder=3)
    ax.scatter(ii[~pos], jj[~pos], s=90, facecolors="w", edgecolors="k", zorder=3)
    for i in range(ni):
        for j in range(nj):
            ax.annotate(f"{values[i, j]:g}", (i, j), xytext=(7, 5), textcoords="offset points",
                        fontsize=8, color="0.3")
    ax.set(aspect="equal", xlim=(-0.5, ni - 0.5), ylim=(-0.5, nj - 0.5))
    if title:
        ax.set_title(title)
    return ax
