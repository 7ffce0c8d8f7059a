"""One geometry model: a Field and its explicit geometry give identical results everywhere.

Every public function that takes samples on a grid reads where they sit through
``volvis_ref._geometry.resolve``. These tests hold each of them to the same three
promises: a Field is the same as its values with its spacing and origin (and as a
UniformGrid), an explicit geometry that contradicts the Field is a ValueError naming
both, and the one cell rule is shared by the grids and the interpolators.
"""

import tracemalloc

import numpy as np
import pytest

import volvis_ref as vr
from volvis_ref import _geometry
from volvis_ref.contour import (
    dual_contouring,
    marching_cubes,
    marching_squares,
    octree_dual_contouring,
    surface_nets,
)
from volvis_ref.field import Field
from volvis_ref.grids import RectilinearGrid, StructuredGrid, UniformGrid
from volvis_ref.interpolate import bilinear, cubic, gradient, linear, nearest, trilinear
from volvis_ref.mesh import Mesh, Polylines
from volvis_ref.render import (
    Camera,
    TransferFunction1D,
    mpr,
    raycast,
    shear_warp,
    slice_volume,
    splat,
    texture_slices,
)
from volvis_ref.render.object_order import render_slices
from volvis_ref.render.transfer import joint_histogram

SP3 = (0.5, 0.25, 2.0)
OR3 = (-1.0, 3.0, 0.5)
SP2 = (0.5, 2.0)
OR2 = (1.0, -3.0)


def _blob3(shape=(12, 14, 10)):
    rng = np.random.default_rng(0)
    i, j, k = np.meshgrid(*[np.linspace(-1, 1, n) for n in shape], indexing="ij")
    return (1.0 - np.sqrt(i**2 + 1.3 * j**2 + 0.8 * k**2) + 0.02 * rng.standard_normal(shape))


def _blob2(shape=(20, 16)):
    i, j = np.meshgrid(*[np.linspace(-1, 1, n) for n in shape], indexing="ij")
    return 0.7 - np.sqrt(i**2 + 1.5 * j**2)


def _points(sp, org, shape, n=200, seed=1):
    rng = np.random.default_rng(seed)
    lo = np.asarray(org)
    hi = lo + (np.asarray(shape) - 1) * np.asarray(sp)
    return rng.uniform(lo - 0.1 * (hi - lo), hi + 0.1 * (hi - lo), size=(n, len(shape)))


def _camera(vol, sp, org, size=(24, 20)):
    lo = np.asarray(org)
    hi = lo + (np.asarray(vol.shape) - 1) * np.asarray(sp)
    c = 0.5 * (lo + hi)
    return Camera(c + np.array([0.3, -0.4, 3.0]) * np.linalg.norm(hi - lo), c, (1.0, 0.0, 0.0),
                  image_size=size)


def _same(a, b):
    """Equal results of any of the library's return types."""
    if isinstance(a, (tuple, list)):
        assert type(a) is type(b) and len(a) == len(b)
        for x, y in zip(a, b):
            _same(x, y)
        return
    if isinstance(a, Mesh):
        np.testing.assert_array_equal(a.vertices, b.vertices)
        np.testing.assert_array_equal(a.faces, b.faces)
        return
    if isinstance(a, Polylines):
        assert len(a) == len(b)
        for x, y in zip(a, b):
            np.testing.assert_array_equal(x, y)
        return
    if hasattr(a, "image") and hasattr(a, "corner"):          # a Slice
        np.testing.assert_array_equal(a.image, b.image)
        np.testing.assert_array_equal(a.corner, b.corner)
        np.testing.assert_array_equal(a.row_step, b.row_step)
        np.testing.assert_array_equal(a.col_step, b.col_step)
        return
    np.testing.assert_array_equal(np.asarray(a), np.asarray(b))


V3 = _blob3()
V2 = _blob2()
P3 = _points(SP3, OR3, V3.shape)
P2 = _points(SP2, OR2, V2.shape)
P1 = _points(SP2[:1], OR2[:1], (V2.shape[0],))
TF = TransferFunction1D([-1.0, 0.0, 1.0], [[0, 0, 0], [1, 0.5, 0], [1, 1, 1]], [0.0, 0.1, 0.6])
CAM = _camera(V3, SP3, OR3)
PARALLEL = Camera(CAM.position, CAM.position + CAM.direction, CAM.up, projection="parallel",
                  parallel_scale=4.0, image_size=(24, 20))

