"""check(): the notebook entry point, on a correct function, a wrong one and a stub."""

import numpy as np
import pytest

from autograder import check, report
from autograder.assignments import get_task


def trilinear(volume, points):
    volume = np.asarray(volume, dtype=np.float64)
    p = np.asarray(points, dtype=np.float64)
    shape = np.array(volume.shape)
    inside = np.all((p >= 0) & (p <= shape - 1), axis=1)
    p = np.where(inside[:, None], p, 0.0)
    c = np.clip(np.floor(p).astype(np.int64), 0, shape - 2)
    t = p - c
    out = np.zeros(len(p))
    for corner in np.ndindex(2, 2, 2):
        o = np.array(corner)
        idx = c + o
        out += np.prod(np.where(o == 1, t, 1 - t), axis=1) * volume[idx[:, 0], idx[:, 1], idx[:, 2]]
    return np.where(inside, out, np.nan)


def wrong_trilinear(volume, points):
    return np.zeros(len(points))


def stub_trilinear(volume, points):
    """Return the values."""
    raise NotImplementedError


def test_check_correct_function(capsys):
    assert check("trilinear", trilinear) is None
    out = capsys.readouterr().out
    n = len(get_task("trilinear")[1].visible_cases())
    assert f"trilinear: {n}/{n} cases passed" in out and "failed" not in out


def test_check_wrong_function(capsys):
    check("trilinear", wrong_trilinear)
    out = capsys.readouterr().out
    n = len(get_task("trilinear")[1].visible_cases())
    assert f"trilinear: 0/{n} cases passed" in out
    assert "hint:" in out and "tolerance" in out


def test_check_stub_says_not_implemented(capsys):
    check("trilinear", stub_trilinear)
    out = capsys.readouterr().out
    assert "not implemented" in out
    result = check("trilinear", stub_trilinear, show=False)
    assert result.not_implemented and result.score == 0


def test_check_runs_visible_cases_only():
    result = check("trilinear", trilinear, show=False)
    assert result.passed and {c.visibility for c in result.cases} == {"visible"}
    assert result.mode in ("bwrap", "rlimits")


def test_check_html_has_table_and_a_figure_for_a_failure():
    result = check("trilinear", wrong_trilinear, show=False)
    html = report.task_html(result)
    assert "<table>" in html and "data:image/png;base64," in html
    assert "not implemented" in report.task_html(check("trilinear", stub_trilinear, show=False))


def test_check_in_a_notebook_displays_html(monkeypatch):
    import autograder

    shown = []
    monkeypatch.setattr(autograder, "_in_notebook", lambda: True)
    import IPython.display

    monkeypatch.setattr(IPython.display, "display", lambda obj, raw=False: shown.append(obj))
    check("trilinear", stub_trilinear)
    assert "not implemented" in shown[0]["text/plain"]
    assert "not implemented" in shown[0]["text/html"]


def test_check_errors_are_clear():
    with pytest.raises(ValueError, match="task must be the name"):
        check("no_such_task", trilinear)
    with pytest.raises(TypeError, match="Python function"):
        check("trilinear", 3)


def test_grade_function_object_includes_hidden_cases():
    import autograder

    result = autograder.grade(trilinear, task="trilinear")
    assert {c.visibility for c in result.cases} == {"visible", "hidden"}
    assert result.passed


def writing_trilinear(volume, points):
    """Right values, but the caller's points are clipped in place."""
    out = trilinear(volume, points)
    points[:] = 0.0
    return out


def test_writing_into_an_input_fails_and_says_which():
    result = check("trilinear", writing_trilinear, show=False)
    assert result.score == 0
    assert all("changed its input 'points' in place" in c.message for c in result.cases)


# --------------------------------------------------------------------------- one case, reproducer


def off_by_one_case_index(image, level):
    """Marching-squares case indices with corners 1 and 3 swapped (a typical slip)."""
    pos = (np.asarray(image, dtype=float) >= level).astype(np.int64)
    return pos[:-1, :-1] | (pos[:-1, 1:] << 1) | (pos[1:, 1:] << 2) | (pos[1:, :-1] << 3)


def test_check_one_case_runs_exactly_that_case():
    from autograder.assignments import get_task

    _, task = get_task("ms_case_index")
    result = check("ms_case_index", off_by_one_case_index, show=False, case="integer image")
    assert [c.name for c in result.cases] == ["integer image"]
    assert not result.cases[0].passed
    assert result.cases[0].points == pytest.approx(task.points / len(task.cases))
    assert result.max_score == pytest.approx(task.points / len(task.cases))


def test_check_unknown_case_lists_the_visible_cases():
    with pytest.raises(ValueError, match="no visible case 'nope'.*'one positive corner', "
                                         "'every corner alone'"):
        check("ms_case_index", off_by_one_case_index, case="nope")
    with pytest.raises(ValueError, match="no visible case 'integers'"):  # a hidden case
        check("ms_case_index", off_by_one_case_index, case="integers")


def test_failing_case_shows_inputs_decoded_indices_and_reproducer(capsys):
    check("ms_case_index", off_by_one_case_index)
    out = capsys.readouterr().out
    assert "run it alone: check('ms_case_index', ms_case_index, case='random')" in out
    assert "input image: float64 array of shape (6, 8), min " in out  # large: summarised
    check("ms_case_index", off_by_one_case_index, case="integer image")
    out = capsys.readouterr().out
    assert "ms_case_index: 0/1 cases passed" in out
    assert "run it alone: check('ms_case_index', ms_case_index, case='integer image')" in out
    assert "input image: int64 (3, 4): [[0, 2, 1, 3], [1, 1, 0, 2], [3, 0, 2, 1]]" in out
    assert "input level: 1" in out
    assert "first at [0, 2] (the cell with corner (i, j) = (0, 2)): expected 13 = corners 0 " \
           "(i, j), 2 (i+1, j+1), 3 (i, j+1) >= level, got 7 = corners 0 (i, j), 1 (i+1, j), " \
           "2 (i+1, j+1) >= level (1 of 6 elements differ)" in out
    html = report.task_html(check("ms_case_index", off_by_one_case_index, show=False))
    assert "case=&#x27;random&#x27;" in html and "data:image/png;base64," in html
    # the reproducer runs: exactly that case, failing the same way
    again = check("ms_case_index", off_by_one_case_index, show=False, case="integer image")
    assert [c.passed for c in again.cases] == [False]
