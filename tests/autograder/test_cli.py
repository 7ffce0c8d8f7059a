"""volvis-grade and volvis-release entry points: outputs and exit codes."""

import json
import subprocess
import sys

import pytest

from autograder import cli

from tests.autograder.support import EXAMPLES


def test_grade_writes_every_report_and_exits_0(tmp_path, capsys):
    missing = tmp_path / "ghost.py"
    broken = tmp_path / "broken.ipynb"
    broken.write_text("{ this is not json")
    rc = cli.grade_main([str(EXAMPLES / "volume-data" / "buggy.py"), str(missing), str(broken),
                         "--assignment", "volume-data", "--out", str(tmp_path / "out"),
                         "--jobs", "2", "--task", "downsample_mean", "--task", "swap_byte_order"])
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


def test_bundle_subcommand_calls_bundle_build(tmp_path, monkeypatch):
    from autograder import bundle

    calls = []
    monkeypatch.setattr(bundle, "build", lambda a, o: calls.append((a, o)) or o)
    assert cli.grade_main(["bundle", "--assignment", "grids", "-o", str(tmp_path / "z.zip")]) == 0
    assert calls == [("grids", tmp_path / "z.zip")]


def test_release_main_delegates(monkeypatch):
    from autograder import release

    monkeypatch.setattr(release, "main", lambda argv: 7 if argv == ["--help-me"] else 0)
    assert cli.release_main(["--help-me"]) == 7


def test_installed_entry_point_runs(tmp_path):
    proc = subprocess.run([sys.executable, "-c", "import sys; from autograder.cli import "
                           "grade_main; sys.exit(grade_main())",
                           str(EXAMPLES / "grids" / "correct.py"), "--assignment", "grids",
                           "--out", str(tmp_path), "--task", "quad_cells", "--quiet"],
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
                           "--out", str(out), "--quiet", "--task", "quad_cells"]) == 0
    rows = (out / "summary.csv").read_text().splitlines()
    assert [r.split(",")[0] for r in rows[1:]] == ["grids", "grids-2"]
    assert (out / "grids" / "results.json").exists() and (out / "grids-2" / "results.json").exists()
