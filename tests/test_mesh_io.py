"""Mesh.save / Mesh.load (volvis_ref._mesh_io): PLY, OBJ, STL, VTP."""

import os

import numpy as np
import pytest

from volvis_ref._mesh_io import SUPPORTED_MESH_EXTENSIONS, load_mesh, save_mesh
from volvis_ref.mesh import Mesh

pv = pytest.importorskip("pyvista")

EXTENSIONS = [".ply", ".obj", ".stl", ".vtp"]


def f32(a):
    """What a float32 file stores of float64 values."""
    return np.asarray(a).astype(np.float32).astype(np.float64)


def sphere(seed=0):
    """A closed icosphere with float64 vertices (off the float32 grid) and normals."""
    base = Mesh.from_pyvista(pv.Icosphere(radius=1.0, nsub=2))
    rng = np.random.default_rng(seed)
    vertices = base.vertices + rng.normal(0.0, 1e-3, base.vertices.shape)
    return Mesh(vertices, base.faces, normals=rng.normal(size=vertices.shape))


def cube_quads():
    """pyvista's unit cube with 8 shared corners and 6 quads."""
    return pv.Cube().clean()


# --------------------------------------------------------------------------- #
# round trips                                                                 #
# --------------------------------------------------------------------------- #

@pytest.mark.parametrize("binary", [True, False])
@pytest.mark.parametrize("ext", EXTENSIONS)
def test_round_trip(tmp_path, ext, binary):
    mesh = sphere()
    path = mesh.save(tmp_path / f"sphere{ext}", binary=binary)
    assert path == tmp_path / f"sphere{ext}"
    got = Mesh.load(path)
    assert got.vertices.dtype == np.float64 and got.faces.dtype == np.int64
    assert got.n_vertices == mesh.n_vertices and got.n_faces == mesh.n_faces
    if ext == ".stl":
        # a triangle soup: same triangles (corner coordinates) in the same order
        np.testing.assert_array_equal(got.vertices[got.faces], f32(mesh.vertices)[mesh.faces])
        assert got.normals is None
        return
    np.testing.assert_array_equal(got.faces, mesh.faces)
    if ext == ".ply":
        np.testing.assert_array_equal(got.vertices, f32(mesh.vertices))
    else:
        np.testing.assert_array_equal(got.vertices, mesh.vertices)
    assert got.normals.dtype == np.float64
    if ext == ".vtp":
        np.testing.assert_array_equal(got.normals, mesh.normals)
    else:  # PLY stores float32; VTK's OBJ reader keeps float32
        np.testing.assert_array_equal(got.normals, f32(mesh.normals))


@pytest.mark.parametrize("ext", EXTENSIONS)
def test_closed_sphere_stays_closed(tmp_path, ext):
    mesh = sphere()
    assert mesh.is_watertight() and mesh.euler_characteristic() == 2
    got = Mesh.load(mesh.save(tmp_path / f"s{ext}"))
    assert got.is_watertight()
    assert got.is_oriented()
    assert got.euler_characteristic() == 2
    assert got.n_components() == 1
    assert got.boundary_loops() == []
    assert got.volume() == pytest.approx(mesh.volume(), rel=1e-6)


@pytest.mark.parametrize("ext", EXTENSIONS)
def test_without_normals(tmp_path, ext):
    base = sphere()
    mesh = Mesh(base.vertices, base.faces)
    got = Mesh.load(mesh.save(tmp_path / f"plain{ext}"))
    assert got.normals is None
    assert got.n_faces == mesh.n_faces


def test_stl_merging_matches_pyvista_read(tmp_path):
    # pyvista.read also merges STL corners; the welded vertex sets agree
    mesh = sphere()
    path = mesh.save(tmp_path / "s.stl")
    got = Mesh.load(path)
    theirs = pv.read(path)
    assert theirs.n_points == got.n_vertices
    order = np.lexsort(got.vertices.T[::-1])
    their = np.asarray(theirs.points, dtype=np.float64)
    np.testing.assert_array_equal(got.vertices[order], their[np.lexsort(their.T[::-1])])


def test_stl_keeps_degenerate_facets(tmp_path):
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1 + 1e-9, 0, 0]], dtype=float)
    mesh = Mesh(v, [[0, 1, 2], [1, 3, 2]])
    # float32 merges vertices 1 and 3: the second facet becomes degenerate
    got = Mesh.load(mesh.save(tmp_path / "d.stl"))
    assert got.n_vertices == 3
    np.testing.assert_array_equal(got.faces, [[0, 1, 2], [1, 1, 2]])
    assert got.has_degenerate_faces()