# name -> (call(data, **geometry), values, spacing, origin)
CALLS = {
    "nearest": (lambda d, **g: nearest(d, P3, **g), V3, SP3, OR3),
    "linear": (lambda d, **g: linear(d, P1, **g), V2[:, 3], SP2[:1], OR2[:1]),
    "bilinear": (lambda d, **g: bilinear(d, P2, **g), V2, SP2, OR2),
    "trilinear": (lambda d, **g: trilinear(d, P3, **g), V3, SP3, OR3),
    "cubic": (lambda d, **g: cubic(d, P3, **g), V3, SP3, OR3),
    "gradient": (lambda d, **g: gradient(d, **g), V3, SP3, OR3),
    "gradient at points": (lambda d, **g: gradient(d, points=P3, **g), V3, SP3, OR3),
    "marching_squares": (lambda d, **g: marching_squares(d, 0.1, **g), V2, SP2, OR2),
    "marching_cubes": (lambda d, **g: marching_cubes(d, 0.2, **g), V3, SP3, OR3),
    "marching_cubes lorensen": (lambda d, **g: marching_cubes(d, 0.2, method="lorensen", **g),
                                V3, SP3, OR3),
    "dual_contouring": (lambda d, **g: dual_contouring(d, 0.2, **g), V3, SP3, OR3),
    "dual_contouring 2D": (lambda d, **g: dual_contouring(d, 0.1, **g), V2, SP2, OR2),
    "surface_nets": (lambda d, **g: surface_nets(d, 0.2, **g), V3, SP3, OR3),
    "octree_dual_contouring": (lambda d, **g: octree_dual_contouring(d, 0.2, **g), V3, SP3, OR3),
    "raycast": (lambda d, **g: raycast(d, CAM, transfer_function=TF, **g), V3, SP3, OR3),
    "raycast mip": (lambda d, **g: raycast(d, CAM, mode="mip", **g), V3, SP3, OR3),
    "raycast first_hit": (lambda d, **g: raycast(d, CAM, mode="first_hit", level=0.2, **g),
                          V3, SP3, OR3),
    "slice_volume axis": (lambda d, **g: slice_volume(d, axis=1, point=(0, 4.2, 0), **g),
                          V3, SP3, OR3),
    "slice_volume oblique": (lambda d, **g: slice_volume(d, normal=(1, 1, 0), **g), V3, SP3,
                             OR3),
    "mpr": (lambda d, **g: mpr(d, **g), V3, SP3, OR3),
    "render_slices": (lambda d, **g: render_slices(d, CAM, transfer_function=TF, **g), V3,
                      SP3, OR3),
    "texture_slices": (lambda d, **g: texture_slices(d, CAM, transfer_function=TF, **g), V3,
                       SP3, OR3),
    "splat": (lambda d, **g: splat(d, CAM, transfer_function=TF, **g), V3, SP3, OR3),
    "shear_warp": (lambda d, **g: shear_warp(d, PARALLEL, transfer_function=TF, **g), V3, SP3,
                   OR3),
}


@pytest.mark.parametrize("name", sorted(CALLS))
def test_field_equals_its_explicit_geometry(name):
    call, values, sp, org = CALLS[name]
    field = Field(values, spacing=sp, origin=org)
    explicit = call(values, spacing=sp, origin=org)
    _same(call(field), explicit)
    # the same geometry given twice is no conflict
    _same(call(field, spacing=sp, origin=org), explicit)
    # nor is a grid object
    _same(call(values, grid=UniformGrid(values.shape, spacing=sp, origin=org)), explicit)


@pytest.mark.parametrize("name", sorted(CALLS))
def test_field_geometry_is_not_ignored(name):
    call, values, sp, org = CALLS[name]
    moved = call(Field(values, spacing=sp, origin=org))
    unit = call(values)
    with pytest.raises(AssertionError):
        _same(moved, unit)


