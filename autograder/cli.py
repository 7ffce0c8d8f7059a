"""Command-line tools: ``volvis-grade`` and ``volvis-release``.

``volvis-grade SUBMISSION... --assignment NAME --out DIR [--secret FILE] [--jobs N]``
    grades every submission (``.ipynb`` or ``.py``) and writes
    ``DIR/<stem>/results.json`` (Gradescope's format), ``feedback.md``,
    ``feedback.html`` and ``DIR/summary.csv``. Exit status 0 when grading ran,
    however the students did; 2 for a usage error or a refusal (below).
``volvis-grade secret init PATH``
    writes a new course secret (32 random bytes, hex, mode 0600); never
    overwrites one.
``volvis-grade bundle --assignment NAME -o autograder.zip [--secret FILE]``
    builds the Gradescope autograder zip (:func:`autograder.bundle.build`),
    which carries the course secret.
``volvis-grade list``
    lists the assignments and their tasks, with their visible and hidden cases.
``volvis-grade export --out DIR --format canvas|moodle -o FILE``
    the class's scores (``DIR/class.json``) as a gradebook CSV to import.
``volvis-grade adjust --out DIR --overrides FILE``
    applies (or replaces) manual adjustments without regrading.

Grading merges into ``DIR`` by student (:mod:`autograder.classroom`):
regrading one student with the same ``--out`` updates that student and keeps
every other one in ``DIR/class.json``, ``summary.csv`` (with a ``status``
column), the class page ``index.html`` and ``similarity.html``/``.csv``.
``--roster FILE`` maps submissions to students (their ``student_id`` chooses
the hidden variant); ``--overrides FILE`` adds manual adjustments.
``volvis-release ...``
    instructor notebook -> student notebook (:func:`autograder.release.main`).

The hidden cases are generated per student from the course secret
(:mod:`autograder.secret`): ``--secret FILE``, else ``$VOLVIS_COURSE_SECRET_FILE``,
else ``$VOLVIS_COURSE_SECRET``. Each submission gets the variant of its
identity: its file stem, or ``--identity`` (once per submission, in order; the
Gradescope bundle passes the student's Gradescope id). Without a secret
``volvis-grade`` refuses to run (a forgotten secret would otherwise hand out
scores that silently ignore the hidden cases) unless ``--visible-only`` says
that the visible cases are all that is wanted; then the output, and every
``results.json``, says so. Every run says which sandbox it used (stderr,
``extra_data.sandbox_mode`` and the ``output`` of ``results.json``); hidden
cases in the weak ``rlimits`` sandbox need ``--allow-weak-sandbox``.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

__all__ = ["grade_main", "release_main"]


def _grade_parser() -> argparse.ArgumentParser:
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
    _secret_arguments(parser)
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


def _secret_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--secret", type=Path, default=None, metavar="FILE",
                       help="the course secret the hidden cases are generated from (default: "
                            "$VOLVIS_COURSE_SECRET_FILE, else $VOLVIS_COURSE_SECRET)")
    group.add_argument("--visible-only", action="store_true",
                       help="grade the visible cases only (no secret needed)")
    parser.add_argument("--allow-weak-sandbox", action="store_true",
                        help="grade hidden cases even where only the weak 'rlimits' sandbox "
                             "exists (a submission could then read the course secret)")


def _error(message: str) -> int:
    print(f"volvis-grade: error: {message}", file=sys.stderr)
    return 2


def _warn_if_in_repository(key) -> None:
    from autograder import secret

    if key is not None and key.path is not None:
        repo = secret.inside_repository(key.path)
        if repo is not None:
            print(f"volvis-grade: warning: the course secret is inside the git work tree "
                  f"{repo}; keep it out of every repository students can see", file=sys.stderr)


def _course_secret(args):
    """The secret the options ask for; None with --visible-only. Raises SecretError."""
    from autograder import secret

    from autograder.classroom import course_secret

    key = course_secret(secret.FROM_ENVIRONMENT if args.secret is None else args.secret,
                        visible_only=args.visible_only)
    _warn_if_in_repository(key)
    return key


def _secret_main(argv: list[str]) -> int:
    from autograder import secret

    parser = argparse.ArgumentParser(prog="volvis-grade secret",
                                     description="Manage the course secret of the hidden cases.")
    commands = parser.add_subparsers(dest="command", required=True)
    init = commands.add_parser("init", help="write a new secret (mode 0600); never overwrites")
    init.add_argument("path", type=Path, metavar="PATH")
    args = parser.parse_args(argv)
    try:
        path = secret.create(args.path)
    except (secret.SecretError, OSError) as exc:
        return _error(str(exc))
    key = secret.load(path)
    print(f"wrote a new course secret to {path} (mode 0600, fingerprint {key.fingerprint}); "
          f"keep it outside the repository and pass it with --secret to volvis-grade and to "
          f"volvis-grade bundle")
    _warn_if_in_repository(key)
    return 0


def _bundle_main(argv: list[str]) -> int:
    from autograder.assignments import assignment_names

    parser = argparse.ArgumentParser(prog="volvis-grade bundle",
                                     description="Build the Gradescope autograder zip.")
    parser.add_argument("--assignment", "-a", required=True, choices=assignment_names())
    parser.add_argument("-o", "--output", type=Path, default=Path("autograder.zip"))
    _secret_arguments(parser)
    args = parser.parse_args(argv)
    from autograder import bundle, secret

    try:
        key = _course_secret(args)
    except secret.SecretError as exc:
        return _error(str(exc))
    path = bundle.build(args.assignment, args.output, secret=key,
                        visible_only=args.visible_only,
                        allow_weak_sandbox=args.allow_weak_sandbox)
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
    print("(hidden cases are generated per student from the course secret at grade time)")
    return 0


def _export_main(argv: list[str]) -> int:
    from autograder import classroom

    parser = argparse.ArgumentParser(
        prog="volvis-grade export",
        description="Write a graded class's scores (DIR/class.json) as a gradebook CSV. "
                    "canvas: Student, ID, SIS User ID, SIS Login ID, Section, the assignment "
                    "column, and a 'Points Possible' row (from the roster's name, canvas_id, "
                    "student_id, sis_login_id, section). moodle: ID number, Email address and "
                    "the grade column (map 'Email address' or 'ID number' to the user when "
                    "importing).")
    parser.add_argument("--out", required=True, type=Path, metavar="DIR",
                        help="the folder volvis-grade wrote")
    parser.add_argument("--format", required=True, choices=("canvas", "moodle"))
    parser.add_argument("-o", "--output", required=True, type=Path, metavar="FILE")
    parser.add_argument("--column", default=None, metavar="NAME",
                        help="the gradebook column (default: the assignment's title); in "
                             "Canvas, use the existing assignment's column name to fill it")
    args = parser.parse_args(argv)
    try:
        path, warnings = classroom.export_gradebook(args.out, args.format, args.output,
                                                    column=args.column)
    except classroom.ClassroomError as exc:
        return _error(str(exc))
    for w in warnings:
        print(f"volvis-grade: warning: {w}", file=sys.stderr)
    print(path)
    return 0


def _adjust_main(argv: list[str]) -> int:
    from autograder import classroom

    parser = argparse.ArgumentParser(
        prog="volvis-grade adjust",
        description="Apply manual adjustments (an overrides CSV) to a graded class without "
                    "regrading; they replace the stored ones (an empty file removes them).")
    parser.add_argument("--out", required=True, type=Path, metavar="DIR")
    parser.add_argument("--overrides", required=True, type=Path, metavar="CSV")
    parser.add_argument("--similarity-threshold", type=float,
                        default=classroom.DEFAULT_THRESHOLD, metavar="X")
    args = parser.parse_args(argv)
    try:
        record = classroom.load_class(args.out)
        if record is None:
            return _error(f"{args.out} has no class record ({classroom.CLASS_FILE})")
        classroom.update_class(args.out, record["assignment"],
                               overrides=classroom.read_overrides(args.overrides),
                               threshold=args.similarity_threshold)
    except (classroom.ClassroomError, ValueError) as exc:
        return _error(str(exc))
    print(args.out / "index.html")
    return 0


def grading_request(argv: list[str]) -> tuple[list[Path], str, Path, dict]:
    """``volvis-grade`` arguments as ``(paths, assignment, out, options)`` for
    :func:`autograder.classroom.grade_to_directory` (raises SystemExit on a usage error)."""
    from autograder.assignments import get_assignment
    from autograder.classroom import DEFAULT_THRESHOLD

    parser = _grade_parser()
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


def grade_main(argv: list[str] | None = None) -> int:
    """Entry point of ``volvis-grade``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    subcommands = {"bundle": _bundle_main, "list": _list_main, "secret": _secret_main,
                   "export": _export_main, "adjust": _adjust_main}
    if argv and argv[0] in subcommands:
        return subcommands[argv[0]](argv[1:])
    paths, assignment, out, options = grading_request(argv)

    from autograder import classroom, secret
    from autograder.grade import GradingRefused

    try:
        if not options.get("visible_only"):
            # the course secret, checked (and warned about) before anything is graded
            key = classroom.course_secret(options.get("secret", secret.FROM_ENVIRONMENT))
            _warn_if_in_repository(key)
            options["secret"] = key
        classroom.grade_to_directory(paths, assignment, out, **options)
    except (secret.SecretError, GradingRefused, classroom.ClassroomError, RuntimeError) as exc:
        return _error(str(exc))
    return 0


def release_main(argv: list[str] | None = None) -> int:
    """Entry point of ``volvis-release`` (see :mod:`autograder.release`)."""
    from autograder import release

    return release.main(sys.argv[1:] if argv is None else list(argv))


if __name__ == "__main__":
    sys.exit(grade_main())
