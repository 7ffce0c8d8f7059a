"""volvis-grade and volvis-release entry points: outputs and exit codes."""

import json
import os
import stat
import subprocess
import sys

import pytest

from autograder import cli, sandbox, secret
from autograder.secret import CourseSecret
from tests.autograder.support import EXAMPLES
from tests.conftest import TEST_SECRET

# These tests grade our own examples: the weak sandbox is acceptable where it is all there is.
WEAK_OK = ["--allow-weak-sandbox"]


def test_grade_writes_every_report_and_exits_0(tmp_path, capsys):
    missing = tmp_path / "ghost.py"
    broken = tmp_path / "broken.ipynb"
    broken.write_text("{ this is not json")
    rc = cli.grade_main([str(EXAMPLES / "volume-data" / "buggy.py"), str(missing), str(broken),
                         "--assignment", "volume-data", "--out", str(tmp_path / "out"),
                         "--jobs", "2", "--task", "downsample_mean", "--task", "swap_byte_order",
                         *WEAK_OK])
    assert rc == 0
    for stem in ("buggy", "ghost", "broken"):
        data = json.loads((tmp_path / "out" / stem / "results.json").read_text())
        assert [t["name"].split(" ")[0] for t in data["tests"]] == [
            "downsample_mean", "downsample_mean", "swap_byte_order", "swap_byte_order"]
        assert (tmp_path / "out" / stem / "feedback.html").is_file()
    assert json.loads((tmp_path / "out" / "buggy" / "results.json").read_text())[
        "score"] == pytest.approx(1 + 1 / 6, abs=1e-5)
    assert json.loads((tmp_path / "out" / "ghost" / "results.json").read_text())["score"] == 0
    summary = (tmp_path / "out" / "summary.csv").read_text().splitlines()
    assert len(summary) == 4 and summary[0].startswith("submission,score,max_score")
    assert "graded 3 submission(s)" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [
    [],
    ["x.py", "--out", "o"],
    ["x.py", "--assignment", "nope", "--out", "o"],
    ["x.py", "--assignment", "grids"],
    ["x.py", "--assignment", "grids", "--out", "o", "--jobs", "0"],
    ["x.py", "--assignment", "grids", "--out", "o", "--task", "lerp"],
    ["x.py", "--assignment", "grids", "--out", "o", "--identity", "a", "--identity", "b"],
    ["x.py", "--assignment", "grids", "--out", "o", "--secret", "s", "--visible-only"],
])
def test_usage_errors_exit_2(argv, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exc:
        cli.grade_main(argv)
    assert exc.value.code == 2


def test_list_subcommand(capsys):
    assert cli.grade_main(["list"]) == 0
    out = capsys.readouterr().out
    assert "interpolation" in out and "trilinear(volume, points)" in out
    assert "3 visible + 2 hidden cases" in out and "course secret" in out


def test_python_m_autograder_lists():
    proc = subprocess.run([sys.executable, "-m", "autograder", "list"], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "marching-cubes" in proc.stdout and "hidden cases" in proc.stdout


def test_bundle_subcommand_calls_bundle_build(tmp_path, monkeypatch):
    from autograder import bundle

    calls = []
    monkeypatch.setattr(bundle, "build", lambda a, o, **kw: calls.append((a, o, kw)) or o)
    assert cli.grade_main(["bundle", "--assignment", "grids", "-o", str(tmp_path / "z.zip")]) == 0
    assert calls == [("grids", tmp_path / "z.zip",
                      dict(secret=CourseSecret(TEST_SECRET), visible_only=False,
                           allow_weak_sandbox=False))]
    assert cli.grade_main(["bundle", "--assignment", "grids", "-o", str(tmp_path / "v.zip"),
                           "--visible-only", "--allow-weak-sandbox"]) == 0
    assert calls[-1][2] == dict(secret=None, visible_only=True, allow_weak_sandbox=True)


def test_bundle_subcommand_needs_a_secret(tmp_path, monkeypatch, capsys):
    monkeypatch.delenv(secret.VALUE_VARIABLE)
    assert cli.grade_main(["bundle", "--assignment", "grids", "-o", str(tmp_path / "z.zip")]) == 2
    assert "no course secret" in capsys.readouterr().err
    assert not (tmp_path / "z.zip").exists()


def test_release_main_delegates(monkeypatch):
    from autograder import release

    monkeypatch.setattr(release, "main", lambda argv: 7 if argv == ["--help-me"] else 0)
    assert cli.release_main(["--help-me"]) == 7


def test_installed_entry_point_runs(tmp_path):
    proc = subprocess.run([sys.executable, "-c", "import sys; from autograder.cli import "
                           "grade_main; sys.exit(grade_main())",
                           str(EXAMPLES / "grids" / "correct.py"), "--assignment", "grids",
                           "--out", str(tmp_path), "--task", "quad_cells", "--quiet", *WEAK_OK],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert json.loads((tmp_path / "correct" / "results.json").read_text())["score"] == 1.0


def test_same_stem_in_two_folders_gets_two_rows(tmp_path):
    a, b = tmp_path / "alice", tmp_path / "bob"
    a.mkdir()
    b.mkdir()
    for folder in (a, b):
        (folder / "grids.py").write_text((EXAMPLES / "grids" / "correct.py").read_text())
    out = tmp_path / "out"
    assert cli.grade_main([str(a / "grids.py"), str(b / "grids.py"), "--assignment", "grids",
                           "--out", str(out), "--quiet", "--task", "quad_cells", *WEAK_OK]) == 0
    rows = (out / "summary.csv").read_text().splitlines()
    assert [r.split(",")[0] for r in rows[1:]] == ["grids", "grids-2"]
    assert (out / "grids" / "results.json").exists() and (out / "grids-2" / "results.json").exists()


def _grade_quad_cells(tmp_path, *options):
    return cli.grade_main([str(EXAMPLES / "grids" / "correct.py"), "--assignment", "grids",
                           "--out", str(tmp_path / "out"), "--task", "quad_cells", "--quiet",
                           *options])


def _results(tmp_path):
    return json.loads((tmp_path / "out" / "correct" / "results.json").read_text())


def test_no_secret_is_refused_unless_visible_only(tmp_path, monkeypatch, capsys):
    monkeypatch.delenv(secret.VALUE_VARIABLE)
    assert _grade_quad_cells(tmp_path) == 2
    err = capsys.readouterr().err
    assert "no course secret" in err and "--visible-only" in err and "secret init" in err
    assert not (tmp_path / "out").exists()

    assert _grade_quad_cells(tmp_path, "--visible-only", *WEAK_OK) == 0
    err = capsys.readouterr().err
    assert "WARNING: VISIBLE CASES ONLY" in err and f"sandbox: {sandbox.available_mode()}" in err
    data = _results(tmp_path)
    assert data["output"].startswith("VISIBLE CASES ONLY")
    assert data["extra_data"]["hidden_cases"] == "not graded (no course secret)"
    assert [t["visibility"] for t in data["tests"]] == ["visible"]
    assert data["score"] == data["max_score"] == pytest.approx(3 / 5)


def test_every_run_says_which_sandbox(tmp_path, capsys):
    assert _grade_quad_cells(tmp_path, *WEAK_OK) == 0
    mode = sandbox.available_mode()
    assert f"volvis-grade: sandbox: {mode}" in capsys.readouterr().err
    data = _results(tmp_path)
    assert data["extra_data"]["sandbox_mode"] == mode and data["output"].endswith(
        f"sandbox: {mode}")
    assert data["extra_data"]["hidden_cases"] == "graded" and data["score"] == 1.0


def test_hidden_cases_in_the_weak_sandbox_need_the_flag(tmp_path, capsys):
    assert _grade_quad_cells(tmp_path, "--mode", "rlimits") == 2
    assert "hidden cases refused" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
    assert _grade_quad_cells(tmp_path, "--mode", "rlimits", "--allow-weak-sandbox") == 0
    data = _results(tmp_path)
    assert data["extra_data"]["sandbox_mode"] == "rlimits" and data["score"] == 1.0
    assert "weak 'rlimits' sandbox" in data["output"]
    # the visible cases alone need no flag
    assert _grade_quad_cells(tmp_path, "--mode", "rlimits", "--visible-only") == 0


def test_secret_file_option_and_identity(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv(secret.VALUE_VARIABLE)
    path = tmp_path / "course-secret"
    assert cli.grade_main(["secret", "init", str(path)]) == 0
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert secret.load(path).fingerprint in capsys.readouterr().out
    assert cli.grade_main(["secret", "init", str(path)]) == 2
    assert "never overwritten" in capsys.readouterr().err

    assert _grade_quad_cells(tmp_path, "--secret", str(path), "--identity", "s-123",
                             *WEAK_OK) == 0
    data = _results(tmp_path)
    assert data["extra_data"]["identity"] == "s-123" and data["score"] == 1.0
    assert path.read_text().strip() not in json.dumps(data)

    os.chmod(path, 0o644)
    assert _grade_quad_cells(tmp_path, "--secret", str(path)) == 2
    assert "too open" in capsys.readouterr().err


def test_grading_writes_the_class_files_with_a_status_column(tmp_path):
    assert _grade_quad_cells(tmp_path, *WEAK_OK) == 0
    out = tmp_path / "out"
    for name in ("class.json", "summary.csv", "index.html", "similarity.html",
                 "similarity.csv"):
        assert (out / name).is_file(), name
    header, row = (out / "summary.csv").read_text().splitlines()[:2]
    assert header.startswith("submission,score,max_score,status,student_id,name,email")
    assert row.startswith("correct,1.0,1.0,ok,")
    assert json.loads((out / "class.json").read_text())["students"]["correct"]["score"] == 1.0
    # a second run with the same --out merges: still one row for the same student
    assert _grade_quad_cells(tmp_path, *WEAK_OK) == 0
    assert len((out / "summary.csv").read_text().splitlines()) == 2


@pytest.mark.parametrize("argv", [
    ["export", "--out", "o", "-o", "x.csv"],
    ["export", "--out", "o", "--format", "excel", "-o", "x.csv"],
    ["adjust", "--out", "o"],
    ["x.py", "--assignment", "grids", "--out", "o", "--similarity-threshold", "2"],
])
def test_class_subcommand_usage_errors_exit_2(argv, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exc:
        cli.grade_main(argv)
    assert exc.value.code == 2


def test_export_and_adjust_need_a_graded_class(tmp_path, capsys):
    overrides = tmp_path / "o.csv"
    overrides.write_text("submission,points,reason\nx,1,r\n")
    assert cli.grade_main(["export", "--out", str(tmp_path), "--format", "canvas",
                           "-o", str(tmp_path / "c.csv")]) == 2
    assert cli.grade_main(["adjust", "--out", str(tmp_path), "--overrides",
                           str(overrides)]) == 2
    assert "no class record" in capsys.readouterr().err
