"""results.json (Gradescope's schema), feedback files and the class summary."""

import csv
import json

import pytest

from autograder import report
from autograder.grade import grade_submissions

from tests.autograder.support import EXAMPLES


@pytest.fixture(scope="module")
def results():
    return grade_submissions([EXAMPLES / "grids" / "buggy.py", EXAMPLES / "grids" / "correct.py"],
                             "grids", jobs=2)


def _check_schema(data):
    assert set(data) >= {"score", "execution_time", "tests", "output"}
    assert isinstance(data["score"], float) and isinstance(data["execution_time"], float)
    for t in data["tests"]:
        assert set(t) >= {"name", "score", "max_score", "status", "output", "visibility"}
        assert t["status"] in ("passed", "failed")
        assert t["visibility"] in ("visible", "hidden")
        assert 0 <= t["score"] <= t["max_score"] + 1e-9
        assert isinstance(t["output"], str)
    assert data["score"] == pytest.approx(sum(t["score"] for t in data["tests"]), abs=1e-5)


def test_results_json_schema(results, tmp_path):
    buggy, correct = results
    path = report.write_reports(buggy, tmp_path / "buggy")
    data = json.loads(path.read_text())
    _check_schema(data)
    assert data["score"] == pytest.approx(3.533333, abs=1e-5)
    names = [t["name"] for t in data["tests"]]
    assert "locate_rectilinear (visible cases)" in names
    assert "locate_rectilinear (hidden cases)" in names
    failed = {t["name"] for t in data["tests"] if t["status"] == "failed"}
    assert "quad_cells (visible cases)" not in failed and "uniform_points (visible cases)" in failed
    assert all(json.loads(report.write_reports(correct, tmp_path / "c").read_text())[
        "tests"][i]["status"] == "passed" for i in range(8))


def test_feedback_files(results, tmp_path):
    buggy, _ = results
    report.write_reports(buggy, tmp_path)
    md = (tmp_path / "feedback.md").read_text()
    html = (tmp_path / "feedback.html").read_text()
    assert "# grids: buggy" in md and "| case | visibility |" in md
    assert html.startswith("<!DOCTYPE html>") and "data:image/png;base64," in html


def test_summary_csv(results, tmp_path):
    path = report.write_summary(results, tmp_path / "summary.csv")
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    assert [r["submission"] for r in rows] == ["buggy", "correct"]
    assert float(rows[1]["score"]) == 5.0 and float(rows[0]["quad_cells"]) == 1.0


def test_non_finite_numbers_never_reach_json(results, tmp_path):
    buggy, _ = results
    buggy.tasks[0].cases[0].error = float("nan")
    buggy.execution_time = float("inf")
    text = report.write_reports(buggy, tmp_path).read_text()
    def refuse(name):
        raise AssertionError(f"{name} in results.json")

    json.loads(text, parse_constant=refuse)


def test_unique_output_directories():
    assert report.unique_stems(["a/x.py", "b/x.ipynb", "c/y z.py"]) == ["x", "x-2", "y_z"]
