"""check(): the notebook entry point, on a correct function, a wrong one and a stub."""

import numpy as np
import pytest

from autograder import check, report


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
    assert "trilinear: 3/3 cases passed" in out and "failed" not in out


def test_check_wrong_function(capsys):
    check("trilinear", wrong_trilinear)
    out = capsys.readouterr().out
    assert "trilinear: 0/3 cases passed" in out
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
