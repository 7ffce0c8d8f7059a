"""Field <-> pyvista ImageData, and point clouds <-> pyvista / Open3D."""

import os
import subprocess
import sys

import numpy as np
import pytest

from volvis_ref.contour import marching_cubes
from volvis_ref.field import Field
from volvis_ref.grids import ScatteredPoints
from volvis_ref.interop import (
    _settle_numba_threads,
    colors_from_open3d,
    colors_from_pyvista,
    points_from_open3d,
    points_from_pyvista,
    points_to_open3d,
    points_to_pyvista,
)

pv = pytest.importorskip("pyvista")


def open3d_or_skip():
    """``pytest.importorskip("open3d")``, after numba has picked its threading
    layer (see ``volvis_ref.interop._settle_numba_threads``: Open3D's bundled
    TBB would otherwise make numba warn, an error under filterwarnings)."""
    _settle_numba_threads()
    return pytest.importorskip("open3d")


SPACING = (0.5, 2.0, 0.25)
ORIGIN = (1.0, -3.0, 0.5)


def random_field(shape=(4, 5, 6), dtype=np.float64, name="rho", seed=0):
    values = np.random.default_rng(seed).random(shape).astype(dtype)
    nd = len(shape)
    return Field(values, spacing=SPACING[:nd], origin=ORIGIN[:nd], name=name)


# --------------------------------------------------------------------------- #
# Field.to_pyvista                                                            #
# --------------------------------------------------------------------------- #

def test_to_pyvista_geometry():
    f = random_field()
    img = f.to_pyvista()
    assert isinstance(img, pv.ImageData)
    assert tuple(img.dimensions) == (4, 5, 6)
    assert np.allclose(img.spacing, SPACING, rtol=0, atol=0)
    assert np.allclose(img.origin, ORIGIN, rtol=0, atol=0)
    np.testing.assert_array_equal(img.direction_matrix, np.eye(3))
    assert img.point_data.active_scalars_name == "rho"
    assert img.point_data["rho"].dtype == np.float64


@pytest.mark.parametrize("index", [(0, 0, 0), (3, 0, 0), (0, 4, 0), (0, 0, 5), (1, 2, 3),
                                   (3, 4, 5), (2, 0, 4)])
def test_to_pyvista_sample_sits_at_its_physical_point(index):
    f = random_field()
    img = f.to_pyvista()
    position = np.asarray(ORIGIN) + np.asarray(index) * np.asarray(SPACING)
    pid = img.find_closest_point(position)
    np.testing.assert_allclose(img.points[pid], position, rtol=0, atol=1e-12)
    assert img.point_data["rho"][pid] == f.values[index]


def test_to_pyvista_probe_of_linear_field_between_samples():
    # trilinear interpolation reproduces a linear function exactly, so VTK's
    # probe at arbitrary points must give a . x (wrong axis order would not)
    a = np.array([1.0, -2.0, 5.0])
    base = Field(np.zeros((5, 6, 7)), spacing=SPACING, origin=ORIGIN)
    f = Field((base.points() @ a).reshape(base.shape), spacing=SPACING, origin=ORIGIN)
    lo, hi = f.bounds[:, 0], f.bounds[:, 1]
    query = np.random.default_rng(1).uniform(lo, hi, size=(50, 3))
    probed = pv.PolyData(query).sample(f.to_pyvista())
    np.testing.assert_array_equal(probed.point_data["vtkValidPointMask"], 1)
    np.testing.assert_allclose(probed.point_data["values"], query @ a, rtol=0, atol=1e-9)


@pytest.mark.parametrize("shape", [(7,), (4, 5), (4, 5, 6), (4, 5, 1), (1, 1, 1), (1, 3)])
@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_round_trip(shape, dtype):
    f = random_field(shape, dtype=dtype)
    img = f.to_pyvista()
    assert tuple(img.dimensions) == shape + (1,) * (3 - len(shape))
    g = Field.from_pyvista(img)
    assert g.shape == shape
    assert g.dtype == dtype
    np.testing.assert_array_equal(g.values, f.values)
    np.testing.assert_array_equal(g.spacing, f.spacing)
    np.testing.assert_array_equal(g.origin, f.origin)
    assert g.name == "rho"


