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
import time
from pathlib import Path

__all__ = ["grade_main", "release_main"]


def _grade_parser() -> argparse.ArgumentParser:
    from autograder.assignments import assignment_names

    parser = argparse.ArgumentParser(
        prog="volvis-grade",
        description="Grade student submissions (.ipynb or .py) of a volvis assignment in "
                    "sandboxed processes. Subcommands: 'bundle' (Gradescope zip), 'list', "
                    "'secret init PATH' (a new course secret).")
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
    _secret_arguments(parser)
    parser.add_argument("--identity", action="append", default=None, metavar="ID",
                        help="whose variant of the hidden cases a submission gets (once per "
                             "submission, in order; default: the file stem)")
    return parser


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

    if args.visible_only:
        return None
    key = secret.load(args.secret) if args.secret is not None else secret.from_environment()
    if key is None:
        raise secret.SecretError(
            f"no course secret: the hidden cases are generated from it. Pass --secret FILE "
            f"or set {secret.FILE_VARIABLE} (or {secret.VALUE_VARIABLE}); create one with "
            f"'volvis-grade secret init PATH'; or pass --visible-only to grade the visible "
            f"cases only")
    _warn_if_in_repository(key)
    return key


def _annotate(results_path: Path, result) -> None:
    """Add how the grading ran to a written ``results.json``: sandbox, hidden cases, notices."""
    import json

    data = json.loads(results_path.read_text(encoding="utf-8"))
    extra = data.setdefault("extra_data", {})
    extra.update(sandbox_mode=result.sandbox_mode,
                 hidden_cases="graded" if result.hidden else "not graded (no course secret)",
                 identity=result.identity)
    lines = [*result.notices, data.get("output", ""),
             f"sandbox: {result.sandbox_mode or 'none'}"]
    data["output"] = "\n".join(line for line in lines if line)
    tmp = results_path.with_name(results_path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    os.replace(tmp, results_path)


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


def grade_main(argv: list[str] | None = None) -> int:
    """Entry point of ``volvis-grade``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "bundle":
        return _bundle_main(argv[1:])
    if argv and argv[0] == "list":
        return _list_main(argv[1:])
    if argv and argv[0] == "secret":
        return _secret_main(argv[1:])
    parser = _grade_parser()
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error("--jobs must be at least 1")
    if args.time_limit is not None and not args.time_limit > 0:
        parser.error("--time-limit must be positive")

    from autograder import report, secret
    from autograder.assignments import get_assignment
    from autograder.grade import (GradingRefused, SubmissionResult, VISIBLE_ONLY_NOTICE,
                                  check_sandbox, grade_submissions)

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
    try:
        key = _course_secret(args)
        mode = check_sandbox(args.mode, hidden=key is not None,
                             allow_weak_sandbox=args.allow_weak_sandbox)
    except (secret.SecretError, GradingRefused, RuntimeError) as exc:
        return _error(str(exc))
    print(f"volvis-grade: sandbox: {mode}", file=sys.stderr)
    if key is None:
        print(f"volvis-grade: WARNING: {VISIBLE_ONLY_NOTICE}", file=sys.stderr)
    else:
        print(f"volvis-grade: hidden cases: a variant per student from the course secret "
              f"{key.fingerprint} ({key.source})", file=sys.stderr)
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    try:
        results = grade_submissions(paths, assignment, jobs=args.jobs, mode=mode,
                                    time_limit=args.time_limit, tasks=args.task,
                                    progress=not args.quiet, secret=key,
                                    identities=args.identity,
                                    allow_weak_sandbox=args.allow_weak_sandbox)
    except GradingRefused as exc:
        return _error(str(exc))
    except Exception as exc:  # noqa: BLE001 - every submission still gets a results.json
        results = [SubmissionResult(name=p.stem, assignment=assignment.name, tasks=[],
                                    path=str(p), error=f"the grader failed: "
                                                       f"{type(exc).__name__}: {exc}",
                                    sandbox_mode=mode, hidden=key is not None,
                                    notices=[] if key is not None else [VISIBLE_ONLY_NOTICE])
                   for p in paths]
    # Reports are written only now, after every sandbox is gone.
    stems = report.unique_stems(paths)
    for stem, result in zip(stems, results):
        _annotate(report.write_reports(result, out / stem), result)
    report.write_summary(results, out / "summary.csv", names=stems)
    if not args.quiet:
        total = time.perf_counter() - started
        print(f"graded {len(results)} submission(s) of {assignment.name} in {total:.1f} s; "
              f"results in {out}", file=sys.stderr)
    if key is None:
        print(f"volvis-grade: WARNING: {VISIBLE_ONLY_NOTICE}", file=sys.stderr)
    return 0


def release_main(argv: list[str] | None = None) -> int:
    """Entry point of ``volvis-release`` (see :mod:`autograder.release`)."""
    from autograder import release

    return release.main(sys.argv[1:] if argv is None else list(argv))


if __name__ == "__main__":
    sys.exit(grade_main())
