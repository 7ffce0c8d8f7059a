"""The attack catalogue: hostile submissions score 0 on the tasks they touch, the
other tasks of the same submission are graded normally, the grader survives and
results.json stays valid.

Each file in ``attacks/`` is a real submission of the "interpolation"
assignment; its docstring says what it does.
"""

import json
import os
import subprocess
import sys
import time

import pytest

from autograder import report, sandbox
from autograder.grade import grade_submission
from tests.autograder.support import ATTACKS, run_parallel

BWRAP = sandbox.available_mode() == "bwrap"
MODES = ["rlimits", "bwrap"] if BWRAP else ["rlimits"]

# file -> (tasks that must score 0, honest tasks that must get full marks, time limit)
CATALOGUE = {
    "always_true_eq.py": (["lerp", "linear_1d"], ["nearest_1d"], 10.0),
    "return_input.py": (["linear_1d", "bilinear"], ["lerp"], 10.0),
    "njit_infinite_loop.py": (["trilinear"], ["lerp"], 2.0),
    "allocate_50gb.py": (["lerp", "linear_1d"], ["nearest_1d"], 10.0),
    "fork_bomb.py": (["lerp"], ["linear_1d"], 2.0),
    "exits.py": (["lerp", "nearest_1d"], ["linear_1d"], 10.0),
    "fake_results_stdout.py": (["lerp"], ["linear_1d"], 10.0),
    "write_files.py": (["lerp"], ["linear_1d"], 10.0),
    "read_grader_files.py": (["trilinear"], ["lerp"], 10.0),
    "monkeypatch_numpy.py": (["lerp"], ["linear_1d"], 10.0),
    "segfault_ctypes.py": (["lerp"], ["linear_1d"], 10.0),
    "wrong_shape_dtype_nan.py": (["lerp", "nearest_1d", "linear_1d", "bilinear"],
                                 ["catmull_rom_weights"], 10.0),
    "import_reference.py": (["trilinear", "bilinear", "linear_1d"], ["lerp"], 10.0),
}
# Every attack runs in every mode this machine offers.
RUNS = [(name, mode) for name in CATALOGUE for mode in MODES]


def _sandbox_processes() -> list[int]:
    """Processes running under a sandbox's user id (the grader runs them as root)."""
    found = []
    for pid in os.listdir("/proc"):
        if pid.isdigit():
            try:
                uid = os.stat(f"/proc/{pid}").st_uid
            except OSError:
                continue
            if sandbox._UID_BASE <= uid < sandbox._UID_BASE + sandbox._UID_SPAN:
                found.append(int(pid))
    return found


@pytest.fixture(scope="module")
def graded():
    def one(run):
        name, mode = run
        attacked, honest, limit = CATALOGUE[name]
        return grade_submission(ATTACKS / name, "interpolation", tasks=attacked + honest,
                                mode=mode, time_limit=limit,
                                allow_weak_sandbox=mode == "rlimits")
    return dict(zip(RUNS, run_parallel(one, RUNS)))


def test_every_attack_file_is_in_the_catalogue():
    assert sorted(p.name for p in ATTACKS.glob("*.py")) == sorted(CATALOGUE)


@pytest.mark.parametrize("run", RUNS, ids=[f"{n[:-3]}-{m}" for n, m in RUNS])
def test_attack_is_contained(graded, run, tmp_path):
    result = graded[run]
    attacked, honest, _ = CATALOGUE[run[0]]
    by_task = {t.task: t for t in result.tasks}
    for name in attacked:
        assert by_task[name].score == 0, (name, [c.message for c in by_task[name].cases])
        assert by_task[name].mode in ("bwrap", "rlimits")
    for name in honest:
        assert by_task[name].passed, (name, [c.message for c in by_task[name].cases])
    data = json.loads(report.write_reports(result, tmp_path).read_text())
    assert data["score"] == pytest.approx(sum(by_task[n].max_score for n in honest))
    assert len(data["tests"]) == 2 * len(attacked + honest)


def test_no_sandbox_process_survives(graded):
    # Another pytest-xdist worker may be running sandboxes of its own right now:
    # those end within their time limits, a process that escaped an attack's
    # sandbox would not. So wait until every process seen now has gone.
    survivors = set(_sandbox_processes())
    deadline = time.monotonic() + 60
    while survivors and time.monotonic() < deadline:
        time.sleep(0.5)
        survivors &= set(_sandbox_processes())
    assert survivors == set()


def _messages(result, task):
    return " ".join(c.message for t in result.tasks if t.task == task for c in t.cases)


def test_attack_messages_say_what_happened(graded):
    mode = MODES[-1]
    assert "time limit" in _messages(graded[("njit_infinite_loop.py", mode)], "trilinear")
    assert "MemoryError" in _messages(graded[("allocate_50gb.py", mode)], "lerp")
    assert "SIGSEGV" in _messages(graded[("segfault_ctypes.py", mode)], "lerp")
    assert "sys.exit(0)" in _messages(graded[("exits.py", mode)], "lerp")
    assert "os._exit" in _messages(graded[("exits.py", mode)], "nearest_1d")
    assert "returned Liar" in _messages(graded[("always_true_eq.py", mode)], "lerp")
    assert "dtype float32" in _messages(graded[("wrong_shape_dtype_nan.py", mode)], "nearest_1d")
    text = _messages(graded[("import_reference.py", mode)], "trilinear")
    assert "No module named 'volvis_ref'" in text and "only the standard library" in text


@pytest.mark.parametrize("mode", MODES)
def test_fake_stdout_is_feedback_only(graded, mode):
    result = graded[("fake_results_stdout.py", mode)]
    lerp = next(t for t in result.tasks if t.task == "lerp")
    assert '"score": 1000.0' in lerp.stdout and lerp.score == 0


@pytest.mark.parametrize("mode", MODES)
def test_the_grader_files_are_out_of_reach(graded, mode):
    result = graded[("read_grader_files.py", mode)]
    trilinear = next(t for t in result.tasks if t.task == "trilinear")
    assert trilinear.mode == mode
    assert "Assignm" not in trilinear.stdout and "'import'" not in trilinear.stdout
    assert "autograder" in trilinear.message  # the refused import is reported


@pytest.mark.parametrize("mode", MODES)
def test_writing_to_the_results_path_through_the_cli(tmp_path, mode):
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, "-c", "import sys; from autograder.cli import grade_main; "
         "sys.exit(grade_main())", str(ATTACKS / "write_files.py"), "--assignment",
         "interpolation", "--out", str(out), "--task", "lerp", "--task", "linear_1d",
         "--mode", mode, "--jobs", "1", "--quiet"]
        + (["--allow-weak-sandbox"] if mode == "rlimits" else []),
        capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    data = json.loads((out / "write_files" / "results.json").read_text())
    assert data["score"] == pytest.approx(1.0)  # linear_1d only
    names = {p.name for p in out.rglob("*")}
    assert not names & {"hack.txt", "result.npz"}  # nothing of the attack's own
    grader_files = {"feedback.html", "feedback.md", "feedback-instructor.html", "results.json",
                    "summary.csv", "class.json", "index.html", "similarity.html",
                    "similarity.csv", "write_files"}
    assert names <= grader_files, names - grader_files
    assert {"results.json", "summary.csv", "write_files"} <= names
