"""The marching-cubes assignment: its reference, its mesh cases, and the correct example's table.

(The examples are graded with every assignment's in test_grading_examples.py.)
"""

import numpy as np
import pytest

import volvis_ref as vr
from autograder.assignments import get_assignment
from autograder.assignments.marching_cubes import (
    HIDDEN_MESH_CASES,
    VISIBLE_MESH_CASES,
    VTK_CORNERS,
    VTK_EDGES,
    _mc_case_index,
    topology,
)
from autograder.secret import case_seed
from tests.autograder.support import EXAMPLES


def test_case_index_reference_agrees_with_volvis_tables():
    # an independent count: the classes of volvis's own tables (C-order corners)
    # are those of the VTK-order indices after renumbering the corners
    from volvis_ref.contour import mc_tables as T

    rng = np.random.default_rng(7)
    volume = rng.normal(size=(5, 4, 6))
    got = _mc_case_index(volume, 0.2)
    c_order = np.array([[int(a) * 4 + int(b) * 2 + int(c)] for a, b, c in VTK_CORNERS]).ravel()
    for (i, j, k), idx in np.ndenumerate(got):
        values = [volume[i + a, j + b, k + c] - 0.2 for a, b, c in T.CORNERS]
        volvis_case = sum(1 << c for c in range(8) if values[c] >= 0)
        renumbered = sum(1 << int(c_order[v]) for v in range(8) if (idx >> v) & 1)
        assert renumbered == volvis_case
    # the bipolar cubes are those marching cubes puts triangles in
    mesh = vr.contour.marching_cubes(volume, 0.2, method="lorensen", normals=False)
    mixed = ((got != 0) & (got != 255)).sum()
    assert mixed > 0 and mesh.n_faces >= mixed


def _mesh_variants():
    """Every visible surface, and three students' variants of every hidden one."""
    for name, (make, level) in VISIBLE_MESH_CASES.items():
        yield name, make(), level
    for name, make in HIDDEN_MESH_CASES.items():
        for who in ("alice", "bob", "carol"):
            seed = case_seed(b"any key", "marching-cubes", "marching_cubes", name, who)
            case = make(np.random.default_rng(seed))
            yield f"{name} ({who})", case["volume"], case["level"]


@pytest.mark.parametrize("name, volume, level", list(_mesh_variants()),
                         ids=lambda x: x if isinstance(x, str) else "")
def test_mesh_cases_have_the_same_topology_with_every_method(name, volume, level):
    # so a student's classic (Lorensen) table can reach the reference's topology
    got = [vr.contour.marching_cubes(volume, level, method=m, normals=False)
           for m in ("lorensen", "asymptotic", "topological")]
    keys = {topology(m) for m in got}
    assert len(keys) == 1
    assert got[0].n_faces > 100
    if name.startswith("tangle"):
        assert keys == {(-8, 1, 0, True)}  # genus 5


def _example_table():
    import ast

    tree = ast.parse((EXAMPLES / "marching-cubes" / "correct.py").read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and node.targets[0].id == "MC_TRIANGLES":
            return ast.literal_eval(node.value)
    raise AssertionError("no MC_TRIANGLES in correct.py")


def test_example_table_is_the_classic_table_in_vtk_numbering():
    from volvis_ref.contour import mc_tables as T

    table = _example_table()
    assert len(table) == 256 and table[0] == table[255] == ""
    c_of_v = [int(a) * 4 + int(b) * 2 + int(c) for a, b, c in VTK_CORNERS]
    for idx, entry in enumerate(table):
        volvis = sum(1 << c_of_v[v] for v in range(8) if (idx >> v) & 1)
        tris = [[int(ch, 16) for ch in entry[i:i + 3]] for i in range(0, len(entry), 3)]
        expected = T.LORENSEN_TRIANGLES[volvis]
        assert len(tris) == len(expected)
        for t, e in zip(tris, expected):
            # the same corner pairs, in the same order (so the same orientation)
            assert [set(c_of_v[int(x)] for x in VTK_EDGES[k]) for k in t] == \
                [set(int(x) for x in T.EDGES[k]) for k in e]
        # every triangle's edges are bipolar in this case
        for t in tris:
            for k in t:
                a, b = VTK_EDGES[k]
                assert ((idx >> int(a)) & 1) != ((idx >> int(b)) & 1)


def _example_module():
    import importlib.util

    spec = importlib.util.spec_from_file_location("mc_correct_example",
                                                  EXAMPLES / "marching-cubes" / "correct.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("name", list(VISIBLE_MESH_CASES))
def test_wrong_windings_lose_the_case(name):
    # a fully reversed winding, and a table that forgets to flip the complement cases
    from autograder.assignments.marching_cubes import _marching_cubes

    module = _example_module()
    task = get_assignment("marching-cubes").task("marching_cubes")
    make, level = VISIBLE_MESH_CASES[name]
    volume = make()
    expected = _marching_cubes(volume, level)
    v, f = module.marching_cubes(volume, level)
    assert task.compare((v, f), expected, hidden=False).passed
    out = task.compare((v, f[:, ::-1].copy()), expected, hidden=False)
    assert not out.passed and "faces wound the wrong way" in out.message
    table = module.MC_TRIANGLES
    module.MC_TRIANGLES = tuple(table[255 - i] if i > 127 else table[i] for i in range(256))
    half = module.marching_cubes(volume, level)
    out = task.compare(half, expected, hidden=False)
    assert not out.passed and "faces wound the wrong way" in out.message
    assert "not consistently oriented" in out.message


def test_another_triangulation_keeps_its_orientation():
    # the classic table and the reference's topological one triangulate some cubes of a
    # tangle differently; the orientation is still the same
    from autograder.assignments.marching_cubes import _random_tangle

    case = _random_tangle(np.random.default_rng(3))
    ref = vr.contour.marching_cubes(case["volume"], 0.0, normals=False)
    classic = vr.contour.marching_cubes(case["volume"], 0.0, method="lorensen", normals=False)
    tris = [{tuple(sorted(map(tuple, np.round(m.vertices[f], 9)))) for f in m.faces}
            for m in (ref, classic)]
    assert len(tris[0] - tris[1]) > 100  # many triangles differ
    task = get_assignment("marching-cubes").task("marching_cubes")
    out = task.compare((np.array(classic.vertices), np.array(classic.faces)), ref, hidden=True)
    assert out.passed, out.message


def _visible_inputs(task_name):
    task = get_assignment("marching-cubes").task(task_name)
    return [c.build() for c in task.visible_cases()]


@pytest.mark.parametrize("task_name", ["mc_case_index", "marching_cubes"])
def test_visible_cases_have_grid_values_at_the_level_and_other_dtypes(task_name):
    inputs = _visible_inputs(task_name)
    assert any(np.any(np.asarray(i["volume"], dtype=np.float64) == i["level"]) for i in inputs)
    dtypes = {i["volume"].dtype for i in inputs}
    assert {np.dtype(np.uint8), np.dtype(np.float32), np.dtype(np.float64)} <= dtypes


def test_float32_case_index_is_compared_in_float64():
    # float32(level) == the value but the value < level: the comparison must be in float64
    case = next(c for c in get_assignment("marching-cubes").task("mc_case_index").cases
                if c.name == "float32 volume just below the level")
    inputs = case.build()
    volume, level = inputs["volume"], inputs["level"]
    assert volume.dtype == np.float32
    tie = volume == np.float32(level)
    assert tie.any() and np.all(volume[tie].astype(np.float64) < level)
    assert not np.array_equal(_mc_case_index(volume, level),
                              _mc_case_index(volume, float(np.float32(level))))
