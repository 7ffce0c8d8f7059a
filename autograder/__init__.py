"""volvis autograder: grades students' implementations against volvis_ref.

In a notebook::

    from autograder import check
    check("trilinear", trilinear)

runs the task's visible cases on ``trilinear`` in a sandboxed child process
and shows a table of the cases (result, error, tolerance, hint), the inputs
and first difference of the failing ones, and, for one failing case, a
picture of the student's output beside the reference.
``check("trilinear", trilinear, case="random inside")`` runs that one visible
case (the line each failing case's details end with). From a
script, :func:`grade` grades a file or a function; ``volvis-grade`` grades a
class (see :mod:`autograder.cli`). The security model is in
:mod:`autograder.sandbox`.
"""

from __future__ import annotations

__all__ = ["check", "grade"]


def _in_notebook() -> bool:
    try:
        from IPython import get_ipython
    except ImportError:
        return False
    shell = get_ipython()
    return shell is not None and getattr(shell, "kernel", None) is not None


def _only_case(spec, name):
    """``spec`` with one visible case, ``name``, and its hidden cases.

    ``grade_task(hidden=False)`` runs the visible cases only, so only ``name``
    runs; it gives each case ``points / len(cases)``, so the other visible
    cases left out change that share: :func:`check` sets each case's points
    back to its share of the whole task.
    """
    import dataclasses

    visible = [c for c in spec.cases if not c.hidden]
    chosen = [c for c in visible if c.name == name]
    if not chosen:
        names = ", ".join(repr(c.name) for c in visible)
        raise ValueError(f"check({spec.name!r}, fn, case={name!r}): {spec.name!r} has no "
                         f"visible case {name!r}; its visible cases are {names}")
    return dataclasses.replace(spec, cases=chosen + [c for c in spec.cases if c.hidden])


def check(task: str, fn, *, show: bool = True, mode: str = "auto",
          time_limit: float | None = None, case: str | None = None):
    """Run the visible cases of ``task`` on ``fn`` and show the results.

    Parameters
    ----------
    task : str
        Task name, e.g. ``"trilinear"`` (names are unique across assignments).
    fn : callable
        The student's function. Its source (and the source of the helper
        functions, imports and constants it uses from its module or notebook)
        is sent to a fresh sandboxed process; ``fn`` itself is never called
        in the notebook's process.
    show : bool
        Display the table (HTML in Jupyter, text elsewhere) and return None;
        with ``show=False`` nothing is shown and the
        :class:`~autograder.grade.TaskResult` is returned.
    mode : {"auto", "bwrap", "rlimits"}
        Sandbox mode (see :mod:`autograder.sandbox`).
    time_limit : float, optional
        Overrides the task's time limit (seconds).
    case : str, optional
        Run only the visible case of this name (the feedback's
        ``check("task", fn, case="...")`` line); a name that is not one of the
        task's visible cases raises ``ValueError`` listing them. The case keeps
        the points it is worth in the whole task.
    """
    from autograder.assignments import get_task
    from autograder.grade import grade_task
    from autograder.submission import from_function

    assignment, spec = get_task(task)
    per_case = spec.points / len(spec.cases)
    if case is not None:
        if not isinstance(case, str):
            raise TypeError(f"check({task!r}, fn, case=...): case must be a case name (str), "
                            f"got {type(case).__name__}")
        spec = _only_case(spec, case)
    try:
        submission = from_function(fn, task=spec.name)
    except TypeError as exc:
        raise TypeError(f"check({task!r}, fn): {exc}") from None
    result = grade_task(spec, assignment, submission, hidden=False, mode=mode,
                               time_limit=time_limit)
    for c in result.cases:  # each case is worth its share of the whole task
        c.points = per_case
        c.score = per_case if c.passed else 0.0
    if not show:
        return result
    from autograder import report

    text = report.task_text(result)
    if _in_notebook():
        from IPython.display import display

        display({"text/plain": text, "text/html": report.task_html(result, figures=True)},
                raw=True)
    else:
        print(text)
    return None


def __getattr__(name: str):
    # ``autograder.grade`` is the module autograder/grade.py, which is callable:
    # ``autograder.grade("alice.ipynb", "interpolation")`` calls
    # :func:`autograder.grade.grade`.
    if name == "grade":
        import importlib

        return importlib.import_module("autograder.grade")
    raise AttributeError(f"module 'autograder' has no attribute {name!r}")
