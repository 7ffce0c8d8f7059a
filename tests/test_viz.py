"""volvis_ref.viz: off-screen pictures checked against the geometry they must show.

Truths used: a Camera's own projection (``Camera.project``, VTK's conventions)
says where a sphere must appear and how large; the colour map's end colours
(matplotlib's viridis) say which half of a two-valued field is where; the
background colour says which pixels are empty.
"""

from __future__ import annotations

import os
import subprocess
import sys

os.environ["PYVISTA_OFF_SCREEN"] = "true"

import matplotlib  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from volvis_ref import viz  # noqa: E402
from volvis_ref.field import Field  # noqa: E402
from volvis_ref.mesh import Mesh, Polylines  # noqa: E402
from volvis_ref.render import Camera  # noqa: E402

pv = pytest.importorskip("pyvista")

SIZE = (160, 120)  # (width, height)
WHITE = np.array([255, 255, 255])


@pytest.fixture(autouse=True)
def _off_screen(monkeypatch):
    monkeypatch.setenv("PYVISTA_OFF_SCREEN", "true")


def _sphere_mesh(center=(0.0, 0.0, 0.0), radius=1.0) -> Mesh:
    return Mesh.from_pyvista(pv.Sphere(radius=radius, center=center, theta_resolution=48,
                                       phi_resolution=48))


def _drawn(image: np.ndarray) -> np.ndarray:
    """Mask of the pixels that differ from the white background."""
    return np.any(image != WHITE, axis=-1)


def _near(image: np.ndarray, rgb, tol: int = 3) -> np.ndarray:
    return np.all(np.abs(image.astype(int) - np.asarray(rgb, dtype=int)) <= tol, axis=-1)


def _viridis(v: float) -> np.ndarray:
    return np.round(np.array(matplotlib.colormaps["viridis"](v)[:3]) * 255).astype(int)


def _half_field(shape=(20, 20, 20)) -> Field:
    values = np.zeros(shape)
    values[shape[0] // 2:] = 1.0
    return Field(values, name="half")


# --------------------------------------------------------------------------- import
def test_import_volvis_ref_does_not_import_pyvista():
    code = ("import sys, volvis_ref as vr\n"
            "assert 'pyvista' not in sys.modules, 'import volvis_ref'\n"
            "viz = vr.viz\n"
            "assert viz.screenshot is not None\n"
            "assert 'pyvista' not in sys.modules, 'vr.viz'\n"
            "assert 'viz' in dir(vr)\n")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=120, cwd=os.path.dirname(os.path.dirname(__file__)))
    assert result.returncode == 0, result.stderr


# --------------------------------------------------------------------------- pictures
def test_screenshot_is_deterministic_and_not_empty():
    mesh = _sphere_mesh()
    first = viz.screenshot(mesh, window_size=SIZE)
    second = viz.screenshot(mesh, window_size=SIZE)
    assert first.shape == (SIZE[1], SIZE[0], 3) and first.dtype == np.uint8
    np.testing.assert_array_equal(first, second)
    drawn = _drawn(first)
    assert 0.05 * drawn.size < np.count_nonzero(drawn) < drawn.size


@pytest.mark.parametrize("center", [(0.0, 0.0, 0.0), (30.0, -12.0, 7.5)])
def test_a_sphere_appears_centred_and_round(center):
    image = viz.screenshot(_sphere_mesh(center=center), window_size=SIZE, axes=False)
    rows, cols = np.nonzero(_drawn(image))
    assert rows.size > 0.1 * image.shape[0] * image.shape[1]
    assert rows.mean() == pytest.approx((SIZE[1] - 1) / 2, abs=1.0)
    assert cols.mean() == pytest.approx((SIZE[0] - 1) / 2, abs=1.0)
    height, width = np.ptp(rows) + 1, np.ptp(cols) + 1
    assert abs(int(height) - int(width)) <= 2


@pytest.mark.parametrize("projection", ["perspective", "parallel"])
def test_camera_view_puts_the_sphere_where_camera_project_says(projection):
    center, radius = np.array([1.0, 2.0, -0.5]), 0.6
    cam = Camera((9.0, 5.0, 3.0), (0.5, 1.2, -1.0), (0.0, 0.0, 1.0), projection=projection,
                 view_angle=30.0, image_size=(120, 160))
    image = viz.screenshot(_sphere_mesh(center=tuple(center), radius=radius), camera=cam,
                           axes=False)
    assert image.shape == (120, 160, 3)
    rows, cols = np.nonzero(_drawn(image))
    row, col = cam.project(center[None])[0]
    assert rows.mean() == pytest.approx(row, abs=1.0)
    assert cols.mean() == pytest.approx(col, abs=1.0)
    if projection == "parallel":
        # the silhouette is a disc of radius r / parallel_scale * (H / 2) pixels (give or
        # take the pixels its edge touches)
        r_pixels = radius / cam.parallel_scale * (cam.image_size[0] / 2)
        assert np.pi * (r_pixels - 1) ** 2 <= rows.size <= np.pi * (r_pixels + 1) ** 2


