"""Plotting helpers for the lessons: meshes in matplotlib, and off-screen pyvista pictures.

These draw; they compute nothing the lessons teach. Axes are ``i, j, k`` as
everywhere in volvis (a vertex ``(i, j, k)`` is drawn at x = i, y = j, z = k;
nothing is flipped).

* :func:`show_mesh` draws a :class:`~volvis_ref.mesh.Mesh` into a matplotlib
  3D axes, flat-shaded by a fixed light, fast enough for a few ten thousand
  triangles.
* :func:`render_mesh` renders a larger mesh off-screen with pyvista (VTK)
  and returns the picture as an ``(H, W, 3)`` uint8 array for ``imshow``.

matplotlib and pyvista are imported when a function is called, so
``import volvis_ref`` does not need them.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._validate import as_vector
from volvis_ref.mesh import Mesh

__all__ = ["face_shading", "render_mesh", "show_mesh"]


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
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    from matplotlib.colors import to_rgb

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
