"""Command-line tools: ``volvis-grade`` and ``volvis-release``.

``volvis-grade SUBMISSION... --assignment NAME --out DIR [--jobs N]``
    grades every submission (``.ipynb`` or ``.py``) and writes
    ``DIR/<stem>/results.json`` (Gradescope's format), ``feedback.md``,
    ``feedback.html`` and ``DIR/summary.csv``. Exit status 0 when grading ran,
    however the students did; 2 for a usage error.
``volvis-grade bundle --assignment NAME -o autograder.zip``
    builds the Gradescope autograder zip (:func:`autograder.bundle.build`).
``volvis-grade list``
    lists the assignments and their tasks.
``volvis-release ...``
    instructor notebook -> student notebook (:func:`autograder.release.main`).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

__all__ = ["grade_main", "release_main"]


def _grade_parser() -> argparse.ArgumentParser:
    from autograder.assignments import assignment_names

    parser = argparse.ArgumentParser(
        prog="volvis-grade",
        description="Grade student submissions (.ipynb or .py) of a volvis assignment in "
                    "sandboxed processes. Subcommands: 'bundle' (Gradescope zip), 'list'.")
    parser.add_argument("submissions", nargs="+", type=Path, metavar="SUBMISSION",
                        help="student files (.ipynb or .py)")
    parser.add_argument("--assignment", "-a", required=True, choices=assignment_names(),
                        help="which assignment to grade")
    parser.add_argument("--out", "-o", required=True, type=Path, metavar="DIR",
                        help="output directory (DIR/<submission>/results.json, DIR/summary.csv)")
    parser.add_argument("--jobs", "-j", type=int, default=max(1, min(4, os.cpu_count() or 1)),
                        help="sandboxes run at the same time (default: cores, at most 4)")
    parser.add_argument("--mode", choices=("auto", "bwrap", "rlimits"), default="auto",
                        help="sandbox mode (default: bwrap where available)")
    parser.add_argument("--time-limit", type=float, default=None, metavar="SECONDS",
                        help="override every task's time limit")
    parser.add_argument("--task", action="append", default=None, metavar="TASK",
                        help="grade only this task (repeatable)")
    parser.add_argument("--quiet", "-q", action="store_true", help="no progress bar")
    return parser


def _bundle_main(argv: list[str]) -> int:
    from autograder.assignments import assignment_names

    parser = argparse.ArgumentParser(prog="volvis-grade bundle",
                                     description="Build the Gradescope autograder zip.")
    parser.add_argument("--assignment", "-a", required=True, choices=assignment_names())
    parser.add_argument("-o", "--output", type=Path, default=Path("autograder.zip"))
    args = parser.parse_args(argv)
    from autograder import bundle

    path = bundle.build(args.assignment, args.output)
    print(path)
    return 0


def _list_main(argv: list[str]) -> int:
    from autograder.assignments import assignment_names, get_assignment

    argparse.ArgumentParser(prog="volvis-grade list",
                            description="List assignments and tasks.").parse_args(argv)
    for name in assignment_names():
        a = get_assignment(name)
        print(f"{name}  ({a.title}; {a.max_score:g} points)")
        for t in a.tasks:
            n_hidden = sum(c.hidden for c in t.cases)
            print(f"  {t.signature:55s} {t.points:g} pt, {len(t.cases) - n_hidden} visible + "
                  f"{n_hidden} hidden cases")
    return 0


def grade_main(argv: list[str] | None = None) -> int:
    """Entry point of ``volvis-grade``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "bundle":
        return _bundle_main(argv[1:])
    if argv and argv[0] == "list":
        return _list_main(argv[1:])
    parser = _grade_parser()
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error("--jobs must be at least 1")
    if args.time_limit is not None and not args.time_limit > 0:
        parser.error("--time-limit must be positive")

    from autograder import report
    from autograder.assignments import get_assignment
    from autograder.grade import SubmissionResult, grade_submissions

    assignment = get_assignment(args.assignment)
    if args.task:
        unknown = [t for t in args.task if t not in assignment.task_names()]
        if unknown:
            parser.error(f"unknown task(s) {', '.join(unknown)} for {args.assignment}; "
                         f"choose from {', '.join(assignment.task_names())}")
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    paths = list(args.submissions)
    try:
        results = grade_submissions(paths, assignment, jobs=args.jobs, mode=args.mode,
                                    time_limit=args.time_limit, tasks=args.task,
                                    progress=not args.quiet)
    except Exception as exc:  # noqa: BLE001 - every submission still gets a results.json
        results = [SubmissionResult(name=p.stem, assignment=assignment.name, tasks=[],
                                    path=str(p), error=f"the grader failed: "
                                                       f"{type(exc).__name__}: {exc}")
                   for p in paths]
    # Reports are written only now, after every sandbox is gone.
    stems = report.unique_stems(paths)
    for stem, result in zip(stems, results):
        report.write_reports(result, out / stem)
    report.write_summary(results, out / "summary.csv", names=stems)
    if not args.quiet:
        total = time.perf_counter() - started
        print(f"graded {len(results)} submission(s) of {assignment.name} in {total:.1f} s; "
              f"results in {out}", file=sys.stderr)
    return 0


def release_main(argv: list[str] | None = None) -> int:
    """Entry point of ``volvis-release`` (see :mod:`autograder.release`)."""
    from autograder import release

    return release.main(sys.argv[1:] if argv is None else list(argv))