def test_2d_field_is_padded_with_a_unit_axis():
    f = random_field((4, 5))
    img = f.to_pyvista()
    assert tuple(img.dimensions) == (4, 5, 1)
    assert tuple(img.spacing) == (0.5, 2.0, 1.0)
    assert tuple(img.origin) == (1.0, -3.0, 0.0)
    assert img.point_data["rho"][4] == f.values[0, 1]


def test_unnamed_field_uses_values():
    f = Field(np.arange(24.0).reshape(2, 3, 4))
    img = f.to_pyvista()
    assert list(img.point_data.keys()) == ["values"]
    assert Field.from_pyvista(img).name == ""


def test_big_endian_and_non_contiguous_values():
    raw = np.arange(60.0).reshape(3, 4, 5).astype(">f8")
    f = Field(raw[:, ::2, :])
    g = Field.from_pyvista(f.to_pyvista())
    np.testing.assert_array_equal(g.values, raw[:, ::2, :])


def test_to_pyvista_copies():
    f = random_field()
    img = f.to_pyvista()
    assert not np.shares_memory(np.asarray(img.point_data["rho"]), f.values)
    img.point_data["rho"][:] = -1.0
    assert f.values.min() >= 0.0


def test_from_pyvista_copies():
    img = random_field().to_pyvista()
    g = Field.from_pyvista(img)
    before = g.values.copy()
    img.point_data["rho"][:] = -1.0
    np.testing.assert_array_equal(g.values, before)


# --------------------------------------------------------------------------- #
# Field.from_pyvista on datasets made by pyvista                              #
# --------------------------------------------------------------------------- #

def test_from_pyvista_image_made_by_pyvista():
    img = pv.ImageData(dimensions=(3, 4, 5), spacing=(0.5, 1.0, 2.0), origin=(1.0, 2.0, 3.0))
    img.point_data["a"] = np.arange(60, dtype=np.int32)  # VTK order: x fastest
    f = Field.from_pyvista(img)
    assert f.shape == (3, 4, 5) and f.dtype == np.float64 and f.name == "a"
    i, j, k = np.meshgrid(np.arange(3), np.arange(4), np.arange(5), indexing="ij")
    np.testing.assert_array_equal(f.values, i + 3 * j + 12 * k)
    np.testing.assert_array_equal(f.spacing, [0.5, 1.0, 2.0])
    np.testing.assert_array_equal(f.origin, [1.0, 2.0, 3.0])
    # and the points agree with pyvista's own
    np.testing.assert_allclose(f.points()[np.ravel_multi_index((2, 1, 3), f.shape)],
                               img.points[2 + 3 * 1 + 12 * 3], rtol=0, atol=1e-12)