@pytest.mark.parametrize("name", sorted(CALLS))
@pytest.mark.parametrize("what", ["spacing", "origin"])
def test_conflicting_geometry_names_both(name, what):
    call, values, sp, org = CALLS[name]
    field = Field(values, spacing=sp, origin=org)
    wrong = {"spacing": 2.5 * np.asarray(sp), "origin": np.asarray(org) + 7.0}[what]
    with pytest.raises(ValueError, match=f"{what}=.*conflicts with the {what}") as info:
        call(field, **{what: wrong})
    text = str(info.value)
    own = {"spacing": sp, "origin": org}[what]
    assert f"{wrong[0]:g}" in text and f"{own[0]:g}" in text


@pytest.mark.parametrize("name", sorted(CALLS))
def test_grid_and_explicit_geometry_together_are_refused(name):
    call, values, sp, org = CALLS[name]
    with pytest.raises(ValueError, match="not both"):
        call(values, spacing=sp, grid=UniformGrid(values.shape, spacing=sp, origin=org))
    with pytest.raises(ValueError, match="grid has shape"):
        call(values, grid=UniformGrid(tuple(n + 1 for n in values.shape)))


def test_field_with_a_grid_of_another_geometry_is_refused():
    field = Field(V3, spacing=SP3, origin=OR3)
    with pytest.raises(ValueError, match="does not describe the grid of the Field"):
        trilinear(field, P3, grid=UniformGrid(V3.shape))
    same = trilinear(field, P3, grid=field.grid)
    np.testing.assert_array_equal(same, trilinear(V3, P3, spacing=SP3, origin=OR3))


def test_agreement_is_to_the_grid_tolerance():
    sp = np.array([0.1, 0.2, 0.3])
    field = Field(V3, spacing=sp, origin=OR3)
    near = sp * (1 + 0.1 * _geometry.TOLERANCE)
    np.testing.assert_array_equal(trilinear(field, P3, spacing=near),
                                  trilinear(V3, P3, spacing=sp, origin=OR3))
    with pytest.raises(ValueError, match="conflicts"):
        trilinear(field, P3, spacing=sp * (1 + 10 * _geometry.TOLERANCE))


def test_joint_histogram_uses_the_field_spacing():
    field = Field(V3, spacing=SP3)
    _same(joint_histogram(field), joint_histogram(V3, spacing=SP3))
    with pytest.raises(ValueError, match="spacing=.*conflicts"):
        joint_histogram(field, spacing=1.0)


def test_the_issue_examples_are_in_physical_space():
    sphere = vr.datasets.sphere()
    mesh = marching_cubes(sphere, 0)
    lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
    np.testing.assert_allclose(lo, -0.8, atol=0.02)
    np.testing.assert_allclose(hi, 0.8, atol=0.02)
    # at the centre, trilinear interpolation of the sampled distance is close to the truth
    truth = sphere.function(np.zeros((1, 3)))[0]
    assert abs(trilinear(sphere, [[0.0, 0.0, 0.0]])[0] - truth) < 2 * sphere.spacing.max()


def test_field_of_the_wrong_dimension_names_the_parameter():
    with pytest.raises(ValueError, match="volume must have 3 dimensions, got a 2D Field"):
        marching_cubes(Field(V2), 0.1)
    with pytest.raises(ValueError, match="image must have 2 dimensions, got a 3D Field"):
        marching_squares(Field(V3), 0.1)


def test_inputs_are_not_modified():
    values = V3.copy()
    values.flags.writeable = False           # a write anywhere would raise
    field = Field(values, spacing=SP3, origin=OR3)
    for _name, (call, v, _sp, _org) in CALLS.items():
        if v is V3:
            call(field)
            call(values, spacing=SP3, origin=OR3)
    np.testing.assert_array_equal(values, V3)


# ------------------------------------------------------------------ one cell rule

def _on_lines(axes):
    """Points on interior grid lines, on the first and last lines, and at cell centres."""
    pts = []
    for a in axes:
        inner = list(a[1:-1]) + [a[0], a[-1]] + list(0.5 * (a[:-1] + a[1:]))
        pts.append(inner)
    n = max(len(p) for p in pts)
    return np.stack([np.resize(np.asarray(p), n) for p in pts], axis=1)


