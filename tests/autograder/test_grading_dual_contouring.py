"""Grading the dual-contouring example submissions: full marks and the documented score."""

import pytest

from autograder.grade import grade_submissions
from tests.autograder.support import EXAMPLES

BUGGY = {"qef_vertex": 8 / 19, "cell_crossings": 1.0, "surface_nets_vertex": 3 / 11,
         "dc_quads": 2 * 3 / 10}


@pytest.fixture(scope="module")
def graded():
    folder = EXAMPLES / "dual-contouring"
    return grade_submissions([folder / "correct.py", folder / "buggy.py"], "dual-contouring",
                             jobs=2, allow_weak_sandbox=True)


def test_correct_example_gets_full_marks(graded):
    correct, _ = graded
    failing = [(t.task, c.name, c.message) for t in correct.tasks for c in t.cases
               if not c.passed]
    assert failing == []
    assert correct.score == pytest.approx(5.0) and correct.max_score == pytest.approx(5.0)


def test_buggy_example_gets_exactly_the_documented_score(graded):
    _, buggy = graded
    assert {t.task: t.score for t in buggy.tasks} == pytest.approx(BUGGY)
    text = (EXAMPLES / "dual-contouring" / "buggy.py").read_text()
    assert f"{buggy.score:.4f}".rstrip("0") in text


def test_visible_cases_cover_documented_edges():
    import numpy as np

    from autograder.assignments import get_assignment

    a = get_assignment("dual-contouring")
    vis = {t.name: [c.build() for c in t.visible_cases()] for t in a.tasks}
    normals = [np.asarray(i["normals"]) for i in vis["qef_vertex"]]
    assert any(np.any(np.all(n == 0, axis=1)) and not np.all(n == 0) for n in normals)
    assert any(np.all(n == 0) for n in normals)
    assert any(n.dtype.kind == "i" for n in normals)
    assert any(n.dtype == np.float32 for n in normals)
    # one plane: all normals parallel, all points on it
    assert any(np.linalg.matrix_rank(n, tol=1e-9) == 1 for n in normals)
    for name in ("cell_crossings", "surface_nets_vertex"):
        values = [(np.asarray(i["corner_values"]), i["level"]) for i in vis[name]]
        assert any(np.any(v == level) for v, level in values), name
        assert {v.dtype for v, _ in values} >= {np.dtype(np.uint8), np.dtype(np.float32)}, name
    assert any(i["signs"].all() for i in vis["dc_quads"])