def test_from_pyvista_image_with_offset_extent():
    img = pv.ImageData(dimensions=(3, 4, 5), spacing=(0.5, 1.0, 2.0), origin=(1.0, 2.0, 3.0),
                       offset=(2, 0, 1))
    img.point_data["a"] = np.arange(60.0)
    f = Field.from_pyvista(img)
    np.testing.assert_array_equal(f.origin, img.points[0])
    vtk_id = np.arange(60).reshape(3, 4, 5, order="F").ravel()  # of values.flat[r]
    np.testing.assert_allclose(f.points(), img.points[vtk_id], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(f.values.ravel(), np.asarray(img.point_data["a"])[vtk_id])


def test_from_plain_vtk_image():
    from vtkmodules.vtkCommonDataModel import vtkImageData

    img = vtkImageData()
    img.DeepCopy(random_field().to_pyvista())
    assert not isinstance(img, pv.DataSet)
    np.testing.assert_array_equal(Field.from_pyvista(img).values, random_field().values)


def test_from_pyvista_picks_named_or_active_scalars():
    img = pv.ImageData(dimensions=(2, 3, 4))
    img.point_data["a"] = np.arange(24.0)
    img.point_data["b"] = -np.arange(24.0)
    img.point_data.active_scalars_name = "b"
    assert Field.from_pyvista(img).name == "b"
    f = Field.from_pyvista(img, scalars="a")
    assert f.name == "a" and f.values[1, 0, 0] == 1.0


def test_from_rectilinear_grid_with_uniform_axes():
    x = np.linspace(-1.0, 1.0, 5)
    y = np.array([2.0, 2.5, 3.0])
    z = (0.1 * np.arange(4)).astype(np.float32)  # float32 rounding is tolerated
    grid = pv.RectilinearGrid(x, y, z)
    grid.point_data["t"] = np.arange(grid.n_points, dtype=np.float64)
    f = Field.from_pyvista(grid)
    assert f.shape == (5, 3, 4)
    np.testing.assert_allclose(f.spacing, [0.5, 0.5, 0.1], rtol=1e-6)
    np.testing.assert_allclose(f.origin, [-1.0, 2.0, 0.0], atol=1e-12)
    np.testing.assert_array_equal(f.values.ravel(order="F"), np.arange(60.0))
    vtk_id = np.arange(60).reshape(5, 3, 4, order="F").ravel()  # of values.flat[r]
    np.testing.assert_allclose(f.points(), grid.points[vtk_id], atol=1e-6)


def test_rectilinear_non_uniform_is_refused():
    grid = pv.RectilinearGrid(np.array([0.0, 1.0, 3.0]), np.array([0.0, 1.0]),
                              np.array([0.0]))
    grid.point_data["t"] = np.zeros(grid.n_points)
    with pytest.raises(ValueError, match=r"dataset\.x must be uniformly spaced"):
        Field.from_pyvista(grid)


def test_rotated_image_is_refused():
    img = random_field().to_pyvista()
    img.direction_matrix = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    with pytest.raises(ValueError, match="dataset must have the identity direction matrix"):
        Field.from_pyvista(img)


def test_multi_component_array_is_refused():
    img = pv.ImageData(dimensions=(2, 3, 4))
    img.point_data["v"] = np.zeros((24, 3))
    with pytest.raises(ValueError, match=r"'v' of dataset has 3 components.*scalars="):
        Field.from_pyvista(img)
    img.point_data["s"] = np.zeros(24)
    with pytest.raises(ValueError, match="3 components"):
        Field.from_pyvista(img, scalars="v")


def test_bad_scalars():
    img = pv.ImageData(dimensions=(2, 3, 4))
    img.point_data["a"] = np.zeros(24)
    img.cell_data["c"] = np.zeros(6)
    with pytest.raises(ValueError, match=r"scalars: dataset has no point array 'zz'.*\['a'\]"):
        Field.from_pyvista(img, scalars="zz")
    with pytest.raises(ValueError, match="it is cell data"):
        Field.from_pyvista(img, scalars="c")
    with pytest.raises(TypeError, match="scalars must be a str"):
        Field.from_pyvista(img, scalars=0)


def test_no_or_ambiguous_point_data():
    img = pv.ImageData(dimensions=(2, 3, 4))
    with pytest.raises(ValueError, match="no point-data array"):
        Field.from_pyvista(img)
    img.point_data.set_array(np.zeros(24), "a")
    img.point_data.set_array(np.ones(24), "b")
    img.point_data.active_scalars_name = None
    with pytest.raises(ValueError, match="several point arrays.*scalars="):
        Field.from_pyvista(img)


@pytest.mark.parametrize("dataset", [np.zeros((2, 3, 4)), None, "image.vti"])
def test_from_pyvista_wrong_type(dataset):
    with pytest.raises(TypeError, match="dataset must be a pyvista.ImageData"):
        Field.from_pyvista(dataset)


def test_from_pyvista_poly_data_is_refused():
    with pytest.raises(TypeError, match="got PolyData"):
        Field.from_pyvista(pv.Sphere())


def test_from_pyvista_rejects_infinite_samples():
    img = pv.ImageData(dimensions=(2, 2, 2))
    img.point_data["a"] = np.array([0, 1, 2, np.inf, 4, 5, 6, 7], dtype=float)
    with pytest.raises(ValueError, match="infinite"):
        Field.from_pyvista(img)


# --------------------------------------------------------------------------- #
# VTK's contour of to_pyvista() against our marching cubes                    #
# --------------------------------------------------------------------------- #

def ellipsoid_field():
    spacing, origin = np.array([0.1, 0.07, 0.05]), np.array([-1.0, -0.8, -0.7])
    grid = Field(np.zeros((20, 24, 28)), spacing=spacing, origin=origin)
    x = grid.points()
    v = -(((x[:, 0] - 0.1) / 0.7) ** 2 + ((x[:, 1] + 0.05) / 0.5) ** 2 + (x[:, 2] / 0.6) ** 2)
    return Field(v.reshape(grid.shape), spacing=spacing, origin=origin, level=-0.8)


def test_pyvista_contour_matches_marching_cubes_in_physical_space():
    f = ellipsoid_field()
    vtk_surface = f.to_pyvista().contour([f.level])
    ours = marching_cubes(f, f.level)  # the Field brings its spacing and origin
    vtk_points = np.asarray(vtk_surface.points, dtype=np.float64)
    assert vtk_surface.n_points > 100
    # VTK writes float32 points; the coordinates here are below 1 in magnitude
    np.testing.assert_allclose(vtk_points.min(axis=0), ours.vertices.min(axis=0), atol=1e-6)
    np.testing.assert_allclose(vtk_points.max(axis=0), ours.vertices.max(axis=0), atol=1e-6)
    # the bounding box is well inside the grid, off-centre as the ellipsoid is
    centre = 0.5 * (vtk_points.min(axis=0) + vtk_points.max(axis=0))
    np.testing.assert_allclose(centre, [0.1, -0.05, 0.0], atol=0.02)
    assert np.all(vtk_points.min(axis=0) >= f.bounds[:, 0])
    assert np.all(vtk_points.max(axis=0) <= f.bounds[:, 1])


# --------------------------------------------------------------------------- #
# point clouds: pyvista                                                       #
# --------------------------------------------------------------------------- #

def cloud(n=40, seed=3):
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(n, 3))
    normals = rng.normal(size=(n, 3))
    colors = rng.random((n, 3))
    return points, normals, colors


