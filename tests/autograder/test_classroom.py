"""The class folder (autograder.classroom): merging regrades, statuses, roster, overrides,
gradebook exports and the similarity report."""

from __future__ import annotations

import csv
import io
import json
import shutil

import pytest

from autograder import bundle, classroom, cli
from autograder.grade import CaseResult, SubmissionResult, TaskResult
from tests.autograder.support import EXAMPLES

TASKS = ["--task", "lerp", "--task", "linear_1d"]
CORRECT = (EXAMPLES / "interpolation" / "correct.py").read_text()
BUGGY = (EXAMPLES / "interpolation" / "buggy.py").read_text()
HOSTILE = '<script>alert(1)</script>=HYPERLINK("http://x")'


def _rows(path):
    return {r["submission"]: r for r in csv.DictReader(io.StringIO(path.read_text()))}


def _grade(*argv):
    return cli.grade_main([*map(str, argv), "--assignment", "interpolation", "--quiet",
                           "--jobs", "2", *TASKS])


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    """alice (correct), bob (buggy), carol (correct, renamed) and dave (not in the roster)."""
    base = tmp_path_factory.mktemp("class")
    subs = base / "subs"
    subs.mkdir()
    (subs / "alice.py").write_text(CORRECT)
    (subs / "bob.py").write_text(BUGGY)
    (subs / "carol.py").write_text(CORRECT.replace("values", "vals").replace("inside", "ok"))
    (subs / "dave.py").write_text(CORRECT)
    roster = base / "roster.csv"
    roster.write_text("submission,student_id,name,email,section\n"
                      "alice.py,s-001,\"Liddell, Alice\",alice@uni.edu,A\n"
                      f"bob,s-002,{HOSTILE.replace(',', ';')},bob@uni.edu,A\n"
                      "carol,s-003,Carol,carol@uni.edu,B\n"
                      "erin,s-005,Erin,erin@uni.edu,B\n")
    out = base / "out"
    assert _grade(*(subs / f"{n}.py" for n in ("alice", "bob", "carol", "dave")),
                  "--out", out, "--roster", roster) == 0
    return base


def _copy(graded, tmp_path):
    shutil.copytree(graded / "out", tmp_path / "out")
    return tmp_path / "out"


def test_class_files_and_roster(graded):
    out = graded / "out"
    record = json.loads((out / "class.json").read_text())
    assert record["assignment"] == "interpolation"
    assert set(record["students"]) == {"s-001", "s-002", "s-003", "dave"}
    alice = record["students"]["s-001"]
    assert alice["stem"] == "alice" and alice["email"] == "alice@uni.edu"
    assert alice["score"] == alice["max_score"] == pytest.approx(2.0)
    assert alice["status"] == "ok" and alice["sandbox_mode"] and alice["graded_at"]
    assert alice["task_scores"] == {"lerp": 1.0, "linear_1d": 1.0}
    # the roster's student_id chooses the hidden variant
    assert alice["identity"] == "s-001"
    results = json.loads((out / "alice" / "results.json").read_text())
    assert results["extra_data"]["identity"] == "s-001"
    assert record["students"]["dave"]["in_roster"] is False
    assert record["students"]["dave"]["identity"] == "dave"
    rows = _rows(out / "summary.csv")
    assert set(rows) == {"alice", "bob", "carol", "dave"}
    assert rows["alice"]["student_id"] == "s-001" and rows["alice"]["email"] == "alice@uni.edu"
    assert rows["alice"]["status"] == "ok" and rows["dave"]["in_roster"] == "no"
    # a hostile name is a text cell, not a formula
    assert rows["bob"]["name"].startswith("<script>")
    index = (out / "index.html").read_text()
    for stem in ("alice", "bob", "carol", "dave"):
        assert f'href="{stem}/feedback.html"' in index
    assert "<script>" not in index and "&lt;script&gt;" in index
    assert "<svg" in index and "Pass rate per task" in index and "Slowest" in index
    assert "not in the roster" in index
    assert "In the roster, no submission graded: Erin" in index


def test_roster_errors(tmp_path):
    path = tmp_path / "r.csv"
    path.write_text("submission,student_id,name,email\na,1,A,a@x\nb,1,B,b@x\n")
    with pytest.raises(classroom.ClassroomError, match="duplicate student_id"):
        classroom.read_roster(path)
    path.write_text("submission,student_id\na.ipynb,1\na,2\n")
    with pytest.raises(classroom.ClassroomError, match="listed twice"):
        classroom.read_roster(path)
    path.write_text("who,student_id\na,1\n")
    with pytest.raises(classroom.ClassroomError, match="no 'submission' column"):
        classroom.read_roster(path)
    # the command line: a usage error before anything is graded
    path.write_text("submission,student_id\na,1\nb,1\n")
    assert _grade(tmp_path / "a.py", "--out", tmp_path / "o", "--roster", path) == 2
    assert not (tmp_path / "o").exists()