def test_ascii_and_binary_files_differ(tmp_path):
    mesh = sphere()
    mesh.save(tmp_path / "a.ply", binary=False)
    mesh.save(tmp_path / "b.ply", binary=True)
    assert (tmp_path / "a.ply").read_bytes().startswith(b"ply\nformat ascii 1.0")
    assert b"format binary_little_endian 1.0" in (tmp_path / "b.ply").read_bytes()[:200]
    mesh.save(tmp_path / "a.stl", binary=False)
    assert (tmp_path / "a.stl").read_bytes().startswith(b"solid")
    mesh.save(tmp_path / "b.stl", binary=True)
    size = (tmp_path / "b.stl").stat().st_size
    assert size == 84 + 50 * mesh.n_faces  # the binary STL layout
    mesh.save(tmp_path / "a.vtp", binary=False)
    assert b'format="ascii"' in (tmp_path / "a.vtp").read_bytes()
    mesh.save(tmp_path / "b.vtp", binary=True)
    assert b'format="appended"' in (tmp_path / "b.vtp").read_bytes()
    mesh.save(tmp_path / "a.obj", binary=True)  # OBJ is always text
    assert (tmp_path / "a.obj").read_text().count("\nf ") == mesh.n_faces


def test_upper_case_extension_and_overwrite(tmp_path):
    mesh = sphere()
    path = tmp_path / "S.PLY"
    Mesh(mesh.vertices[:3], [[0, 1, 2]]).save(path)
    mesh.save(path)
    assert Mesh.load(path).n_faces == mesh.n_faces
    assert sorted(os.listdir(tmp_path)) == ["S.PLY"]  # no temporary file left


def test_save_does_not_modify_the_mesh(tmp_path):
    mesh = sphere()
    before = (mesh.vertices.copy(), mesh.faces.copy(), mesh.normals.copy())
    for ext in EXTENSIONS:
        save_mesh(tmp_path / f"m{ext}", mesh)
    np.testing.assert_array_equal(mesh.vertices, before[0])
    np.testing.assert_array_equal(mesh.faces, before[1])
    np.testing.assert_array_equal(mesh.normals, before[2])


def test_empty_mesh(tmp_path):
    empty = Mesh(np.empty((0, 3)), np.empty((0, 3), dtype=np.int64))
    got = load_mesh(save_mesh(tmp_path / "e.vtp", empty))
    assert got.n_vertices == 0 and got.n_faces == 0
    for ext in (".ply", ".obj", ".stl"):
        with pytest.raises(ValueError, match="mesh has no (vertices|faces)"):
            save_mesh(tmp_path / f"e{ext}", empty)
    points_only = Mesh(np.eye(3), np.empty((0, 3), dtype=np.int64))
    with pytest.raises(ValueError, match="mesh has no faces.*STL"):
        save_mesh(tmp_path / "p.stl", points_only)
    got = load_mesh(save_mesh(tmp_path / "p.ply", points_only))
    np.testing.assert_array_equal(got.vertices, np.eye(3))
    assert sorted(os.listdir(tmp_path)) == ["e.vtp", "p.ply"]


# --------------------------------------------------------------------------- #
# files written by pyvista/VTK or by hand                                     #
# --------------------------------------------------------------------------- #

@pytest.mark.parametrize("ext", EXTENSIONS)
def test_file_written_by_pyvista(tmp_path, ext):
    theirs = pv.Sphere(theta_resolution=20, phi_resolution=14)
    theirs.save(tmp_path / f"pv{ext}")
    got = Mesh.load(tmp_path / f"pv{ext}")
    expected = Mesh.from_pyvista(theirs)  # pyvista's points are float32 already
    assert got.n_faces == expected.n_faces
    assert got.is_watertight() and got.euler_characteristic() == 2
    if ext == ".stl":
        np.testing.assert_array_equal(got.vertices[got.faces],
                                      expected.vertices[expected.faces])
        return
    np.testing.assert_array_equal(got.vertices, expected.vertices)
    np.testing.assert_array_equal(got.faces, expected.faces)
    np.testing.assert_allclose(got.normals, np.asarray(theirs.point_data["Normals"]))


@pytest.mark.parametrize("ext", [".ply", ".obj", ".vtp"])
def test_quads_written_by_pyvista_are_triangulated(tmp_path, ext):
    cube_quads().save(tmp_path / f"cube{ext}")
    got = Mesh.load(tmp_path / f"cube{ext}")
    assert got.n_vertices == 8 and got.n_faces == 12
    assert got.is_watertight() and got.euler_characteristic() == 2
    assert got.area() == pytest.approx(6.0, rel=1e-12)
    assert abs(got.volume()) == pytest.approx(1.0, rel=1e-12)


