"""What a failing case was about, in the task's own terms: inputs, differences, pictures.

:mod:`autograder.report` calls :func:`explain_case` for a failing *visible*
case and shows what it returns: the case's inputs (small ones in full, large
ones summarised), the expected value beside the student's (marching-squares
and marching-cubes case indices decoded into corner signs, booleans as
``True``/``False``, vertex coordinates as rows), the first element outside
the tolerance and how many differ, and a one-line reproducer
``check("task", fn, case="...")``. :func:`figure_png` draws one picture per
comparator kind (polylines over the grid, meshes side by side, images with a
difference map, transforms as moved point clouds, other arrays as values).

Everything returned here is plain text built from numbers and names; it
still reaches a page only through report.py's escaping functions. The
student's value is untrusted: it is only read when its type is exactly a
NumPy array, a Python number or a list/tuple of those (as in
:mod:`autograder.compare`), and every description is wrapped so that a value
it cannot describe gives no description, never an exception. Hidden cases
are never described here: their inputs exist only at grade time and their
expected values must not reach a student.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from autograder import compare

__all__ = ["Explanation", "explain_case", "kind_of", "case_inputs", "summarise",
           "first_difference", "error_text", "reproducer", "decode_case_index", "figure_png"]

#: What the error column says when only the message can say what failed.
SEE_MESSAGE = "see message"
#: Arrays with at most this many elements are shown in full.
SMALL = 16
#: Rows of an (n, 2|3) array shown in full.
SMALL_ROWS = 8

# Corner order of the case indices (bit k = corner k >= level).
MS_CORNERS = ("(i, j)", "(i+1, j)", "(i+1, j+1)", "(i, j+1)")
MC_CORNERS = ("(0,0,0)", "(1,0,0)", "(1,1,0)", "(0,1,0)",
              "(0,0,1)", "(1,0,1)", "(1,1,1)", "(0,1,1)")


@dataclass
class Explanation:
    """Labelled lines about one failing case (raw text: escape it where it is shown)."""

    inputs: list[tuple[str, str]] = field(default_factory=list)
    expected: str = ""
    got: str = ""
    difference: str = ""
    reproducer: str = ""


# --------------------------------------------------------------------------- untrusted values


def _is_number(v: Any) -> bool:
    return type(v) in (bool, int, float) or (isinstance(v, np.generic)
                                              and np.asarray(v).dtype.kind in "biuf")


def _array(v: Any) -> np.ndarray | None:
    """``v`` as an array when it is exactly an ndarray (numeric) or a number, else None."""
    if type(v) is np.ndarray and v.dtype.kind in "biuf":
        return v
    if _is_number(v):
        return np.asarray(v)
    return None


def _seq(v: Any) -> list | None:
    return list(v) if type(v) in (list, tuple) else None


def reference(expected: Any) -> Any:
    """The trusted expected value in plain terms: a volvis_ref ``Polylines`` as a list of
    (n, 2|3) arrays, a ``Mesh`` as a ``(vertices, faces)`` tuple, anything else as it is."""
    try:
        from volvis_ref.mesh import Mesh, Polylines
    except Exception:  # noqa: BLE001
        return expected
    if isinstance(expected, Polylines):
        return [np.asarray(line) for line in expected]
    if isinstance(expected, Mesh):
        return (np.asarray(expected.vertices), np.asarray(expected.faces))
    return expected


# --------------------------------------------------------------------------- kinds


def _comparator_name(task) -> str:
    cmp = getattr(task, "compare", None)
    return type(cmp).__name__ if cmp is not None else ""


def _tuple_comparators(task) -> list | None:
    """The item comparators of a :func:`~autograder.assignments.tuple_of` comparator."""
    cmp = getattr(task, "compare", None)
    for cell in getattr(cmp, "__closure__", None) or ():
        contents = cell.cell_contents
        if type(contents) is tuple and contents and all(callable(c) for c in contents):
            return list(contents)
    return None


def kind_of(expected: Any, student: Any = None, task=None) -> str:
    """``"polylines"``, ``"mesh"``, ``"image"``, ``"transform"``, ``"case_index"`` or ``"array"``.

    Found from the task's comparator when it is known, else from the expected value.
    """
    expected = reference(expected)
    name = _comparator_name(task)
    tname = getattr(task, "name", "") or ""
    if name.startswith("Polyline"):
        return "polylines"
    if name.startswith("Mesh"):
        return "mesh"
    if name.startswith("Image"):
        return "image"
    if name.startswith("Transform"):
        return "transform"
    if tname.endswith("case_index"):
        return "case_index"
    if type(expected) in (list, tuple) and expected and all(
            isinstance(p, np.ndarray) and p.ndim == 2 and p.shape[1] == 2 for p in expected):
        return "polylines"
    if type(expected) is tuple and len(expected) == 2 and all(
            isinstance(p, np.ndarray) and p.ndim == 2 and p.shape[1] == 3 for p in expected) \
            and expected[1].dtype.kind in "iu":
        return "mesh"
    if isinstance(expected, np.ndarray):
        if expected.shape == (4, 4) and expected.dtype.kind == "f" and \
                np.allclose(expected[3], [0, 0, 0, 1]):
            return "transform"
        if expected.ndim == 3 and expected.shape[2] in (3, 4) and expected.dtype.kind == "f":
            return "image"
    return "array"


def _corners(task_name: str) -> tuple[str, ...]:
    return MC_CORNERS if task_name.startswith("mc") else MS_CORNERS


def decode_case_index(value: int, task_name: str = "ms_case_index") -> str:
    """``5 = corners 0 (i, j), 2 (i+1, j+1) >= level`` (bit k = corner k >= level)."""
    corners = _corners(task_name)
    value = int(value)
    on = [f"{k} {corners[k]}" for k in range(len(corners)) if value >> k & 1]
    if not on:
        return f"{value} = no corner >= level"
    if len(on) == len(corners):
        return f"{value} = every corner >= level"
    return f"{value} = corner{'s' if len(on) > 1 else ''} {', '.join(on)} >= level"


# --------------------------------------------------------------------------- inputs


def case_spec(task_name: str, case_name: str):
    """``(Task, Case)`` of a *visible* case, or None (hidden, unknown or no such task)."""
    try:
        from autograder.assignments import get_task

        _, task = get_task(task_name)
    except Exception:  # noqa: BLE001 - an unknown task has no inputs to show
        return None
    for c in task.cases:
        if c.name == case_name and not c.hidden:
            return task, c
    return None


def case_inputs(task_name: str, case_name: str) -> list[tuple[str, Any]] | None:
    """The arguments of a visible case in call order, as ``(name, value)``; None otherwise."""
    spec = case_spec(task_name, case_name)
    if spec is None:
        return None
    task, c = spec
    try:
        inputs = c.build()
        return list(zip(task.args, task.arguments(inputs)))
    except Exception:  # noqa: BLE001
        return None


def _num(x: Any) -> str:
    if isinstance(x, (bool, np.bool_)):
        return str(bool(x))
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    return compare._g(x, 6, nan="NaN")


def _row(a: np.ndarray) -> str:
    return "(" + ", ".join(_num(v) for v in a) + ")"


def summarise(value: Any, *, full: int = SMALL) -> str:
    """A value in words: small arrays in full, large ones as shape, dtype, min/max, NaN count."""
    try:
        return _summarise(value, full)
    except Exception:  # noqa: BLE001 - a description is a bonus
        return f"a {type(value).__name__}"


def _summarise(value: Any, full: int) -> str:
    if value is None:
        return "nothing (None)"
    if _is_number(value):
        return _num(value)
    items = _seq(value)
    if items is not None:
        kind = "tuple" if type(value) is tuple else "list"
        if not items:
            return f"an empty {kind}"
        if all(_is_number(v) for v in items) and len(items) <= full:
            return "(" + ", ".join(_num(v) for v in items) + ")"
        inner = [_summarise(v, full) for v in items[:3]]
        more = f", ... ({len(items) - 3} more)" if len(items) > 3 else ""
        return f"a {kind} of {len(items)}: " + "; ".join(inner) + more
    a = _array(value)
    if a is None:
        return f"a {type(value).__name__}"
    if a.ndim == 0:
        return _num(a[()])
    if a.dtype.kind == "b":
        if a.size <= full:
            return f"{a.dtype} {a.shape}: " + _nested(a)
        return (f"bool array of shape {a.shape}: {int(a.sum())} True, "
                f"{int(a.size - a.sum())} False")
    if a.size <= full or (a.ndim == 2 and a.shape[1] <= 4 and a.shape[0] <= SMALL_ROWS):
        return f"{a.dtype} {a.shape}: " + _nested(a)
    f = a.astype(np.float64)
    finite = f[np.isfinite(f)]
    text = f"{a.dtype} array of shape {a.shape}"
    if finite.size:
        text += f", min {_num(finite.min())}, max {_num(finite.max())}"
    nans = int(np.isnan(f).sum())
    text += f", {nans} NaN" if nans else ", no NaN"
    return text


def _nested(a: np.ndarray) -> str:
    if a.ndim == 1:
        return "[" + ", ".join(_num(v) for v in a) + "]"
    return "[" + ", ".join(_nested(r) for r in a) + "]"


# --------------------------------------------------------------------------- differences


def _tolerances(cmp) -> tuple[float, float, bool]:
    rtol = float(getattr(cmp, "rtol", 0.0) or 0.0)
    atol = float(getattr(cmp, "atol", 0.0) or 0.0)
    return rtol, atol, bool(getattr(cmp, "equal_nan", True))


def _show(v: Any, kind: str, task_name: str, a: np.ndarray | None = None) -> str:
    if kind == "case_index" and isinstance(v, (int, np.integer, float, np.floating)) \
            and float(v) == int(v) and 0 <= int(v) < 256:
        return decode_case_index(int(v), task_name)
    if a is not None and a.dtype.kind == "b":
        return str(bool(v))
    return _num(v)


def first_difference(student: Any, expected: Any, *, task=None, cmp=None) -> str:
    """Where ``student`` first differs from ``expected``, and how many elements differ.

    "" when nothing can be located (not an array, or no element differs).
    """
    try:
        return _first_difference(student, expected, task, cmp)
    except Exception:  # noqa: BLE001
        return ""


def _first_difference(student, expected, task, cmp) -> str:
    task_name = getattr(task, "name", "") or ""
    if cmp is None and task is not None:
        cmp = task.compare
    if type(expected) is tuple and type(student) is tuple and len(student) == len(expected):
        cmps = _tuple_comparators(task) or [None] * len(expected)
        for k, (s, e) in enumerate(zip(student, expected)):
            text = _first_difference(s, e, None, cmps[k] if k < len(cmps) else None)
            if text:
                return f"item {k}: {text}"
        return ""
    e = _array(expected)
    s = _array(student)
    if e is None:
        return ""
    if s is None:
        return f"got {summarise(student)}, expected an array of shape {e.shape}"
    if s.shape != e.shape:
        return f"your shape is {s.shape}, the expected shape is {e.shape}"
    kind = "case_index" if task_name.endswith("case_index") else "array"
    if e.dtype.kind in "b" or s.dtype.kind in "b":
        bad = s.astype(bool) != e.astype(bool) if s.dtype.kind in "biu" else np.ones(e.shape, bool)
        eb = e.astype(bool) if e.dtype.kind != "b" else e
    elif kind == "case_index" or (e.dtype.kind in "iu" and s.dtype.kind in "iu"):
        bad = s != e
        eb = e
    else:
        rtol, atol, equal_nan = _tolerances(cmp)
        ef, sf = e.astype(np.float64), s.astype(np.float64)
        with np.errstate(invalid="ignore", over="ignore"):
            close = np.abs(sf - ef) <= atol + rtol * np.abs(ef)
        both_nan = np.isnan(ef) & np.isnan(sf)
        close = close | (both_nan if equal_nan else False) | ((ef == sf) & ~np.isnan(ef))
        bad = ~close
        eb = e
    count = int(np.count_nonzero(bad))
    if count == 0:
        return ""
    first = tuple(int(i) for i in np.argwhere(bad)[0]) if bad.ndim else ()
    where = f"[{', '.join(map(str, first))}]" if first else ""
    total = f"{count} of {bad.size} elements differ"
    if e.ndim == 2 and e.shape[1] in (2, 3) and e.dtype.kind == "f" and kind != "case_index":
        r = first[0]
        return (f"first at row {r}: expected {_row(e[r])}, got {_row(s[r])} ({total})")
    exp_text = _show(eb[first] if first else eb[()], kind, task_name, eb)
    got_text = _show(s[first] if first else s[()], kind, task_name,
                     eb if eb.dtype.kind == "b" and s.dtype.kind in "biu" else s)
    if kind == "case_index" and e.ndim == 2 and len(first) == 2:
        where = f"[{first[0]}, {first[1]}] (the cell with corner (i, j) = ({first[0]}, {first[1]}))"
    return f"first at {where or 'the value'}: expected {exp_text}, got {got_text} ({total})"


def _nan_text(student: Any, expected: Any) -> str:
    s, e = _array(student), _array(expected)
    if s is None or e is None or s.shape != e.shape or s.dtype.kind != "f":
        return ""
    ef = e.astype(np.float64)
    bad = np.isnan(s) & ~np.isnan(ef)
    n = int(bad.sum())
    if not n:
        return ""
    return f"got NaN at {n} of {s.size} entries where numbers are expected"


def error_text(case, task=None) -> str:
    """What a failed case's error cell says when the measured error is missing, NaN or 0
    (or within the tolerance: the case failed for another reason).

    "" for a passed case or an error worth showing as a number.
    """
    if case.passed:
        return ""
    err, tol = case.error, case.tolerance
    if err is not None and isinstance(err, (int, float)) and math.isfinite(err) and err != 0 \
            and not (isinstance(tol, (int, float)) and err <= tol):
        return ""  # a measured error beyond the tolerance says what failed
    try:
        if case.visibility != "visible":
            return SEE_MESSAGE if case.student is not None else ""
        s, e = case.student, case.expected
        if type(s) is tuple and type(e) is tuple and len(s) == len(e):
            for k, (si, ei) in enumerate(zip(s, e)):
                t = _nan_text(si, ei)
                if t:
                    return f"item {k}: {t}"
        t = _nan_text(s, e)
        if t:
            return t
        sa, ea = _array(s), _array(e)
        if sa is not None and ea is not None and sa.shape != ea.shape:
            return f"shape {sa.shape}, expected {ea.shape}"
        if s is None:
            return ""
        kind = kind_of(e, s, task)
        if kind == "polylines":
            got = _pieces(s, e, task)
            if got is not None:
                return (f"{len(got[2])} expected line(s) missing, {len(got[3])} of yours "
                        f"extra")
        if kind == "mesh":
            mine = _mesh(s)
            if mine is not None:
                return f"{len(boundary_edges(mine[1]))} boundary edges (holes) in yours"
        diff = first_difference(s, e, task=task)
        if diff:
            return diff.split(" (")[-1].rstrip(")") if "differ" in diff else SEE_MESSAGE
        return SEE_MESSAGE
    except Exception:  # noqa: BLE001
        return SEE_MESSAGE


def reproducer(task_name: str, case_name: str) -> str:
    """The line that runs this one case in a notebook."""
    return f"check({task_name!r}, {task_name}, case={case_name!r})"


def explain_case(task_name: str, case) -> Explanation | None:
    """Inputs, expected vs got, first difference and reproducer of a failing visible case."""
    if case.passed or case.visibility != "visible" or case_spec(task_name, case.name) is None:
        return None
    task, _ = case_spec(task_name, case.name)
    out = Explanation(reproducer=reproducer(task_name, case.name))
    for name, value in case_inputs(task_name, case.name) or []:
        out.inputs.append((name, summarise(value)))
    if case.student is not None or case.status == "failed":
        try:
            kind = kind_of(case.expected, case.student, task)
            out.expected = _describe_result(reference(case.expected), kind, task_name)
            out.got = _describe_result(case.student, kind, task_name)
            out.difference = first_difference(case.student, case.expected, task=task)
            if kind == "polylines":
                out.difference = _polyline_difference(case.student, case.expected, task)
            elif kind == "mesh":
                out.difference = _mesh_difference(case.student, case.expected)
        except Exception:  # noqa: BLE001
            pass
    return out


def _describe_result(value: Any, kind: str, task_name: str) -> str:
    if value is None:
        return ""
    if kind == "case_index":
        a = _array(value)
        if a is not None and a.size <= 4 and a.dtype.kind in "iuf" and a.ndim >= 1:
            flat = a.reshape(-1)
            if np.all(np.isfinite(flat)) and np.all(flat == np.round(flat)) and \
                    np.all((flat >= 0) & (flat < 256)):
                values = list(dict.fromkeys(int(v) for v in flat))  # each value once
                return summarise(value) + "; " + "; ".join(
                    decode_case_index(v, task_name) for v in values)
    if kind == "polylines":
        items = _seq(value)
        if items is not None:
            pts = [p for p in items if _array(p) is not None]
            closed = sum(1 for p in pts if p.ndim == 2 and len(p) > 2 and
                         np.array_equal(p[0], p[-1]))
            return (f"{len(items)} polyline{'s' if len(items) != 1 else ''} "
                    f"({closed} closed, {len(pts) - closed} open; "
                    f"{sum(len(p) for p in pts)} points)")
    if kind == "mesh":
        items = _seq(value)
        if items is not None and len(items) == 2 and all(_array(v) is not None for v in items):
            v, f = items
            return (f"{len(v)} vertices, {len(f)} faces; vertices as (i, j, k) rows: "
                    + summarise(v))
    return summarise(value)


def _polylines(value: Any) -> list[np.ndarray] | None:
    items = _seq(value)
    if items is None:
        return None
    out = []
    for p in items:
        a = _array(p)
        if a is None or a.ndim != 2 or a.shape[1] != 2:
            return None
        out.append(a.astype(np.float64))
    return out


def _near(points: np.ndarray, others: np.ndarray, tol: float) -> np.ndarray:
    if len(others) == 0:
        return np.zeros(len(points), bool)
    out = np.zeros(len(points), bool)
    for start in range(0, len(points), 512):
        chunk = points[start:start + 512]
        d = np.sqrt(((chunk[:, None, :] - others[None, :, :]) ** 2).sum(-1)).min(1)
        out[start:start + 512] = d <= tol
    return out


def _piece_tol(task) -> float:
    return max(float(getattr(getattr(task, "compare", None), "atol", 0.0) or 0.0) * 10, 1e-6)


def _pieces(student, expected, task) -> tuple[list, list, list, list] | None:
    """(reference lines, your lines, missing reference lines, extra lines of yours)."""
    ref, mine = _polylines(reference(expected)), _polylines(student)
    if ref is None or mine is None:
        return None
    tol = _piece_tol(task)
    allref = np.concatenate(ref) if ref else np.zeros((0, 2))
    allmine = np.concatenate(mine) if mine else np.zeros((0, 2))
    def same(a, b):  # the same points, as sets (any order, direction or start)
        return len(a) == len(b) and _near(a, b, tol).all() and _near(b, a, tol).all()

    missing = [p for p in ref if len(p) and not (_near(p, allmine, tol).all()
                                                 and any(same(p, q) for q in mine))]
    extra = [p for p in mine if len(p) and not (_near(p, allref, tol).all()
                                                and any(same(p, q) for q in ref))]
    return ref, mine, missing, extra


def _where(p: np.ndarray) -> str:
    if len(p) >= 3 and np.array_equal(p[0], p[-1]):
        return f"a closed loop of {len(p)} points through {_row(p[0])}"
    return f"from {_row(p[0])} to {_row(p[-1])} ({len(p)} points)"


def _polyline_difference(student, expected, task) -> str:
    got = _pieces(student, expected, task)
    if got is None:
        return ""
    ref, mine, missing, extra = got
    parts = []
    if len(mine) != len(ref):
        parts.append(f"{len(mine)} polylines where {len(ref)} are expected")
    if missing:
        parts.append(f"{len(missing)} expected polyline(s) not matched by yours, the first "
                     f"{_where(missing[0])}")
    if extra:
        parts.append(f"{len(extra)} polyline(s) of yours not in the reference, the first "
                     f"{_where(extra[0])}")
    if not parts:
        parts.append("the same points; the polylines differ in how they are joined, "
                     "their direction or where closed loops repeat their first point")
    return "; ".join(parts)


def _mesh(value: Any) -> tuple[np.ndarray, np.ndarray] | None:
    items = _seq(value)
    if items is None or len(items) != 2:
        return None
    v, f = (_array(x) for x in items)
    if v is None or f is None or v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 \
            or f.shape[1] != 3 or f.dtype.kind not in "iu":
        return None
    if len(f) and (f.min() < 0 or f.max() >= len(v)):
        return None
    return v.astype(np.float64), f.astype(np.int64)


def boundary_edges(faces: np.ndarray) -> np.ndarray:
    """Edges used by exactly one face (the rims of holes), as (m, 2) vertex pairs."""
    if len(faces) == 0:
        return np.zeros((0, 2), np.int64)
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    e = np.sort(e, axis=1)
    uniq, counts = np.unique(e, axis=0, return_counts=True)
    return uniq[counts == 1]


def _extra_faces(mine, ref, tol: float) -> np.ndarray:
    """Faces of ``mine`` whose centroid is farther than ``tol`` from every reference centroid."""
    (v, f), (rv, rf) = mine, ref
    if len(f) == 0:
        return np.zeros(0, bool)
    c = v[f].mean(1)
    rc = rv[rf].mean(1) if len(rf) else np.zeros((0, 3))
    return ~_near(c, rc, tol)


def _mesh_difference(student, expected) -> str:
    mine, ref = _mesh(student), _mesh(reference(expected))
    if mine is None or ref is None:
        return ""
    hb, rb = len(boundary_edges(mine[1])), len(boundary_edges(ref[1]))
    extra = int(_extra_faces(mine, ref, 0.5).sum())
    missing = int(_extra_faces(ref, mine, 0.5).sum())
    return (f"{len(mine[1])} faces where {len(ref[1])} are expected; boundary edges (holes): "
            f"{hb} in yours, {rb} in the reference; {extra} of your faces are far from the "
            f"reference surface, {missing} reference faces are far from yours")


# --------------------------------------------------------------------------- figures


def _figure(w: float, h: float):
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    return Figure(figsize=(w, h), dpi=80)


def _png(fig) -> bytes:
    buf = io.BytesIO()
    try:
        fig.savefig(buf, format="png")
    finally:
        fig.clf()  # a Figure made without pyplot is freed with its last reference
    return buf.getvalue()


def figure_png(case, task_name: str = "", *, title: str = "") -> bytes | None:
    """A PNG about ``case`` for its comparator kind, or None when nothing can be drawn.

    The grid, the point clouds of a transform and the other inputs are drawn
    only for visible cases.
    """
    task = None
    spec = case_spec(task_name, case.name) if task_name else None
    if spec is not None:
        task = spec[0]
    elif task_name:
        try:
            from autograder.assignments import get_task

            task = get_task(task_name)[1]
        except Exception:  # noqa: BLE001
            task = None
    inputs = dict(case_inputs(task_name, case.name) or []) if spec is not None else {}
    kind = kind_of(case.expected, case.student, task)
    title = title or case.name
    draw = {"polylines": _fig_polylines, "mesh": _fig_mesh, "image": _fig_image,
            "transform": _fig_transform, "case_index": _fig_array,
            "array": _fig_array}.get(kind)
    if draw is None:
        return None
    return draw(case, task, inputs, title)


def _fig_polylines(case, task, inputs, title) -> bytes | None:
    got = _pieces(case.student, case.expected, task)
    if got is None:
        return None
    ref, mine, missing, extra = got
    fig = _figure(5.6, 5.6)
    ax = fig.subplots()
    image = _array(inputs.get("image"))
    if image is not None and image.ndim == 2:
        im = ax.imshow(image.T, origin="lower", cmap="Greys", alpha=0.45,
                       extent=(-0.5, image.shape[0] - 0.5, -0.5, image.shape[1] - 0.5))
        fig.colorbar(im, ax=ax, shrink=0.7, label="image value")
        if image.size <= 400:
            ii, jj = np.meshgrid(np.arange(image.shape[0]), np.arange(image.shape[1]),
                                 indexing="ij")
            level = inputs.get("level")
            pos = image >= float(level) if _is_number(level) else np.zeros(image.shape, bool)
            ax.plot(ii[pos], jj[pos], "s", ms=4, mfc="none", mec="0.3", lw=0,
                    label="grid point >= level")
    for k, p in enumerate(ref):
        ax.plot(p[:, 0], p[:, 1], "-", color="#3a7", lw=6, alpha=0.45, zorder=1,
                label="reference" if k == 0 else None, solid_capstyle="round")
    for k, p in enumerate(missing):
        ax.plot(p[:, 0], p[:, 1], "--", color="#06f", lw=3, zorder=2,
                label="reference line missing in yours" if k == 0 else None)
    for k, p in enumerate(extra):
        ax.plot(p[:, 0], p[:, 1], "-", color="#f80", lw=4, alpha=0.6, zorder=3,
                label="your line not in the reference" if k == 0 else None)
    ends = []
    for k, p in enumerate(mine):
        ax.plot(p[:, 0], p[:, 1], ".-", color="#c22", lw=1.2, ms=4, zorder=4,
                label="yours" if k == 0 else None)
        if len(p) >= 2 and not np.array_equal(p[0], p[-1]):
            ends += [p[0], p[-1]]
    if ends:
        ends = np.array(ends)
        ax.plot(ends[:, 0], ends[:, 1], "o", ms=8, mfc="none", mec="#c22", mew=1.5, zorder=5,
                label="ends of your open lines")
    ax.set_xlabel("i")
    ax.set_ylabel("j")
    ax.set_aspect("equal")
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=3)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return _png(fig)


def _fig_array(case, task, inputs, title) -> bytes | None:
    """Reference and yours element by element, the differing elements marked.

    Only for arrays of equal shape that are 1-D, or 2-D of integers or booleans
    (case indices: drawn as the grid of cells); anything else gets report.py's
    general picture.
    """
    s, e = _array(case.student), _array(reference(case.expected))
    if s is None or e is None or s.shape != e.shape or e.ndim == 0 or e.size > 5000:
        return None
    bad = _mismatch(s, e, task)
    if bad is None:
        return None
    if e.ndim == 2 and e.dtype.kind in "biu" and min(e.shape) > 1:
        fig = _figure(8.0, 3.0)
        axes = fig.subplots(1, 3)
        lo, hi = float(min(e.min(), s.min())), float(max(e.max(), s.max()))
        for ax, data, label in ((axes[0], s, "yours"), (axes[1], e, "reference")):
            im = ax.imshow(data.T.astype(np.float64), origin="lower", cmap="viridis",
                           vmin=lo, vmax=hi)
            ax.set_title(label, fontsize=9)
            if data.size <= 100:
                for (i, j), v in np.ndenumerate(data):
                    ax.text(i, j, _num(v), ha="center", va="center", fontsize=6, color="w")
        fig.colorbar(im, ax=axes[1], shrink=0.8)
        axes[2].imshow(bad.T, origin="lower", cmap="Reds", vmin=0, vmax=1)
        axes[2].set_title(f"differ: {int(bad.sum())} of {bad.size}", fontsize=9)
        for ax in axes:
            ax.set_xlabel("i", fontsize=8)
            ax.set_ylabel("j", fontsize=8)
            ax.tick_params(labelsize=6)
        fig.suptitle(title, fontsize=10)
        fig.tight_layout()
        return _png(fig)
    if e.ndim != 1:
        return None
    fig = _figure(6.5, 2.6)
    ax = fig.subplots()
    x = np.arange(e.size)
    for k in np.flatnonzero(bad)[:500]:
        ax.axvspan(k - 0.5, k + 0.5, color="#fcc", lw=0)
    ax.plot(x, e.astype(np.float64), "o", ms=5, mfc="none", color="0.4", label="reference")
    ax.plot(x, s.astype(np.float64), "x", ms=5, color="#c22", label="yours")
    if e.dtype.kind == "b":
        ax.set_yticks([0, 1], ["False", "True"])
        ax.set_ylim(-0.4, 1.4)
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlim(-0.5, e.size - 0.5)
    ax.set_xlabel(f"element (shaded: the {int(bad.sum())} that differ)", fontsize=8)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return _png(fig)


def _mismatch(s: np.ndarray, e: np.ndarray, task) -> np.ndarray | None:
    if e.dtype.kind in "biu" and s.dtype.kind in "biu":
        return s.astype(np.int64) != e.astype(np.int64)
    if e.dtype.kind == "b" or s.dtype.kind == "b":
        return None
    rtol, atol, equal_nan = _tolerances(getattr(task, "compare", None))
    ef, sf = e.astype(np.float64), s.astype(np.float64)
    with np.errstate(invalid="ignore", over="ignore"):
        close = (np.abs(sf - ef) <= atol + rtol * np.abs(ef)) | (ef == sf)
    if equal_nan:
        close |= np.isnan(ef) & np.isnan(sf)
    return ~close


def _fig_mesh(case, task, inputs, title) -> bytes | None:
    mine, ref = _mesh(case.student), _mesh(reference(case.expected))
    if ref is None:
        return None
    fig = _figure(8.0, 4.0)
    tol = float(getattr(getattr(task, "compare", None), "hausdorff_tol", 0.5) or 0.5)
    allv = np.concatenate([m[0] for m in (mine, ref) if m is not None and len(m[0])]
                          or [np.zeros((1, 3))])
    lo, hi = allv.min(0), allv.max(0)
    for k, (mesh, label) in enumerate(((mine, "yours"), (ref, "reference"))):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        ax.set_title(label, fontsize=9)
        if mesh is None:
            ax.text2D(0.2, 0.5, "not a (vertices, faces) mesh", transform=ax.transAxes)
            continue
        v, f = mesh
        if len(f):
            from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

            colours = np.tile(np.array([[0.55, 0.7, 0.9, 0.6]]), (len(f), 1))
            if label == "yours" and ref is not None:
                colours[_extra_faces(mesh, ref, tol)] = (1.0, 0.55, 0.0, 0.9)
            ax.add_collection3d(Poly3DCollection(v[f], facecolors=colours,
                                                 edgecolors=(0.2, 0.2, 0.2, 0.3), lw=0.3))
            b = boundary_edges(f)
            if len(b):
                ax.add_collection3d(Line3DCollection(v[b], colors="#d00", lw=1.6))
        ax.set_xlim(lo[0], hi[0] + 1e-9)
        ax.set_ylim(lo[1], hi[1] + 1e-9)
        ax.set_zlim(lo[2], hi[2] + 1e-9)
        ax.set_xlabel("i", fontsize=7)
        ax.set_ylabel("j", fontsize=7)
        ax.set_zlabel("k", fontsize=7)
        ax.tick_params(labelsize=6)
    fig.suptitle(f"{title}  (red: boundary edges / holes, orange: faces away from the "
                 f"reference)", fontsize=9)
    return _png(fig)


def _fig_image(case, task, inputs, title) -> bytes | None:
    s, e = _array(case.student), _array(case.expected)
    if e is None or e.ndim != 3:
        return None
    fig = _figure(8.0, 2.9)
    axes = fig.subplots(1, 3)
    show = lambda a: np.clip(np.nan_to_num(a[..., :3].astype(np.float64)), 0, 1)  # noqa: E731
    axes[1].imshow(show(e))
    axes[1].set_title("reference", fontsize=9)
    if s is not None and s.shape == e.shape:
        axes[0].imshow(show(s))
        d = np.abs(s.astype(np.float64) - e.astype(np.float64)).max(-1)
        im = axes[2].imshow(np.nan_to_num(d, nan=np.nanmax(d) if np.isfinite(d).any() else 1),
                            cmap="magma")
        fig.colorbar(im, ax=axes[2], shrink=0.8)
        axes[2].set_title("|difference| (max over channels)", fontsize=9)
    else:
        axes[0].text(0.1, 0.5, "no image of the expected shape", fontsize=8)
    axes[0].set_title("yours", fontsize=9)
    for ax in axes:
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return _png(fig)


def _fig_transform(case, task, inputs, title) -> bytes | None:
    s, e = _array(case.student), _array(case.expected)
    if e is None or e.shape != (4, 4):
        return None
    source = _array(inputs.get("source"))
    target = _array(inputs.get("target"))
    if source is None or source.ndim != 2 or source.shape[1] != 3:
        source = np.array(list(np.ndindex(2, 2, 2)), dtype=np.float64)  # a unit cube
        target = None
    source = source.astype(np.float64)
    fig = _figure(5.5, 4.6)
    ax = fig.add_subplot(projection="3d")

    def move(m):
        return source @ m[:3, :3].T + m[:3, 3]

    if target is not None and target.ndim == 2 and target.shape[1] == 3:
        t = target.astype(np.float64)
        ax.scatter(t[:, 0], t[:, 1], t[:, 2], s=10, c="0.6", label="target")
    r = move(e.astype(np.float64))
    ax.scatter(r[:, 0], r[:, 1], r[:, 2], s=22, facecolors="none", edgecolors="#3a7",
               label="source moved by the reference")
    if s is not None and s.shape == (4, 4) and np.all(np.isfinite(s)):
        m = move(s.astype(np.float64))
        ax.scatter(m[:, 0], m[:, 1], m[:, 2], s=14, marker="x", c="#c22",
                   label="source moved by yours")
        for a, b in zip(r[:200], m[:200]):  # where each point went wrong
            ax.plot(*zip(a, b), color="#c22", lw=0.6, alpha=0.5)
    ax.legend(fontsize=7)
    ax.set_title(title, fontsize=10)
    return _png(fig)
