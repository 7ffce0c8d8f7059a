"""explain: inputs, differences and pictures of failing cases, per comparator kind (no sandbox)."""

import base64

import numpy as np

from autograder import explain, report
from autograder.assignments import get_task
from autograder.grade import CaseResult, expected_values


def _case(name, student, expected, *, visibility="visible", error=None, tolerance=None,
          message="differs"):
    return CaseResult(name=name, visibility=visibility, passed=False, status="failed",
                      message=message, points=1.0, score=0.0, error=error,
                      tolerance=tolerance, student=student, expected=expected)


def _is_png(data):
    return isinstance(data, bytes) and data.startswith(b"\x89PNG\r\n\x1a\n") and len(data) > 1000


# --------------------------------------------------------------------------- words


def test_case_index_decoded_as_corner_signs():
    assert explain.decode_case_index(5) == "5 = corners 0 (i, j), 2 (i+1, j+1) >= level"
    assert explain.decode_case_index(0) == "0 = no corner >= level"
    assert explain.decode_case_index(15) == "15 = every corner >= level"
    assert explain.decode_case_index(2, "mc_case_index") == "2 = corner 1 (1,0,0) >= level"
    _, task = get_task("ms_case_index")
    expected = np.array([[10, 5], [5, 10]])
    student = np.array([[10, 5], [4, 10]])
    text = explain.first_difference(student, expected, task=task)
    assert "expected 5 = corners 0 (i, j), 2 (i+1, j+1) >= level" in text
    assert "got 4 = corner 2 (i+1, j+1) >= level" in text
    assert "[1, 0]" in text and "1 of 4 elements differ" in text


def test_booleans_are_true_and_false():
    _, task = get_task("asymptotic_decider")
    text = explain.first_difference(np.array([True, True, False]), np.array([True, False, False]),
                                    task=task)
    assert text == "first at [1]: expected False, got True (1 of 3 elements differ)"
    assert "True" in explain.summarise(np.array([True, False]))
    # 0/1 integers for a boolean result are shown as booleans too
    text = explain.first_difference(np.array([1, 1]), np.array([True, False]), task=task)
    assert "expected False, got True" in text


def test_first_difference_honours_the_tolerance_and_shows_rows():
    _, task = get_task("ms_edge_vertex")  # rtol = atol = 1e-12
    expected = np.array([[0.5, 0.0], [1.0, 2.0], [3.0, 4.0]])
    student = expected + np.array([[1e-14, 0], [0, 0.25], [0.5, 0]])
    text = explain.first_difference(student, expected, task=task)
    assert text == "first at row 1: expected (1, 2), got (1, 2.25) (2 of 6 elements differ)"
    assert explain.first_difference(expected, expected.copy(), task=task) == ""
    assert "shape is (2,)" in explain.first_difference(np.zeros(2), expected, task=task)


def test_inputs_small_in_full_large_summarised():
    assert explain.summarise(np.array([[1.0, 0.0], [0.0, 0.0]])) == \
        "float64 (2, 2): [[1, 0], [0, 0]]"
    big = np.arange(100.0).reshape(10, 10)
    big[3, 3] = np.nan
    assert explain.summarise(big) == "float64 array of shape (10, 10), min 0, max 99, 1 NaN"
    assert explain.summarise(0.5) == "0.5"
    inputs = dict(explain.case_inputs("ms_case_index", "random"))
    assert list(inputs) == ["image", "level"] and inputs["image"].shape == (6, 8)
    assert explain.case_inputs("ms_case_index", "integers") is None  # hidden: never built


def test_explain_case_of_a_visible_failure_and_never_a_hidden_one():
    _, task = get_task("ms_case_index")
    args, expected = expected_values(task, task.cases[0])
    case = _case(task.cases[0].name, np.zeros_like(expected), expected)
    e = explain.explain_case("ms_case_index", case)
    assert e.inputs == [("image", "float64 (2, 2): [[1, 0], [0, 0]]"), ("level", "0.5")]
    assert "1 = corner 0 (i, j) >= level" in e.expected
    assert e.reproducer == "check('ms_case_index', ms_case_index, case='one positive corner')"
    hidden = _case("integers", np.zeros(3), np.ones(3), visibility="hidden")
    assert explain.explain_case("ms_case_index", hidden) is None