def test_regrading_one_student_keeps_the_class(graded, tmp_path, capsys):
    out = _copy(graded, tmp_path)
    before = json.loads((out / "class.json").read_text())["students"]
    changed = tmp_path / "bob.py"  # a new file of bob's: lerp now wrong
    changed.write_text(BUGGY.replace("return (1.0 - t) * f0 + t * f1",
                                     "return (1.0 - t) * f0 + t * f0", 1))
    # without --roster: the class's stored roster still says who bob is
    assert _grade(changed, "--out", out) == 0
    after = json.loads((out / "class.json").read_text())["students"]
    assert after["s-002"]["identity"] == "s-002" and after["s-002"]["email"] == "bob@uni.edu"
    assert set(after) == set(before)
    for key in ("s-001", "s-003", "dave"):
        assert after[key] == before[key]
    assert after["s-002"]["graded_at"] >= before["s-002"]["graded_at"]
    assert after["s-002"]["task_scores"]["lerp"] < 1.0
    assert after["s-002"]["file"] == str(changed)
    rows = _rows(out / "summary.csv")
    assert set(rows) == {"alice", "bob", "carol", "dave"}
    assert float(rows["bob"]["score"]) == pytest.approx(after["s-002"]["score"])
    assert float(rows["alice"]["score"]) == pytest.approx(2.0)
    index = (out / "index.html").read_text()
    assert all(f'href="{s}/feedback.html"' in index for s in ("alice", "bob", "carol", "dave"))
    # another assignment in the same folder is refused
    rc = cli.grade_main([str(changed), "--assignment", "grids", "--out", str(out),
                         "--quiet", "--task", "quad_cells"])
    assert rc == 2 and "holds the class of 'interpolation'" in capsys.readouterr().err


def test_statuses(tmp_path):
    loop = tmp_path / "loops.py"
    loop.write_text("def lerp(f0, f1, t):\n    while True:\n        pass\n")
    syntax = tmp_path / "syntax.py"
    syntax.write_text("def lerp(f0, f1, t)\n    return f0\n")
    missing = tmp_path / "missing.py"
    missing.write_text("def not_lerp(f0, f1, t):\n    return f0\n")
    stub = tmp_path / "stub.py"
    stub.write_text("def lerp(f0, f1, t):\n    raise NotImplementedError\n")
    out = tmp_path / "out"
    assert cli.grade_main([str(p) for p in (loop, syntax, missing, stub)] + [
        "--assignment", "interpolation", "--out", str(out), "--quiet", "--jobs", "2",
        "--task", "lerp", "--time-limit", "2", "--visible-only"]) == 0
    rows = _rows(out / "summary.csv")
    assert rows["loops"]["status"] == "timeout"
    assert rows["syntax"]["status"] == "load error"
    assert rows["missing"]["status"] == "missing function"
    assert rows["stub"]["status"] == "not implemented"
    data = json.loads((out / "loops" / "results.json").read_text())
    assert data["extra_data"]["status"] == "timeout"


def _case(status, message="", passed=False):
    return CaseResult(name="c", visibility="visible", passed=passed, status=status,
                      message=message, points=1.0, score=1.0 if passed else 0.0)


@pytest.mark.parametrize("case, problems, expected", [
    (_case("passed", "", True), [], "ok"),
    (_case("failed", "wrong"), [], "ok"),
    (_case("crashed", "time limit exceeded: the task did not finish within 2 s"), [], "timeout"),
    (_case("crashed", "CPU time limit exceeded: ..."), [], "timeout"),
    (_case("crashed", "memory limit exceeded: the task's processes held 3 GiB"), [], "memory"),
    (_case("crashed", "process limit exceeded: 70 processes"), [], "memory"),
    (_case("crashed", "the process died (SIGSEGV)"), [], "crash"),
    (_case("error", "the submission failed to load: NameError"), [], "load error"),
    (_case("missing", "no function named 'lerp'"), [], "missing function"),
    (_case("missing", "no function named 'lerp' (the file: SyntaxError)"), ["SyntaxError"],
     "load error"),
    (_case("not_implemented", "not implemented"), [], "not implemented"),
    (_case("grader_error", "internal grader error"), [], "grader error"),
])
def test_status_of_a_result(case, problems, expected):
    task = TaskResult(task="lerp", assignment="interpolation", signature="lerp(f0, f1, t)",
                      cases=[case])
    result = SubmissionResult(name="x", assignment="interpolation", tasks=[task],
                              problems=problems)
    assert classroom.submission_status(result) == expected
    assert expected in classroom.STATUSES


