"""``volvis-grade`` on the two example submissions of the "interpolation" assignment.

Ten tasks each, so twenty sandboxed children, run as the command-line tool
runs them (``--jobs 2`` on this course's 2-core reference machine), from a
fresh process each time: the students' numba functions always compile cold
(every child gets an empty ``NUMBA_CACHE_DIR``), and the grader's own start-up
(imports, references) is included. The anchor is not another program but the
budget: 15 s of wall time, so the ratio is ``time / 15`` and the target 1.0.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks._harness import Row, Timing

ROOT = Path(__file__).resolve().parents[1]
BUDGET = 15.0


def _grade_once(jobs: int) -> float:
    with tempfile.TemporaryDirectory(prefix="bench-grade-") as out:
        cmd = [sys.executable, "-c", "import sys; from autograder.cli import grade_main; "
               "sys.exit(grade_main())",
               str(ROOT / "examples" / "interpolation" / "correct.py"),
               str(ROOT / "examples" / "interpolation" / "buggy.py"),
               "--assignment", "interpolation", "--out", out, "--jobs", str(jobs), "--quiet"]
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
    return [Row(topic="grade", problem="volvis-grade, 2 submissions x 10 tasks, --jobs 2",
                anchor="15 s budget", ours=ours, theirs=budget, target=1.0,
                notes={"sandbox": sandbox.available_mode(), "runs": len(times)})]


if __name__ == "__main__":
    from benchmarks._harness import format_table

    print(format_table(run(quick="--quick" in sys.argv)))