def test_hand_written_obj(tmp_path):
    path = tmp_path / "hand.obj"
    path.write_text("# a unit square as one quad, and a triangle\n"
                    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 0.1\n"
                    "f 1 2 3 4\nf 1 2 5\n")
    got = Mesh.load(path)
    np.testing.assert_array_equal(got.vertices, [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                                                 [0, 0, 0.1]])
    assert got.n_faces == 3
    assert got.area() == pytest.approx(1.05, rel=1e-12)
    assert got.normals is None


def test_hand_written_ascii_stl_is_welded(tmp_path):
    facet = ("facet normal 0 0 1\n outer loop\n" + "  vertex {} {} {}\n" * 3
             + " endloop\nendfacet\n")
    text = ("solid two\n" + facet.format(0, 0, 0, 1, 0, 0, 1, 1, 0)
            + facet.format(0, 0, 0, 1, 1, 0, 0, 1, 0) + "endsolid two\n")
    (tmp_path / "two.stl").write_text(text)
    got = Mesh.load(tmp_path / "two.stl")
    np.testing.assert_array_equal(got.vertices, [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    np.testing.assert_array_equal(got.faces, [[0, 1, 2], [0, 2, 3]])
    assert len(got.boundary_loops()) == 1 and got.euler_characteristic() == 1


def test_hand_written_ply_with_doubles_and_normals(tmp_path):
    header = ("ply\nformat ascii 1.0\nelement vertex 4\n"
              "property double x\nproperty double y\nproperty double z\n"
              "property float nx\nproperty float ny\nproperty float nz\n"
              "element face 2\nproperty list uchar int vertex_indices\nend_header\n")
    body = ("0 0 0 0 0 1\n1 0 0 0 0 1\n1 1 0 0 0 1\n0.1 1 0 0 0 1\n"
            "3 0 1 2\n3 0 2 3\n")
    (tmp_path / "hand.ply").write_text(header + body)
    got = Mesh.load(tmp_path / "hand.ply")
    np.testing.assert_allclose(got.vertices[3], [0.1, 1, 0], rtol=1e-7)
    np.testing.assert_array_equal(got.faces, [[0, 1, 2], [0, 2, 3]])
    np.testing.assert_array_equal(got.normals, np.tile([0.0, 0.0, 1.0], (4, 1)))


# --------------------------------------------------------------------------- #
# errors                                                                      #
# --------------------------------------------------------------------------- #

@pytest.mark.parametrize("name", ["mesh.off", "mesh", "mesh.vtk", "mesh.ply.gz"])
def test_unknown_extension(tmp_path, name):
    listed = r"\.ply, \.obj, \.stl, \.vtp"
    with pytest.raises(ValueError, match=f"unknown mesh extension.*{listed}"):
        sphere().save(tmp_path / name)
    assert os.listdir(tmp_path) == []
    (tmp_path / name).write_text("x")
    with pytest.raises(ValueError, match=f"unknown mesh extension.*{listed}"):
        Mesh.load(tmp_path / name)
    assert SUPPORTED_MESH_EXTENSIONS == (".ply", ".obj", ".stl", ".vtp")


@pytest.mark.parametrize("ext", EXTENSIONS)
def test_missing_file(tmp_path, ext):
    path = tmp_path / f"nothing{ext}"
    with pytest.raises(FileNotFoundError, match=f"nothing\\{ext}"):
        Mesh.load(path)


def test_missing_folder(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        sphere().save(tmp_path / "no" / "such.ply")


@pytest.mark.parametrize("ext", [".ply", ".stl", ".vtp"])
def test_corrupt_file(tmp_path, ext):
    path = tmp_path / f"bad{ext}"
    path.write_bytes(b"garbage\x00\x01")
    with pytest.raises(ValueError, match=f"bad\\{ext}: cannot read as"):
        Mesh.load(path)


def test_bad_arguments(tmp_path):
    mesh = sphere()
    with pytest.raises(TypeError, match="path must be a str or os.PathLike"):
        mesh.save(3)
    with pytest.raises(TypeError, match="path must be a str or os.PathLike"):
        Mesh.load(None)
    with pytest.raises(TypeError, match="mesh must be a volvis_ref.mesh.Mesh"):
        save_mesh(tmp_path / "m.ply", (mesh.vertices, mesh.faces))
    with pytest.raises(TypeError, match="binary must be a bool"):
        mesh.save(tmp_path / "m.ply", binary="yes")
    assert os.listdir(tmp_path) == []


def test_non_finite_vertices_in_file(tmp_path):
    (tmp_path / "nan.obj").write_text("v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n")
    with pytest.raises(ValueError, match="nan.obj: not a valid triangle mesh"):
        Mesh.load(tmp_path / "nan.obj")
