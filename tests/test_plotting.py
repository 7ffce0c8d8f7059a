"""volvis_ref.plotting: shading against hand-computed truths, drawing into matplotlib."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import volvis_ref as vr  # noqa: E402
from volvis_ref.mesh import Mesh  # noqa: E402
from volvis_ref.plotting import face_shading, show_mesh  # noqa: E402


def _two_triangles():
    # one triangle in the plane k = 0 (normal +k), one in the plane i = 0 (normal +i)
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    return Mesh(vertices, np.array([[0, 1, 2], [0, 2, 3]]))


def test_face_shading_is_lambert_of_the_face_normal():
    mesh = _two_triangles()
    s = face_shading(mesh, light=(0.0, 0.0, 2.0), ambient=0.2)
    np.testing.assert_allclose(s, [1.0, 0.2])          # facing the light; edge-on
    s = face_shading(mesh, light=(1.0, 0.0, 1.0), ambient=0.0)
    np.testing.assert_allclose(s, [np.sqrt(0.5), np.sqrt(0.5)])


def test_one_sided_shading_darkens_the_back():
    mesh = _two_triangles()
    np.testing.assert_allclose(face_shading(mesh, light=(0, 0, -1), ambient=0.3), [1.0, 0.3])
    np.testing.assert_allclose(
        face_shading(mesh, light=(0, 0, -1), ambient=0.3, two_sided=False), [0.3, 0.3])


def test_zero_area_triangle_gets_the_ambient_level():
    mesh = Mesh(np.array([[0, 0, 0], [1, 1, 1], [2, 2, 2]], dtype=float), np.array([[0, 1, 2]]))
    np.testing.assert_allclose(face_shading(mesh, ambient=0.35), [0.35])


def test_show_mesh_adds_one_coloured_triangle_per_face_and_frames_a_cube():
    mesh = _two_triangles()
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    before = mesh.vertices.copy()
    coll = show_mesh(ax, mesh, "t", color="tab:orange", alpha=0.5, edges=False)
    np.testing.assert_array_equal(mesh.vertices, before)     # input untouched
    face_colors = coll.get_facecolor()
    assert len(face_colors) == mesh.n_faces
    np.testing.assert_allclose(face_colors[:, 3], 0.5)
    for lim in (ax.get_xlim(), ax.get_ylim(), ax.get_zlim()):
        assert lim[1] - lim[0] == pytest.approx(1.0)
    plt.close(fig)


@pytest.mark.parametrize("kwargs, match", [
    (dict(color=(2.0, 0.0, 0.0)), "color"),
    (dict(alpha=1.5), "alpha"),
    (dict(light=(0.0, 0.0, 0.0)), "light"),
])
def test_show_mesh_names_a_bad_parameter(kwargs, match):
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    with pytest.raises(ValueError, match=match):
        show_mesh(ax, _two_triangles(), **kwargs)
    plt.close(fig)


def test_show_mesh_refuses_a_non_mesh():
    fig = plt.figure()
    with pytest.raises(TypeError, match="mesh"):
        show_mesh(fig.add_subplot(projection="3d"), np.zeros((3, 3)))
    plt.close(fig)


def test_render_mesh_draws_the_mesh_off_screen():
    from volvis_ref.plotting import render_mesh

    mesh = _two_triangles()
    image = render_mesh(mesh, [(3.0, 2.0, 2.5), (0.3, 0.3, 0.3), (0.0, 0.0, 1.0)],
                        color="red", size=(64, 48), background="white")
    assert image.shape == (48, 64, 3) and image.dtype == np.uint8
    reddish = (image[..., 0] > 100) & (image[..., 1] < 80)
    assert 0 < np.count_nonzero(reddish) < image.shape[0] * image.shape[1]
    with pytest.raises(ValueError, match="faces"):
        render_mesh(Mesh(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)),
                    [(1, 0, 0), (0, 0, 0), (0, 0, 1)])


def test_render_mesh_draws_nested_meshes_with_their_colours():
    from volvis_ref.plotting import render_mesh

    big = _two_triangles()
    small = Mesh(big.vertices * 0.5 + 0.1, big.faces)
    cam = [(3.0, 2.0, 2.5), (0.3, 0.3, 0.3), (0.0, 0.0, 1.0)]
    image = render_mesh([big, small], cam, color=["red", (0.0, 0.0, 1.0)], opacity=[0.4, 1.0],
                        size=(64, 48))
    blue = (image[..., 2] > 100) & (image[..., 0] < 200)
    assert np.count_nonzero(blue) > 0
    with pytest.raises(ValueError, match="color"):
        render_mesh([big, small], cam, color=["red", "blue", "green"])
    with pytest.raises(ValueError, match="opacity"):
        render_mesh(big, cam, opacity=1.5)


def test_transfer_function_draws_colours_and_opacity():
    def tf(x):
        return np.stack([x, 1 - x, 0 * x, x * x], axis=1)

    fig, ax = plt.subplots()
    try:
        vr.plotting.transfer_function(ax, tf, 0.0, 1.0)
        lines = ax.get_lines()
        assert len(lines) == 2
        y = lines[1].get_ydata()
        np.testing.assert_allclose(y, np.clip(np.asarray(tf(lines[1].get_xdata()))[:, 3], 0, 1))
        assert ax.get_xlabel() == "value" and ax.get_ylabel() == "opacity"
        with pytest.raises(ValueError, match="lo"):
            vr.plotting.transfer_function(ax, tf, 1.0, 0.0)
        with pytest.raises(TypeError, match="tf"):
            vr.plotting.transfer_function(ax, 3, 0.0, 1.0)
        with pytest.raises(ValueError, match="RGBA"):
            vr.plotting.transfer_function(ax, lambda x: x, 0.0, 1.0)
    finally:
        plt.close(fig)


def test_view_graph_marks_tree_and_removed_edges():
    edges = [(0, 1), (1, 2), (2, 3), (3, 0), (0, 2)]
    fig, ax = plt.subplots()
    try:
        vr.plotting.view_graph(ax, edges, 4, tree=[(0, 1), (2, 1), (2, 3)], removed=[(0, 2)])
        styles = [(ln.get_color(), ln.get_linestyle(), ln.get_linewidth()) for ln in ax.get_lines()]
        assert styles.count(("k", "-", 3.0)) == 3
        assert styles.count(("tab:red", "--", 1.5)) == 1
        assert styles.count(("0.8", "-", 1.5)) == 1
        assert [t.get_text() for t in ax.texts] == ["0", "1", "2", "3"]
        with pytest.raises(ValueError, match="edges"):
            vr.plotting.view_graph(ax, [(0, 5)], 4)
        with pytest.raises(ValueError, match="colors"):
            vr.plotting.view_graph(ax, edges, 4, colors=["r"])
    finally:
        plt.close(fig)


def test_show_slice_places_pixels_in_physical_coordinates():
    from volvis_ref.field import Field

    f = Field(np.arange(4 * 5 * 6, dtype=float).reshape(4, 5, 6), spacing=(1.0, 2.0, 0.5),
              origin=(10.0, 20.0, 30.0))
    fig, ax = plt.subplots()
    try:
        im = vr.plotting.show_slice(ax, f, 0, 2)
        np.testing.assert_array_equal(im.get_array(), f.values[2].T)
        assert im.get_extent() == [19.0, 29.0, 29.75, 32.75]
        assert ax.get_title() == "i = 12.00"
        with pytest.raises(ValueError, match="index"):
            vr.plotting.show_slice(ax, f, 0, 4)
        with pytest.raises(TypeError, match="field"):
            vr.plotting.show_slice(ax, f.values, 0, 1)
    finally:
        plt.close(fig)


def test_draw_grid_draws_one_polygon_per_cell():
    from volvis_ref import grids

    g = grids.UniformGrid((3, 4), spacing=(1.0, 1.0))
    fig, ax = plt.subplots()
    try:
        vr.plotting.draw_grid(ax, g, highlight=0, title="u")
        polys = ax.collections[0].get_paths()
        assert len(polys) == g.n_cells == 6
        assert len(ax.collections) == 2 and ax.get_title() == "u"
        assert len(ax.get_lines()[0].get_xdata()) == 12
        with pytest.raises(ValueError, match="highlight"):
            vr.plotting.draw_grid(ax, g, highlight=6)
    finally:
        plt.close(fig)


def test_lesson_03_drawings():
    values = np.array([[1.0, 5.0, 2.0], [6.0, 7.0, 1.0]])
    fig, ax = plt.subplots()
    try:
        im = vr.plotting.show_image(ax, values, (0, 1, 0, 2))
        np.testing.assert_array_equal(im.get_array(), values.T)
        vr.plotting.draw_polylines(ax, [np.array([[0, 0], [1, 1.0]])], color="C1")
        assert ax.get_lines()[-1].get_color() == "C1"
        with pytest.raises(ValueError, match="lines"):
            vr.plotting.draw_polylines(ax, [np.zeros((3, 3))])
        with pytest.raises(ValueError, match="values"):
            vr.plotting.show_image(ax, np.zeros(3), (0, 1, 0, 1))
    finally:
        plt.close(fig)
    fig, ax = plt.subplots()
    try:
        vr.plotting.draw_sign_grid(ax, values, 5.0, title="t")
        filled, hollow = ax.collections
        assert len(filled.get_offsets()) == 3 and len(hollow.get_offsets()) == 3
        assert sorted(t.get_text() for t in ax.texts) == sorted(["1", "5", "2", "6", "7", "1"])
    finally:
        plt.close(fig)