def test_grids_share_one_cell_rule():
    axes = [np.array([0.0, 0.5, 2.0, 2.25, 4.0]), np.array([-1.0, 0.0, 3.0, 3.5])]
    q = _on_lines(axes)
    rect = RectilinearGrid(axes).locate(q)
    structured = StructuredGrid(RectilinearGrid(axes).points.reshape(5, 4, 2)).locate(q)
    np.testing.assert_array_equal(rect[0], structured[0])
    # half-open cells: the cell c with axes[c] <= x, the highest one, clamped to n - 2
    per_axis = [np.clip(np.searchsorted(a, q[:, d], side="right") - 1, 0, len(a) - 2)
                for d, a in enumerate(axes)]
    np.testing.assert_array_equal(rect[0], np.ravel_multi_index(per_axis, (4, 3)))
    uniform = UniformGrid((6, 5), spacing=(0.5, 2.0), origin=(1.0, -1.0))
    uq = _on_lines(uniform.axes)
    np.testing.assert_array_equal(uniform.locate(uq)[0],
                                  RectilinearGrid(uniform.axes).locate(uq)[0])
    np.testing.assert_array_equal(
        uniform.locate(uq)[0],
        np.ravel_multi_index([np.minimum(np.floor((uq[:, d] - o) / h + 1e-12).astype(int), n - 2)
                              for d, (o, h, n) in enumerate(zip((1.0, -1.0), (0.5, 2.0),
                                                                (6, 5)))], (5, 4)))


@pytest.mark.parametrize("interp", [linear, trilinear, bilinear])
def test_interpolators_use_the_grid_cell_rule(interp):
    """A NaN sample shows which cell a point on an interior grid line is read from."""
    d = {linear: 1, bilinear: 2, trilinear: 3}[interp]
    n = 6
    line = 2.0                                   # the interior grid line x_0 = 2
    for uniform in (True, False):
        for nan_at, reads in ((1, False), (3, True)):
            values = np.ones((n,) * d)
            values[(nan_at,) + (slice(None),) * (d - 1)] = np.nan
            point = np.full((1, d), 2.5)
            point[0, 0] = line
            grid = (UniformGrid((n,) * d) if uniform
                    else RectilinearGrid([np.arange(n, dtype=float)] * d))
            cell, _ = grid.locate(point)
            lower_corner = np.unravel_index(cell[0], (n - 1,) * d)[0]
            assert lower_corner == 2                 # the cell above the line
            got = interp(values, point if d > 1 else point[:, 0], grid=grid)[0]
            # the cell above reads samples 2 and 3 along axis 0, never sample 1
            assert np.isnan(got) == reads


# ------------------------------------------------------------------ memory layout

def _fortran(shape=(40, 36, 30)):
    c = _blob3(shape).astype(np.float32)
    return c, np.asfortranarray(c)


def _peak(fn):
    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_trilinear_reads_a_fortran_volume_in_place():
    c, f = _fortran()
    pts = _points(SP3, OR3, c.shape, n=5000)
    want = trilinear(c, pts, spacing=SP3, origin=OR3)
    got = trilinear(f, pts, spacing=SP3, origin=OR3)
    np.testing.assert_array_equal(got, want)
    # no copy of the volume: the Fortran call needs no more memory than the C one
    assert (_peak(lambda: trilinear(f, pts, spacing=SP3, origin=OR3))
            < _peak(lambda: trilinear(c, pts, spacing=SP3, origin=OR3)) + 0.5 * f.nbytes)
    # rectilinear geometry takes the general kernel (a copy), same values
    grid = RectilinearGrid([np.cumsum(np.full(n, h)) for n, h in zip(c.shape, SP3)])
    np.testing.assert_allclose(trilinear(f, pts, grid=grid), trilinear(c, pts, grid=grid),
                               rtol=0, atol=1e-12)