def test_slices_show_the_two_values_of_a_half_field_on_their_sides():
    field = _half_field()
    c = (field.shape[0] - 1) / 2
    # looking down axis 2 onto the slice k = centre: axis 0 to the right, axis 1 up
    cam = Camera((c, c, 60.0), (c, c, c), (0.0, 1.0, 0.0), projection="parallel",
                 parallel_scale=12.0, image_size=(120, 160))
    before = np.array(field.values)
    image = viz.screenshot(field, camera=cam, axes=False, scalar_bar=False)
    np.testing.assert_array_equal(field.values, before)
    low, high = _near(image, _viridis(0.0)), _near(image, _viridis(1.0))
    assert np.count_nonzero(low) > 1000 and np.count_nonzero(high) > 1000
    (r0, c0), (r1, c1) = cam.project(np.array([[3.0, c, c], [16.0, c, c]]))
    assert low[int(round(r0)), int(round(c0))] and high[int(round(r1)), int(round(c1))]
    # values 0 and 1 only: apart from the band between index 9 and 10 and the grid box's
    # outline (with the pixels its edges blend into), nothing else is drawn
    other_rows, other_cols = np.nonzero(_drawn(image) & ~low & ~high)
    band = cam.project(np.array([[9.0, c, c], [10.0, c, c]]))[:, 1]
    (top, left), (bottom, right) = cam.project(np.array([[0.0, 19.0, c], [19.0, 0.0, c]]))
    in_band = (other_cols >= band.min() - 1) & (other_cols <= band.max() + 1)
    on_edge = ((np.abs(other_cols - left) <= 2) | (np.abs(other_cols - right) <= 2)
               | (np.abs(other_rows - top) <= 2) | (np.abs(other_rows - bottom) <= 2))
    assert np.all(in_band | on_edge)


def test_a_flat_field_is_seen_from_above_axis_0_to_the_right():
    values = np.zeros((20, 10))
    values[10:] = 1.0
    image = viz.screenshot(Field(values), window_size=SIZE, axes=False, scalar_bar=False)
    low, high = _near(image, _viridis(0.0)), _near(image, _viridis(1.0))
    assert np.count_nonzero(low) > 500 and np.count_nonzero(high) > 500
    assert np.nonzero(low)[1].mean() < np.nonzero(high)[1].mean()
    # axis 0 is twice as long as axis 1: the image is wider than tall
    rows, cols = np.nonzero(low | high)
    assert np.ptp(cols) > 1.6 * np.ptp(rows)


@pytest.mark.parametrize("mode", ["isosurface", "volume"])
def test_isosurface_and_volume_modes_draw_something_deterministic(mode):
    from volvis_ref.datasets import sphere

    field = sphere(shape=(24, 24, 24))
    first = viz.screenshot(field, mode=mode, window_size=SIZE)
    np.testing.assert_array_equal(first, viz.screenshot(field, mode=mode, window_size=SIZE))
    without = viz.screenshot(field, mode=mode, window_size=SIZE, axes=False, scalar_bar=False)
    assert np.count_nonzero(_drawn(without)) > 0.05 * without.shape[0] * without.shape[1]


def test_isosurface_level_moves_the_surface():
    from volvis_ref.datasets import sphere

    field = sphere(shape=(24, 24, 24), radius=0.8)
    cam = Camera((0.0, 0.0, 8.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), projection="parallel",
                 parallel_scale=1.5, image_size=(100, 100))
    inner = viz.screenshot(field, mode="isosurface", level=0.4, camera=cam, axes=False)
    outer = viz.screenshot(field, mode="isosurface", camera=cam, axes=False)  # field.level 0
    # 50 pixels per 1.5 units: the surfaces are discs of radius 0.4 and 0.8, 13.3 and 26.7
    # pixels; the grid box's outline is 33.3 pixels from the centre, outside the window used
    rr, cc = np.mgrid[:100, :100]
    window = np.hypot(rr - 49.5, cc - 49.5) < 31
    n_inner = np.count_nonzero(_drawn(inner) & window)
    n_outer = np.count_nonzero(_drawn(outer) & window)
    scale = 50 / 1.5
    assert np.pi * (0.4 * scale - 1) ** 2 <= n_inner <= np.pi * (0.4 * scale + 1) ** 2
    assert np.pi * (0.8 * scale - 1) ** 2 <= n_outer <= np.pi * (0.8 * scale + 1) ** 2