def test_pyvista_round_trip():
    points, normals, colors = cloud()
    poly = points_to_pyvista(points, normals, colors=colors)
    assert isinstance(poly, pv.PolyData)
    assert poly.n_points == 40 and poly.n_verts == 40
    np.testing.assert_array_equal(poly.points, points)
    np.testing.assert_array_equal(poly.point_data["Normals"], normals)
    assert poly.GetPointData().GetNormals().GetName() == "Normals"
    p, n = points_from_pyvista(poly)
    assert p.dtype == np.float64 and n.dtype == np.float64
    np.testing.assert_array_equal(p, points)
    np.testing.assert_array_equal(n, normals)
    np.testing.assert_array_equal(colors_from_pyvista(poly), colors)


def test_pyvista_without_normals():
    points, _, _ = cloud()
    poly = points_to_pyvista(points)
    assert "Normals" not in poly.point_data
    p, n = points_from_pyvista(poly)
    assert n is None and colors_from_pyvista(poly) is None
    np.testing.assert_array_equal(p, points)


def test_points_from_pyvista_sphere_normals():
    # pyvista's sphere has outward unit point normals: points / radius
    sphere = pv.Sphere(radius=0.5, theta_resolution=16, phi_resolution=12)
    p, n = points_from_pyvista(sphere)
    np.testing.assert_array_equal(p, np.asarray(sphere.points, dtype=np.float64))
    np.testing.assert_allclose(n, p / 0.5, atol=1e-6)


def test_points_from_pyvista_uint8_colors():
    poly = pv.PolyData(np.zeros((2, 3)))
    poly.point_data["RGB"] = np.array([[255, 0, 51], [0, 255, 102]], dtype=np.uint8)
    np.testing.assert_allclose(colors_from_pyvista(poly), [[1, 0, 0.2], [0, 1, 0.4]])