def test_never_error_zero_on_a_failure():
    nan = _case("nan", np.array([1.0, np.nan, np.nan, 4.0]), np.arange(4.0), error=float("nan"))
    assert explain.error_text(nan) == "got NaN at 2 of 4 entries where numbers are expected"
    shape = _case("shape", np.zeros(3), np.zeros(4), error=0.0)
    assert explain.error_text(shape) == "shape (3,), expected (4,)"
    zero = _case("zero", np.array([1, 2]), np.array([1, 3]), error=0.0)
    assert explain.error_text(zero) == "1 of 2 elements differ"
    passed = _case("ok", np.zeros(2), np.zeros(2), error=0.0)
    passed.passed = True
    assert explain.error_text(passed) == ""
    text = report.task_text(_task([nan, shape, zero]))
    assert "got NaN at 2 of 4" in text and " 0  " not in text.split("\n", 2)[2]


def _task(cases, name="lerp"):
    from autograder.grade import TaskResult

    return TaskResult(task=name, assignment="x", signature=f"{name}(a)", cases=cases)


# --------------------------------------------------------------------------- pictures


def _blob_case(drop_last_line=True):
    _, task = get_task("marching_squares")
    spec = next(c for c in task.cases if c.name == "saddle, separated")
    _, expected = expected_values(task, spec)
    lines = explain.reference(expected)
    student = [np.array(p) for p in lines[:-1]] + [np.array([[0.0, 0.0], [0.5, 0.5]])]
    return _case(spec.name, student, expected, message="1 line missing")


def test_polylines_difference_and_figure():
    case = _blob_case()
    e = explain.explain_case("marching_squares", case)
    assert "2 polyline" in e.expected and "closed" in e.expected
    assert "1 expected polyline(s) not matched by yours" in e.difference
    assert "1 polyline(s) of yours not in the reference" in e.difference
    assert _is_png(explain.figure_png(case, "marching_squares"))
    html = report.task_html(_task([case], "marching_squares"))
    assert "data:image/png;base64," in html and "case=" in html


def _mesh():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    f = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]], dtype=np.int64)
    return v, f


def test_mesh_holes_and_figure():
    v, f = _mesh()
    assert len(explain.boundary_edges(f)) == 0 and len(explain.boundary_edges(f[:3])) == 3
    far = np.vstack([v, [[5, 5, 5], [6, 5, 5], [5, 6, 5]]])
    student = (far, np.vstack([f[:3], [[4, 5, 6]]]))
    case = _case("some mesh", student, (v, f))
    assert explain.kind_of((v, f)) == "mesh"
    text = explain._mesh_difference(student, (v, f))
    assert "boundary edges (holes): 6 in yours, 0 in the reference" in text
    assert "1 of your faces are far" in text
    assert _is_png(explain.figure_png(case, "marching_cubes"))
    assert _is_png(report.figure_png(case))  # the kind is also found from the values


def test_image_figure():
    e = np.random.default_rng(0).random((12, 10, 3))
    s = e.copy()
    s[2:5, 3:6] = 0.0
    case = _case("render", s, e)
    assert explain.kind_of(e) == "image"
    assert _is_png(explain.figure_png(case))


def test_transform_figure_moves_the_inputs():
    _, task = get_task("rigid_fit")
    spec = task.cases[0]
    _, expected = expected_values(task, spec)
    wrong = np.eye(4)
    case = _case(spec.name, wrong, expected)
    assert explain.kind_of(expected, task=task) == "transform"
    png = explain.figure_png(case, "rigid_fit")
    assert _is_png(png)
    hidden = _case("mirror image: still a rotation", wrong, expected, visibility="hidden")
    assert _is_png(explain.figure_png(hidden, "rigid_fit"))  # a unit cube, not the inputs


def test_figures_are_closed_and_student_values_are_never_trusted():
    class Evil:
        def __array__(self, *a, **k):  # never called
            raise AssertionError("called")

    case = _case("one blob", [Evil()], [np.zeros((3, 2))])
    assert explain.figure_png(case, "marching_squares") is None
    assert explain.summarise(Evil()) == "a Evil"
    assert explain.first_difference(Evil(), np.zeros(3)).startswith("got a Evil")
    import matplotlib.pyplot as plt

    before = len(plt.get_fignums())
    explain.figure_png(_blob_case(), "marching_squares")
    assert len(plt.get_fignums()) == before


def test_every_geometric_kind_gets_a_png_in_the_html():
    v, f = _mesh()
    _, rigid = get_task("rigid_fit")
    _, transform = expected_values(rigid, rigid.cases[0])
    image = np.random.default_rng(1).random((6, 7, 3))
    for task, case in [
            ("marching_squares", _blob_case()),
            ("marching_cubes", _case("mesh", (v, f[:2]), (v, f))),
            ("rigid_fit", _case(rigid.cases[0].name, np.eye(4), transform)),
            ("render", _case("image", image * 0.5, image))]:
        html = report.task_html(_task([case], task))
        assert html.count("data:image/png;base64,") == 1, task
        png = base64.b64decode(html.split("base64,")[1].split('"')[0])
        assert _is_png(png), task