def test_a_point_cloud_with_normals_draws_arrows():
    from volvis_ref.datasets import sample_sphere

    points, normals = sample_sphere(150)
    p_before, n_before = points.copy(), normals.copy()
    # seen along axis 2, 40 pixels per unit: the unit sphere's points (balls of radius
    # 0.018 * diagonal) stay inside a disc of 1.07 units; outward arrows leave it
    cam = Camera((0.0, 0.0, 10.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), projection="parallel",
                 parallel_scale=1.5, image_size=(120, 160))
    rr, cc = np.mgrid[:120, :160]
    outside = np.hypot(rr - 59.5, cc - 79.5) > 40 * 1.07 + 1
    plain = viz.screenshot(points, camera=cam, axes=False)
    arrows = viz.screenshot(points, normals=normals, camera=cam, axes=False)
    np.testing.assert_array_equal(points, p_before)
    np.testing.assert_array_equal(normals, n_before)
    assert np.count_nonzero(_drawn(plain)) > 1000
    assert np.count_nonzero(_drawn(plain) & outside) == 0
    assert np.count_nonzero(_drawn(arrows) & outside) > 200
    # inward normals point into the disc
    assert np.count_nonzero(_drawn(viz.screenshot(points, normals=-normals, camera=cam,
                                                  axes=False)) & outside) == 0
    # a zero normal draws no arrow: all-zero normals give the plain picture
    np.testing.assert_array_equal(
        viz.screenshot(points, normals=np.zeros_like(normals), camera=cam, axes=False), plain)
    # the same cloud as a pyvista dataset with normals draws the same
    from volvis_ref.interop import points_to_pyvista

    np.testing.assert_array_equal(
        viz.screenshot(points_to_pyvista(points, normals), camera=cam, axes=False), arrows)


def test_a_list_is_one_scene_with_one_palette_colour_per_object():
    from volvis_ref.datasets import sample_sphere

    mesh = _sphere_mesh(center=(-2.0, 0.0, 0.0), radius=0.8)
    points, _ = sample_sphere(200, center=(2.0, 0.0, 0.0), radius=0.8)
    image = viz.screenshot([mesh, points], window_size=SIZE, axes=False)
    orange = (image[..., 0].astype(int) - image[..., 2] > 60)   # PALETTE[0], lit
    blue = (image[..., 2].astype(int) - image[..., 0] > 60)     # PALETTE[1], lit
    assert np.count_nonzero(orange) > 300 and np.count_nonzero(blue) > 100
    np.testing.assert_array_equal(
        viz.screenshot((mesh, points), window_size=SIZE, axes=False), image)
    alone = viz.screenshot(mesh, window_size=SIZE, axes=False)
    assert not np.array_equal(alone, image)
    assert viz.PALETTE[0] == "#E69F00" and viz.PALETTE[1] == "#56B4E9"


def test_a_scene_of_polylines_a_flat_field_and_a_camera():
    from volvis_ref.contour import marching_squares

    ii, jj = np.meshgrid(np.arange(32.0), np.arange(32.0), indexing="ij")
    field = Field(np.hypot(ii - 15.5, jj - 15.5), name="distance")
    lines = marching_squares(field, 10.0)
    assert isinstance(lines, Polylines)
    image = viz.screenshot([field, lines], window_size=SIZE, axes=False, scalar_bar=False)
    line_pixels = _near(image, [0xE6, 0x9F, 0x00], tol=40)
    assert np.count_nonzero(line_pixels) > 100
    levels = marching_squares(field, [5.0, 10.0])
    assert np.count_nonzero(_drawn(viz.screenshot(levels, window_size=SIZE))) > 100
    cam = Camera((40.0, 40.0, 40.0), (15.5, 15.5, 0.0), (0.0, 0.0, 1.0), image_size=(60, 80))
    with_camera = viz.screenshot([cam, field], window_size=SIZE, axes=False)
    assert np.count_nonzero(_near(with_camera, [0x33, 0x33, 0x33], tol=40)) > 50


