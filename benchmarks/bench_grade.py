"""``volvis-grade`` on the example submissions: the interpolation pair, and a class of 30.

Row 1: the two example submissions of the "interpolation" assignment.

Ten tasks each, so twenty sandboxed children, run as the command-line tool
runs them (``--jobs 2`` on this course's 2-core reference machine), from a
fresh process each time: the students' numba functions always compile cold
(every child gets an empty ``NUMBA_CACHE_DIR``), and the grader's own start-up
(imports, references) is included. The anchor is not another program but the
budget: 15 s of wall time, so the ratio is ``time / 15`` and the target 1.0.

Row 2: a class of 30 "marching-squares" submissions (the correct and the buggy
example, alternately) with ``--jobs 2``, against the grader as it was before
the sandbox was rebuilt (commit :data:`BASELINE`, run from ``git archive``
with the same reference library and the same machine): the hardened sandbox
may cost at most 1.2 times the old one.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks._harness import Row, Timing

ROOT = Path(__file__).resolve().parents[1]
BUDGET = 15.0
#: The last commit before the hardened sandbox (issue 13).
BASELINE = "7d78aab"
CLASS_SIZE = 30
_OLD_GRADER = (
    "import sys\n"
    "sys.meta_path[:] = [f for f in sys.meta_path if 'editable' not in repr(f)]\n"
    "sys.path[:0] = [sys.argv.pop(1), sys.argv.pop(1)]\n"
    "from autograder.cli import grade_main\n"
    "sys.exit(grade_main())\n")
_NEW_GRADER = "import sys; from autograder.cli import grade_main; sys.exit(grade_main())"


def _class_of(n: int, folder: Path) -> list[str]:
    paths = []
    for i in range(n):
        source = ROOT / "examples" / "marching-squares" / ("correct.py" if i % 2 else "buggy.py")
        target = folder / f"student{i:02d}.py"
        shutil.copy(source, target)
        paths.append(str(target))
    return paths


def _grade_class(paths: list[str], grader: list[str], extra: list[str]) -> float:
    with tempfile.TemporaryDirectory(prefix="bench-grade-") as out:
        cmd = [sys.executable, "-c", *grader, *paths, "--assignment", "marching-squares",
               "--out", out, "--jobs", "2", "--quiet", *extra]
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                       cwd=str(ROOT))
        return time.perf_counter() - t0


def _class_row(quick: bool) -> Row | None:
    from autograder import sandbox

    with tempfile.TemporaryDirectory(prefix="bench-class-") as tmp:
        tmp = Path(tmp)
        old = tmp / "old"
        old.mkdir()
        archive = subprocess.run(["git", "archive", BASELINE, "autograder"], cwd=str(ROOT),
                                 capture_output=True)
        if archive.returncode != 0:
            return None  # not a git checkout: no baseline to compare with
        subprocess.run(["tar", "-x", "-C", str(old)], input=archive.stdout, check=True)
        subs = tmp / "subs"
        subs.mkdir()
        paths = _class_of(2 if quick else CLASS_SIZE, subs)
        mode = sandbox.available_mode()
        extra = _secret_args(tmp)
        repeat = 1 if quick else 3
        ours, theirs = [], []
        for _ in range(repeat):  # interleaved, so that both see the same load
            theirs.append(_grade_class(paths, [_OLD_GRADER, str(old), str(ROOT)], []))
            ours.append(_grade_class(paths, [_NEW_GRADER], extra))
    def timing(runs):
        ordered = sorted(runs)
        return Timing(first=runs[0], median=ordered[len(ordered) // 2], runs=tuple(runs))

    return Row(topic="grade",
               problem=f"volvis-grade, {len(paths)} marching-squares submissions, --jobs 2",
               anchor=f"the grader of {BASELINE}", ours=timing(ours), theirs=timing(theirs),
               target=1.2, notes={"sandbox": mode, "runs": repeat})


def _secret_args(folder: Path) -> list[str]:
    """A course secret for the run, and the weak-sandbox consent where only that mode exists."""
    from autograder import sandbox

    secret = folder / "course-secret"
    if not secret.exists():
        secret.write_text("b1" * 32)
        secret.chmod(0o600)
    weak = sandbox.available_mode() == "rlimits"
    return ["--secret", str(secret)] + (["--allow-weak-sandbox"] if weak else [])


def _grade_once(jobs: int) -> float:
    with tempfile.TemporaryDirectory(prefix="bench-grade-") as out:
        cmd = [sys.executable, "-c", _NEW_GRADER,
               str(ROOT / "examples" / "interpolation" / "correct.py"),
               str(ROOT / "examples" / "interpolation" / "buggy.py"),
               "--assignment", "interpolation", "--out", out, "--jobs", str(jobs), "--quiet",
               *_secret_args(Path(out))]
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        return time.perf_counter() - t0


def run(quick: bool = False) -> list[Row]:
    from autograder import sandbox

    repeat = 1 if quick else 3
    times = [_grade_once(2) for _ in range(repeat)]
    ordered = sorted(times)
    ours = Timing(first=times[0], median=ordered[len(ordered) // 2], runs=tuple(times))
    budget = Timing(first=BUDGET, median=BUDGET, runs=(BUDGET,))
    rows = [Row(topic="grade", problem="volvis-grade, 2 submissions x 10 tasks, --jobs 2",
                anchor="15 s budget", ours=ours, theirs=budget, target=1.0,
                notes={"sandbox": sandbox.available_mode(), "runs": len(times)})]
    row = _class_row(quick)
    return rows + ([row] if row is not None else [])


if __name__ == "__main__":
    from benchmarks._harness import format_table

    print(format_table(run(quick="--quick" in sys.argv)))