def test_points_from_any_dataset():
    img = random_field().to_pyvista()
    p, n = points_from_pyvista(img)
    assert n is None
    np.testing.assert_allclose(p, np.asarray(img.points), atol=0)


def test_pyvista_no_aliasing():
    points, normals, _ = cloud()
    poly = points_to_pyvista(points, normals)
    points[:] = 0.0
    normals[:] = 0.0
    assert np.abs(poly.points).max() > 0 and np.abs(poly.point_data["Normals"]).max() > 0
    p, n = points_from_pyvista(poly)
    p[:] = 7.0
    n[:] = 7.0
    assert not np.any(poly.points == 7.0)
    assert not np.any(poly.point_data["Normals"] == 7.0)


def test_scattered_points_are_accepted():
    points, normals, _ = cloud()
    poly = points_to_pyvista(ScatteredPoints(points), normals)
    np.testing.assert_array_equal(poly.points, points)
    with pytest.raises(ValueError, match="points must have 3 coordinates"):
        points_to_pyvista(ScatteredPoints(points[:, :2]))


def test_empty_cloud():
    poly = points_to_pyvista(np.empty((0, 3)))
    assert poly.n_points == 0
    p, n = points_from_pyvista(poly)
    assert p.shape == (0, 3) and n is None


@pytest.mark.parametrize("convert", [points_to_pyvista, points_to_open3d])
def test_bad_clouds(convert):
    if convert is points_to_open3d:
        open3d_or_skip()
    points, normals, colors = cloud()
    with pytest.raises(ValueError, match=r"points must have shape \(n, 3\)"):
        convert(points[:, :2])
    with pytest.raises(ValueError, match=r"points must have shape \(n, 3\)"):
        convert(points[0])
    bad = points.copy()
    bad[5, 1] = np.nan
    with pytest.raises(ValueError, match="points contains NaN or infinite coordinates"):
        convert(bad)
    with pytest.raises(ValueError, match=r"normals must have one row per point \(40\)"):
        convert(points, normals[:-1])
    with pytest.raises(ValueError, match="normals contains NaN or infinite"):
        convert(points, np.full((40, 3), np.inf))
    with pytest.raises(ValueError, match=r"colors must be RGB values in \[0, 1\]"):
        convert(points, colors=colors * 2)
    with pytest.raises(TypeError, match="points must be an array of numbers"):
        convert("points")


def test_points_from_pyvista_wrong_type():
    with pytest.raises(TypeError, match="dataset must be a pyvista dataset"):
        points_from_pyvista(np.zeros((3, 3)))


# --------------------------------------------------------------------------- #
# point clouds: Open3D                                                        #
# --------------------------------------------------------------------------- #

def test_open3d_round_trip():
    o3d = open3d_or_skip()
    points, normals, colors = cloud()
    pcd = points_to_open3d(points, normals, colors=colors)
    assert isinstance(pcd, o3d.geometry.PointCloud)
    np.testing.assert_array_equal(np.asarray(pcd.points), points)
    np.testing.assert_array_equal(np.asarray(pcd.normals), normals)
    np.testing.assert_array_equal(np.asarray(pcd.colors), colors)
    p, n = points_from_open3d(pcd)
    np.testing.assert_array_equal(p, points)
    np.testing.assert_array_equal(n, normals)
    np.testing.assert_array_equal(colors_from_open3d(pcd), colors)


def test_open3d_made_by_open3d():
    o3d = open3d_or_skip()
    points, _, _ = cloud()
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    p, n = points_from_open3d(pcd)
    np.testing.assert_array_equal(p, points)
    assert n is None and colors_from_open3d(pcd) is None