@pytest.mark.parametrize("method", ["topological", "asymptotic", "lorensen"])
def test_marching_cubes_contours_a_fortran_volume_in_place(method):
    c, f = _fortran()
    a = marching_cubes(c, 0.2, spacing=SP3, origin=OR3, method=method)
    b = marching_cubes(f, 0.2, spacing=SP3, origin=OR3, method=method)
    # the same surface, contoured on the transpose: the same crossing points on the grid
    # edges, the same topology; a cell whose polygon can be split along two diagonals
    # may be split along the other one, so area and volume agree to a fraction of a percent
    edge_a = np.unique(np.round(a.vertices, 9), axis=0)
    edge_b = np.unique(np.round(b.vertices, 9), axis=0)
    common = (np.intersect1d(edge_a.view([("", float)] * 3), edge_b.view([("", float)] * 3))
              .shape[0])
    assert common >= 0.99 * max(len(edge_a), len(edge_b))
    assert b.area() == pytest.approx(a.area(), rel=5e-3)
    assert abs(b.n_faces - a.n_faces) <= 0.01 * a.n_faces
    if method != "lorensen":                 # lorensen may leave holes, on purpose
        assert b.is_watertight() and b.euler_characteristic() == a.euler_characteristic()
        assert b.volume() == pytest.approx(a.volume(), rel=5e-3) and b.volume() > 0
    # normals point outwards (towards lower values) in the caller's axis order too
    centre = b.vertices.mean(axis=0)
    assert np.mean(np.sum((b.vertices - centre) * b.normals, axis=1) > 0) > 0.95
    # no copy of the volume: the Fortran call needs no more memory than the C one
    big_c, big_f = _fortran((96, 90, 80))
    assert (_peak(lambda: marching_cubes(big_f, 0.9, method=method))
            < _peak(lambda: marching_cubes(big_c, 0.9, method=method)) + 0.5 * big_f.nbytes)


def test_marching_cubes_fortran_mask_and_errors():
    c, f = _fortran((10, 9, 8))
    mask = np.zeros(c.shape, dtype=bool)
    mask[:, :5] = True
    a = marching_cubes(c, 0.2, mask=mask)
    b = marching_cubes(f, 0.2, mask=np.asfortranarray(mask))
    assert a.n_faces == b.n_faces and b.area() == pytest.approx(a.area(), rel=5e-3)
    bad = f.copy(order="F")
    bad[3, 2, 1] = np.inf
    with pytest.raises(ValueError, match=r"infinite values \(first at index \(3, 2, 1\)\)"):
        marching_cubes(bad, 0.2)


@pytest.mark.parametrize("mode", ["composite", "mip", "first_hit"])
def test_raycast_renders_a_fortran_volume_in_place(mode):
    c, f = _fortran()
    cam = _camera(c, SP3, OR3, size=(40, 32))
    kw = dict(mode=mode, spacing=SP3, origin=OR3, shading={"light_direction": (1.0, 2.0, 3.0)}
              if mode == "composite" else None)
    if mode == "first_hit":
        kw["level"] = 0.2
    if mode == "composite":
        kw["transfer_function"] = TF
    want = raycast(c, cam, **kw)
    got = raycast(f, cam, **kw)
    assert want[..., 3].max() > 0.1
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    assert (_peak(lambda: raycast(f, cam, **kw))
            < _peak(lambda: raycast(c, cam, **kw)) + 0.5 * f.nbytes)


@pytest.mark.parametrize("ext", [".npy", ".nrrd", ".vti", ".nii.gz"])
def test_save_volume_field_equals_explicit_geometry(tmp_path, ext):
    values = (V3 * 100).astype(np.int16)
    field = Field(values, spacing=SP3, origin=OR3)
    a = vr.io.save_volume(tmp_path / f"field{ext}", field)
    b = vr.io.save_volume(tmp_path / f"explicit{ext}", values, spacing=SP3, origin=OR3)
    fa, fb = vr.io.load_volume(a), vr.io.load_volume(b)
    np.testing.assert_array_equal(fa.values, fb.values)
    np.testing.assert_allclose(fa.spacing, SP3, rtol=1e-6)
    np.testing.assert_allclose(fa.origin, fb.origin, rtol=0, atol=1e-6)
    np.testing.assert_allclose(fa.origin, OR3, rtol=0, atol=1e-6)
    with pytest.raises(ValueError, match="spacing=.*conflicts with the spacing"):
        vr.io.save_volume(tmp_path / f"bad{ext}", field, spacing=1.0)
    assert not (tmp_path / f"bad{ext}").exists()