def test_axes_labels_and_title_add_ink():
    mesh = _sphere_mesh()
    bare = viz.screenshot(mesh, window_size=SIZE, axes=False)
    labelled = viz.screenshot(mesh, window_size=SIZE, units="mm", title="a ball")
    assert np.count_nonzero(_near(labelled, [0x33, 0x33, 0x33], tol=60)) > np.count_nonzero(
        _near(bare, [0x33, 0x33, 0x33], tol=60)) + 100


def test_long_field_names_are_cut_in_the_colour_bar_and_units_come_from_the_objects():
    assert viz._scalar_bar("MNI ICBM152 2009a T1")["title"] == "MNI ICBM152 2..."
    assert viz._scalar_bar("density")["title"] == "density"

    class Measured:
        units = "mm"

    assert viz._units([Measured(), _sphere_mesh()], None) == "mm"
    assert viz._units([Measured()], "cm") == "cm"
    assert viz._units([_sphere_mesh()], None) is None


def test_nice_bounds_widen_to_round_ticks():
    bounds, counts = viz._nice_bounds((-1.27, 1.24, 0.0, 1.0, 5.0, 5.0))
    assert bounds == (-1.5, 1.5, 0.0, 1.0, 5.0, 5.0)
    assert counts == [7, 5, 1]


# --------------------------------------------------------------------------- show
def test_show_off_screen_returns_the_plotter_with_the_picture():
    mesh = _sphere_mesh()
    p = viz.show(mesh, window_size=SIZE)
    try:
        assert isinstance(p, pv.Plotter)
        np.testing.assert_array_equal(np.asarray(p.image)[..., :3],
                                      viz.screenshot(mesh, window_size=SIZE))
    finally:
        p.close()


def test_show_in_a_notebook_without_trame_displays_the_png(monkeypatch):
    import io

    import IPython.display
    from matplotlib.image import imread

    shown = []
    monkeypatch.setattr(viz, "_in_notebook", lambda: True)
    monkeypatch.setattr(viz, "_trame_available", lambda: False)
    monkeypatch.setattr(IPython.display, "display", lambda obj: shown.append(obj))
    monkeypatch.delenv("PYVISTA_OFF_SCREEN")
    monkeypatch.setattr(pv, "OFF_SCREEN", False)
    assert viz._choose_backend("auto") == "static"
    mesh = _sphere_mesh()
    p = viz.show(mesh, window_size=SIZE)
    p.close()
    assert len(shown) == 1 and isinstance(shown[0], IPython.display.Image)
    decoded = imread(io.BytesIO(shown[0].data), format="png")
    np.testing.assert_array_equal(np.round(decoded[..., :3] * 255).astype(np.uint8),
                                  viz.screenshot(mesh, window_size=SIZE))


def test_backend_choice(monkeypatch):
    monkeypatch.setattr(viz, "_in_notebook", lambda: True)
    monkeypatch.setattr(viz, "_trame_available", lambda: True)
    assert viz._choose_backend("auto") == "static"          # off-screen wins
    monkeypatch.delenv("PYVISTA_OFF_SCREEN")
    monkeypatch.setattr(pv, "OFF_SCREEN", False)
    monkeypatch.setenv("DISPLAY", ":0")
    assert viz._choose_backend("auto") == "trame"
    monkeypatch.setattr(viz, "_in_notebook", lambda: False)
    assert viz._choose_backend("auto") == "window"
    assert viz._choose_backend("static") == "static"