def test_open3d_no_aliasing():
    open3d_or_skip()
    points, normals, _ = cloud()
    pcd = points_to_open3d(points, normals)
    points[:] = 0.0
    normals[:] = 0.0
    assert np.abs(np.asarray(pcd.points)).max() > 0
    assert np.abs(np.asarray(pcd.normals)).max() > 0
    p, n = points_from_open3d(pcd)
    p[:] = 7.0
    n[:] = 7.0
    assert not np.any(np.asarray(pcd.points) == 7.0)
    assert not np.any(np.asarray(pcd.normals) == 7.0)


def test_open3d_and_pyvista_agree():
    open3d_or_skip()
    points, normals, _ = cloud()
    p, n = points_from_pyvista(points_to_pyvista(*points_from_open3d(
        points_to_open3d(ScatteredPoints(points), normals))))
    np.testing.assert_array_equal(p, points)
    np.testing.assert_array_equal(n, normals)


def test_open3d_normals_agree_with_estimate_normals():
    # an independent implementation of PCA normals, on a cloud from a sphere
    o3d = open3d_or_skip()
    from volvis_ref.datasets import sample_sphere
    from volvis_ref.reconstruct import estimate_normals

    points, _ = sample_sphere(2000, rng=5)
    pcd = points_to_open3d(points)
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(16))
    p, theirs = points_from_open3d(pcd)
    ours = estimate_normals(p, k=16)
    cosine = np.abs(np.einsum("ij,ij->i", ours, theirs))
    assert np.median(cosine) > 0.9999
    assert cosine.min() > 0.99


def test_open3d_icp_recovers_a_transform_in_our_convention():
    # a cloud and its normals from volvis_ref.datasets, moved by a known
    # transform with volvis_ref.registration, handed to Open3D's ICP: its
    # (4, 4) result must be the same matrix (same [R t; 0 1], p -> R p + t)
    o3d = open3d_or_skip()
    from volvis_ref.datasets import sample_torus
    from volvis_ref.registration import apply_transform, rotation_about

    points, normals = sample_torus(3000, rng=2)
    truth = rotation_about([1.0, 2.0, 0.5], 4.0, translation=(0.03, -0.02, 0.05))
    source = points_to_open3d(points)
    target = points_to_open3d(apply_transform(truth, points), normals @ truth[:3, :3].T)
    reg = o3d.pipelines.registration
    result = reg.registration_icp(
        source, target, 0.2, np.eye(4),
        reg.TransformationEstimationPointToPlane(),
        reg.ICPConvergenceCriteria(relative_fitness=1e-12, relative_rmse=1e-12,
                                   max_iteration=100))
    np.testing.assert_allclose(result.transformation, truth, atol=1e-6)
    moved, _ = points_from_open3d(source.transform(result.transformation))
    np.testing.assert_allclose(moved, apply_transform(truth, points), atol=1e-6)


def test_points_from_open3d_wrong_type():
    open3d_or_skip()
    with pytest.raises(TypeError, match="pcd must be an open3d.geometry.PointCloud"):
        points_from_open3d(np.zeros((3, 3)))


def test_open3d_does_not_make_numba_warn():
    # in a fresh process: Open3D through interop, then a parallel kernel,
    # with every warning an error (Open3D's bundled TBB must not be tried)
    open3d_or_skip()
    code = ("import numpy as np\n"
            "from volvis_ref.interop import points_to_open3d\n"
            "from volvis_ref.mesh import Mesh\n"
            "points_to_open3d(np.zeros((1, 3)))\n"
            "d = Mesh(np.eye(3), [[0, 1, 2]]).distance(np.zeros((1, 3)))\n"
            "print(round(float(d[0]) ** 2 * 3, 12))\n")
    proc = subprocess.run([sys.executable, "-W", "error", "-c", code], capture_output=True,
                          text=True, timeout=300, cwd=os.path.dirname(os.path.dirname(
                              os.path.abspath(__file__))))
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip() == "1.0"  # distance from 0 to the plane x + y + z = 1


def test_missing_open3d_names_the_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "open3d", None)  # import open3d now fails
    points, _, _ = cloud()
    with pytest.raises(ImportError, match="pip install open3d"):
        points_to_open3d(points)
    with pytest.raises(ImportError, match="pip install open3d"):
        points_from_open3d(object())
