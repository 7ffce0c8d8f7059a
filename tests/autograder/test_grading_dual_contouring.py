"""The dual-contouring assignment: its visible cases cover the edges its lesson documents.

(The examples are graded with every assignment's in test_grading_examples.py.)
"""

import numpy as np

from autograder.assignments import get_assignment


def test_visible_cases_cover_documented_edges():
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