def test_trame_backend_without_trame_says_how_to_install(monkeypatch):
    monkeypatch.setattr(viz, "_trame_available", lambda: False)
    with pytest.raises(ImportError, match="volvis\\[jupyter\\]"):
        viz.show(_sphere_mesh(), backend="trame")


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("obj, kwargs, error, match", [
    ("sphere", {}, TypeError, "obj"),
    ([], {}, ValueError, "obj"),
    (np.zeros((5, 2)), {}, ValueError, "obj"),
    (np.array([[0.0, np.nan, 0.0]]), {}, ValueError, "obj"),
    (None, {}, TypeError, "obj"),
    ("mesh+3", {}, TypeError, r"obj\[1\]"),
    ("mesh", dict(mode="surface"), ValueError, "mode"),
    ("mesh", dict(window_size=(0, 10)), ValueError, "window_size"),
    ("mesh", dict(window_size=(10.5, 10)), TypeError, "window_size"),
    ("mesh", dict(camera="front"), TypeError, "camera"),
    ("mesh", dict(normals=np.zeros((3, 3))), ValueError, "normals"),
    ("cloud", dict(normals=np.zeros((4, 3))), ValueError, "normals"),
    ("field", dict(level=0.5), ValueError, "level"),
    ("field", dict(mode="isosurface", level=7.0), ValueError, "level"),
    ("field", dict(mode="isosurface", level="high"), TypeError, "level"),
    ("field", dict(point=(100.0, 0.0, 0.0)), ValueError, "point"),
    ("field", dict(opacity="linear"), ValueError, "opacity"),
    ("field", dict(clim=(1.0, 0.0)), ValueError, "clim"),
    ("field", dict(cmap="no-such-map"), ValueError, "cmap"),
    ("field", dict(cmap=3), TypeError, "cmap"),
    ("field", dict(axes=1), TypeError, "axes"),
    ("field", dict(units=3), TypeError, "units"),
    ("field", dict(title=3), TypeError, "title"),
    ("field1d", {}, ValueError, "obj"),
    ("field2d", dict(mode="volume"), ValueError, "mode"),
    ("nanfield", dict(mode="volume"), ValueError, "obj"),
    ("empty_mesh", {}, ValueError, "obj"),
])
def test_bad_input_names_the_parameter(obj, kwargs, error, match):
    objects = {
        "mesh": _sphere_mesh(),
        "mesh+3": [_sphere_mesh(), 3],
        "cloud": np.zeros((5, 3)),
        "field": _half_field((6, 6, 6)),
        "field1d": Field(np.arange(5.0)),
        "field2d": Field(np.zeros((4, 4))),
        "nanfield": Field(np.where(np.eye(4)[:, :, None] > 0, np.nan, 1.0) * np.ones((4, 4, 4))),
        "empty_mesh": Mesh(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)),
    }
    target = objects.get(obj, obj) if isinstance(obj, str) else obj
    with pytest.raises(error, match=match):
        viz.screenshot(target, **kwargs)


def test_bad_backend_and_foreign_options():
    with pytest.raises(ValueError, match="backend"):
        viz.show(_sphere_mesh(), backend="qt")
    with pytest.raises(TypeError, match="off_screen"):
        viz.screenshot(_sphere_mesh(), off_screen=False)
    with pytest.raises(TypeError, match="notebook"):
        viz.show(_sphere_mesh(), notebook=True)


def test_inputs_are_not_modified():
    from volvis_ref.datasets import sphere

    mesh = _sphere_mesh()
    field = sphere(shape=(12, 12, 12))
    points = np.random.default_rng(3).normal(size=(40, 3))
    normals = points / np.linalg.norm(points, axis=1, keepdims=True)
    cam = Camera((5.0, 4.0, 3.0), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), image_size=(30, 40))
    copies = [np.array(a) for a in (mesh.vertices, mesh.faces, field.values, points, normals,
                                    cam.position, cam.focal_point)]
    viz.screenshot([mesh, field, cam], window_size=SIZE)
    viz.screenshot(points, normals=normals, window_size=SIZE, camera=cam)
    viz.screenshot(field, mode="isosurface", window_size=SIZE)
    for before, after in zip(copies, (mesh.vertices, mesh.faces, field.values, points, normals,
                                      cam.position, cam.focal_point)):
        np.testing.assert_array_equal(before, after)
    assert points.flags.writeable and normals.flags.writeable


def _tetra(offset=0.0):
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float) + offset
    return Mesh(v, np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]))


def test_side_by_side_shifts_copies_and_frames_the_row():
    a, b = _tetra(), _tetra()
    row, camera = viz.side_by_side([a, b], 2.0, height=200)
    shift = row[1].vertices - row[0].vertices
    np.testing.assert_allclose(np.linalg.norm(shift, axis=1), 2.0)
    np.testing.assert_allclose(shift, shift[0] * np.ones((4, 1)))
    np.testing.assert_array_equal(a.vertices, _tetra().vertices)      # inputs untouched
    assert camera.image_size[0] == 200 and camera.image_size[1] > 200
    image = viz.screenshot(row, camera=camera)
    assert image.shape[:2] == (200, camera.image_size[1])
    with pytest.raises(TypeError, match="meshes"):
        viz.side_by_side([np.zeros((3, 3))], 1.0)
    with pytest.raises(ValueError, match="gap"):
        viz.side_by_side([a], -1.0)


def test_wireframe_has_the_meshes_edges():
    lines = viz.wireframe(_tetra())
    assert lines.n_cells == 6                       # a tetrahedron's edges
    with pytest.raises(TypeError, match="mesh"):
        viz.wireframe("mesh")
