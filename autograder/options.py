"""The options of ``volvis-grade``, parsed once for the command line and the Gradescope bundle.

Both :mod:`autograder.cli` and :mod:`autograder.bundle` sit on top of this
module and of :func:`autograder.classroom.grade_to_directory`, so the bundle
grades with exactly the options (and the code path) of the command line
without importing it.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

__all__ = ["grade_parser", "secret_arguments", "grading_request"]


def grade_parser() -> argparse.ArgumentParser:
    from autograder.assignments import assignment_names

    parser = argparse.ArgumentParser(
        prog="volvis-grade",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Grade student submissions (.ipynb or .py) of a volvis assignment in "
                    "sandboxed processes.\n\nThe output folder DIR is a class record: "
                    "grading merges by student, so regrading one student with the same "
                    "--out updates\nthat student and keeps the others. DIR holds "
                    "<stem>/results.json (Gradescope), <stem>/feedback.md and .html,\n"
                    "class.json (the record), summary.csv (with a status column:\n"
                    + " / ".join(_statuses()) + "),\nindex.html (histogram, pass rate per "
                    "task, slowest submissions, links to every feedback page) and\n"
                    "similarity.html/.csv (pairs of alike code per task, flagged for a "
                    "person to look at).",
        epilog=_SUBCOMMANDS)
    parser.add_argument("submissions", nargs="+", type=Path, metavar="SUBMISSION",
                        help="student files (.ipynb or .py)")
    parser.add_argument("--assignment", "-a", required=True, choices=assignment_names(),
                        help="which assignment to grade")
    parser.add_argument("--out", "-o", required=True, type=Path, metavar="DIR",
                        help="the class folder: DIR/<submission>/results.json, feedback.md/.html; "
                             "DIR/class.json, summary.csv, index.html, similarity.html "
                             "(merged by student)")
    parser.add_argument("--jobs", "-j", type=int, default=max(1, min(4, os.cpu_count() or 1)),
                        help="sandboxes run at the same time (default: cores, at most 4)")
    parser.add_argument("--mode", choices=("auto", "bwrap", "rlimits"), default="auto",
                        help="sandbox mode (default: bwrap where available)")
    parser.add_argument("--time-limit", type=float, default=None, metavar="SECONDS",
                        help="override every task's time limit")
    parser.add_argument("--task", action="append", default=None, metavar="TASK",
                        help="grade only this task (repeatable)")
    parser.add_argument("--quiet", "-q", action="store_true", help="no progress bar")
    secret_arguments(parser)
    parser.add_argument("--identity", action="append", default=None, metavar="ID",
                        help="whose variant of the hidden cases a submission gets (once per "
                             "submission, in order; default: the roster's student_id, else the "
                             "file stem)")
    parser.add_argument("--roster", type=Path, default=None, metavar="CSV",
                        help="columns submission (file stem or name), student_id, name, email "
                             "[, section, canvas_id, sis_login_id]: who each submission is; "
                             "unknown submissions are flagged, duplicate ids are an error")
    parser.add_argument("--overrides", type=Path, default=None, metavar="CSV",
                        help="manual adjustments, columns submission or student_id, task "
                             "(optional), points (sets) or delta (adds), reason; they replace "
                             "the class's stored adjustments and are shown to the student")
    parser.add_argument("--similarity-threshold", type=float, default=None, metavar="X",
                        help="flag pairs of submissions whose code for a task has at least this "
                             "Jaccard similarity (0..1, default 0.8)")
    parser.add_argument("--starter", type=Path, default=None, metavar="FILE",
                        help="the starter notebook or script whose code the similarity report "
                             "leaves out (default: the lesson's student notebook, if found)")
    return parser


def _statuses() -> tuple[str, ...]:
    from autograder.classroom import STATUSES

    return STATUSES


_SUBCOMMANDS = """subcommands:
  volvis-grade bundle --assignment NAME -o autograder.zip [--secret FILE]
      the Gradescope autograder zip (it carries the course secret)
  volvis-grade list
      the assignments, their tasks and cases
  volvis-grade secret init PATH
      write a new course secret (mode 0600; never overwrites)
  volvis-grade export --out DIR --format canvas|moodle -o FILE [--column NAME]
      the class's scores as a gradebook CSV: Canvas (Student, ID, SIS User ID,
      SIS Login ID, Section, the assignment; a Points Possible row) or Moodle
      (ID number, Email address, the grade column)
  volvis-grade adjust --out DIR --overrides CSV
      apply manual adjustments to a graded class without regrading
"""


def secret_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--secret", type=Path, default=None, metavar="FILE",
                       help="the course secret the hidden cases are generated from (default: "
                            "$VOLVIS_COURSE_SECRET_FILE, else $VOLVIS_COURSE_SECRET)")
    group.add_argument("--visible-only", action="store_true",
                       help="grade the visible cases only (no secret needed)")
    parser.add_argument("--allow-weak-sandbox", action="store_true",
                        help="grade hidden cases even where only the weak 'rlimits' sandbox "
                             "exists (a submission could then read the course secret)")


def grading_request(argv: list[str]) -> tuple[list[Path], str, Path, dict]:
    """``volvis-grade`` arguments as ``(paths, assignment, out, options)`` for
    :func:`autograder.classroom.grade_to_directory` (raises SystemExit on a usage error)."""
    from autograder.assignments import get_assignment
    from autograder.classroom import DEFAULT_THRESHOLD

    parser = grade_parser()
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error("--jobs must be at least 1")
    if args.time_limit is not None and not args.time_limit > 0:
        parser.error("--time-limit must be positive")
    threshold = DEFAULT_THRESHOLD if args.similarity_threshold is None \
        else args.similarity_threshold
    if not 0 <= threshold <= 1:
        parser.error("--similarity-threshold must be between 0 and 1")
    assignment = get_assignment(args.assignment)
    if args.task:
        unknown = [t for t in args.task if t not in assignment.task_names()]
        if unknown:
            parser.error(f"unknown task(s) {', '.join(unknown)} for {args.assignment}; "
                         f"choose from {', '.join(assignment.task_names())}")
    paths = list(args.submissions)
    if args.identity is not None and len(args.identity) != len(paths):
        parser.error(f"--identity must be given once per submission ({len(paths)}), "
                     f"got {len(args.identity)}")
    options = dict(visible_only=args.visible_only, allow_weak_sandbox=args.allow_weak_sandbox,
                   mode=args.mode, jobs=args.jobs, time_limit=args.time_limit, tasks=args.task,
                   identities=args.identity, roster=args.roster, overrides=args.overrides,
                   similarity_threshold=threshold, starter=args.starter,
                   progress=not args.quiet, quiet=args.quiet)
    if args.secret is not None:
        options["secret"] = args.secret
    return paths, args.assignment, args.out, options