def test_overrides_applied_and_shown(graded, tmp_path):
    out = _copy(graded, tmp_path)
    overrides = tmp_path / "overrides.csv"
    overrides.write_text("submission,student_id,task,points,delta,reason\n"
                         ",s-002,,,+0.5,late penalty waived <b>really</b>\n"
                         "carol,,lerp,0,,copied lerp from the slides\n")
    assert cli.grade_main(["adjust", "--out", str(out), "--overrides", str(overrides)]) == 0
    record = json.loads((out / "class.json").read_text())["students"]
    bob, carol = record["s-002"], record["s-003"]
    assert bob["score"] == pytest.approx(bob["raw_score"] + 0.5)
    assert carol["score"] == pytest.approx(carol["raw_score"] - 1.0)
    data = json.loads((out / "carol" / "results.json").read_text())
    tests = [t for t in data["tests"] if t["name"].startswith("manual adjustment")]
    assert len(tests) == 1 and tests[0]["score"] == -1.0
    assert "copied lerp from the slides" in tests[0]["output"]
    assert data["score"] == pytest.approx(carol["score"])
    assert "Manual adjustments" in (out / "carol" / "feedback.html").read_text()
    assert "copied lerp" in (out / "carol" / "feedback.md").read_text()
    rows = _rows(out / "summary.csv")
    assert float(rows["bob"]["adjustment"]) == pytest.approx(0.5)
    assert float(rows["carol"]["score"]) == pytest.approx(carol["score"])
    index = (out / "index.html").read_text()
    assert "late penalty waived &lt;b&gt;really&lt;/b&gt;" in index
    # applying again does not add twice
    assert cli.grade_main(["adjust", "--out", str(out), "--overrides", str(overrides)]) == 0
    data = json.loads((out / "carol" / "results.json").read_text())
    assert sum(t["name"].startswith("manual adjustment") for t in data["tests"]) == 1
    # a regrade keeps the stored adjustments, applied after grading
    carol_file = tmp_path / "carol.py"
    carol_file.write_text(CORRECT)
    assert _grade(carol_file, "--out", out, "--roster", graded / "roster.csv") == 0
    again = json.loads((out / "carol" / "results.json").read_text())
    assert again["score"] == pytest.approx(1.0)
    assert any(t["name"].startswith("manual adjustment") for t in again["tests"])
    # an empty overrides file removes them
    overrides.write_text("submission,task,points,delta,reason\n")
    assert cli.grade_main(["adjust", "--out", str(out), "--overrides", str(overrides)]) == 0
    data = json.loads((out / "carol" / "results.json").read_text())
    assert data["score"] == pytest.approx(2.0)
    assert not any(t["name"].startswith("manual adjustment") for t in data["tests"])
    assert "Manual adjustments" not in (out / "carol" / "feedback.html").read_text()


@pytest.mark.parametrize("text, match", [
    ("submission,points,reason\na,1,\n", "reason is required"),
    ("submission,points,delta,reason\na,1,1,r\n", "exactly one"),
    ("submission,points,reason\na,lots,r\n", "not a number"),
    ("task,points,reason\nlerp,1,r\n", "submission or the student_id"),
])
def test_bad_overrides(tmp_path, text, match):
    path = tmp_path / "o.csv"
    path.write_text(text)
    with pytest.raises(classroom.ClassroomError, match=match):
        classroom.read_overrides(path)


def test_gradebook_exports(graded, tmp_path, capsys):
    out = graded / "out"
    students = json.loads((out / "class.json").read_text())["students"]
    canvas = tmp_path / "canvas.csv"
    assert cli.grade_main(["export", "--out", str(out), "--format", "canvas",
                           "-o", str(canvas)]) == 0
    rows = list(csv.reader(io.StringIO(canvas.read_text())))
    assert rows[0][:5] == ["Student", "ID", "SIS User ID", "SIS Login ID", "Section"]
    assert rows[1][0] == "Points Possible" and float(rows[1][5]) == pytest.approx(2.0)
    by_id = {r[2]: r for r in rows[2:]}
    assert by_id["s-001"][0] == "Liddell, Alice" and by_id["s-001"][4] == "A"
    for sid in ("s-001", "s-002", "s-003"):
        assert float(by_id[sid][5]) == pytest.approx(students[sid]["score"])
    assert not by_id["s-002"][0].startswith(("=", "+", "-", "@"))
    assert "dave: no student id" in capsys.readouterr().err

    moodle = tmp_path / "moodle.csv"
    assert cli.grade_main(["export", "--out", str(out), "--format", "moodle",
                           "-o", str(moodle), "--column", "Lab 2"]) == 0
    rows = list(csv.DictReader(io.StringIO(moodle.read_text())))
    assert list(rows[0]) == ["ID number", "Email address", "Lab 2"]
    by_mail = {r["Email address"]: r for r in rows}
    assert float(by_mail["bob@uni.edu"]["Lab 2"]) == pytest.approx(students["s-002"]["score"])
    assert by_mail["carol@uni.edu"]["ID number"] == "s-003"
    assert cli.grade_main(["export", "--out", str(tmp_path / "none"), "--format", "moodle",
                           "-o", str(moodle)]) == 2


