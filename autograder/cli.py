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
import sys
from pathlib import Path

from autograder.options import grading_request
from autograder.options import secret_arguments as _secret_arguments

__all__ = ["grade_main", "release_main"]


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