# --------------------------------------------------------------------------- similarity

RENAMED = '''
import numpy as np


def trilinear(vol, pts):
    """My own trilinear interpolation."""
    # (a comment that changes nothing)
    return _kernel_helper(np.asarray(vol, dtype=np.float64), np.asarray(pts, dtype=np.float64))
'''


def _source(text):
    from autograder.submission import from_source

    return from_source(text).source


def _sim(a, b, task):
    fa, _ = classroom.fingerprints(_source(a), task)
    fb, _ = classroom.fingerprints(_source(b), task)
    return classroom._jaccard(fa, fb)


def _renamed(text):
    for old, new in (("values", "vals_"), ("inside", "valid"), ("volume", "grid"),
                     ("points", "pts_"), ("out)", "res_)"), ("out[", "res_[")):
        text = text.replace(old, new)
    return text


def test_similarity_scores(graded):
    for task in ("trilinear", "idw", "cubic_1d"):
        assert _sim(CORRECT, _renamed(CORRECT), task) >= 0.95
    assert _sim(CORRECT, BUGGY, "trilinear") < 0.3
    assert _sim(CORRECT, BUGGY, "idw") < 0.3
    # the stub of the starter code has no fingerprint
    stub = "def trilinear(volume, points):\n    '''TODO'''\n    raise NotImplementedError('x')\n"
    assert classroom.fingerprints(_source(stub), "trilinear") is None
    assert classroom.fingerprints(_source("x = 1\n"), "trilinear") is None
    # code given in the starter is left out
    starter = "def helper(a, b):\n    c = a * b + a - b\n    return c * c - a / (b + 1.0)\n"
    mine = starter + "def lerp(f0, f1, t):\n    return helper(f0, f1) + t\n"
    given = classroom.starter_fingerprints(_source(starter))
    with_starter, _ = classroom.fingerprints(_source(mine), "lerp", starter=given)
    without, _ = classroom.fingerprints(_source(mine), "lerp")
    assert len(with_starter) < len(without)
    # the class's report: pairs, a threshold, escaped side by side code
    out = graded / "out"
    pairs = {(r["task"], r["submission_a"], r["submission_b"]): r
             for r in csv.DictReader(io.StringIO((out / "similarity.csv").read_text()))}
    assert pairs[("linear_1d", "alice", "carol")]["flagged"] == "yes"
    page = (out / "similarity.html").read_text()
    assert "it does not judge" in page and "<script>" not in page


def test_similarity_page_escapes_code(tmp_path):
    evil = ("def lerp(f0, f1, t):\n    s = '</pre><script>x</script>'\n"
            "    return f0 + t * (f1 - f0) + len(s) * 0\n")
    rows = []
    for name in ("a", "b"):
        task = TaskResult(task="lerp", assignment="interpolation", signature="lerp(f0, f1, t)",
                          cases=[_case("passed", "", True)])
        result = SubmissionResult(name=name, assignment="interpolation", tasks=[task])
        fp, code = classroom.fingerprints(_source(evil), "lerp")
        rows.append(classroom._row(result, name, tmp_path / f"{name}.py", None, False, "now",
                                   {"lerp": {"fingerprints": fp, "code": code}}))
    classroom.update_class(tmp_path / "out", "interpolation", rows)
    page = (tmp_path / "out" / "similarity.html").read_text()
    assert "<script>" not in page and "&lt;script&gt;" in page
    assert json.loads((tmp_path / "out" / "class.json").read_text())["students"].keys() == {
        "a", "b"}


def test_bundle_grades_through_grade_to_directory(tmp_path, monkeypatch):
    seen = {}

    def fake(paths, assignment, out, **options):
        seen.update(paths=paths, assignment=assignment, out=out, options=options)

    monkeypatch.setattr(classroom, "grade_to_directory", fake)
    sub = tmp_path / "hw.py"
    bundle._grade(sub, "grids", tmp_path / "out", ["--secret", str(tmp_path / "key"),
                                                    "--identity", "4242"])
    assert seen["paths"] == [sub] and seen["assignment"] == "grids"
    assert seen["options"]["identities"] == ["4242"]
    assert seen["options"]["secret"] == tmp_path / "key" and seen["options"]["quiet"]


def test_help_documents_the_class_folder(capsys):
    with pytest.raises(SystemExit):
        cli.grade_main(["--help"])
    text = capsys.readouterr().out
    for word in ("--roster", "--overrides", "--similarity-threshold", "export", "adjust",
                 "class.json", "index.html", "similarity.html", "status", "canvas|moodle"):
        assert word in text
