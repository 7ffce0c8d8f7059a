"""Comparators: grade a student's result against the reference result.

A comparator is made by one of the factories below (:func:`arrays`,
:func:`polylines`, :func:`meshes`, :func:`transforms`, :func:`images`) and
called as ``comparator(student, expected, *, hidden=...)``; it returns an
:class:`Outcome`. :meth:`Comparator.describe` states its tolerances in words
for the students.

Trust model
-----------
``expected`` is the reference result and is trusted: if it is malformed the
comparator raises (that is a bug in the assignment). ``student`` is whatever
came back from the sandbox and is not: a comparator never raises because of
it, and never calls a method of a student object (no ``==``, ``__array__``,
``__len__`` or ``__repr__`` on arbitrary types). It accepts only values whose
type is exactly ``numpy.ndarray`` (of boolean, integer or floating dtype), a
Python ``bool``/``int``/``float``, a NumPy scalar of those kinds, and, where a
comparator expects several arrays, a ``list`` or ``tuple`` of those.
Anything else is a failed :class:`Outcome` whose message says what was wrong.

Hidden cases
------------
With ``hidden=True`` messages name the kind of error and the measured error
only: never an expected value, an expected shape, an index where the expected
result has a special value, or a tolerance evaluated at an expected value.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

__all__ = [
    "Outcome",
    "Comparator",
    "arrays",
    "EXACT",
    "ROUNDING",
    "polylines",
    "meshes",
    "transforms",
    "images",
]


@dataclass(frozen=True)
class Outcome:
    """The result of comparing one student result with the reference.

    Attributes
    ----------
    passed : bool
        Every criterion met.
    score : float
        Partial credit in [0, 1]; 1 when ``passed``.
    message : str
        What differed, by how much, against which tolerance.
    error : float or None
        The main measured error (each comparator documents which), None when
        nothing could be measured (e.g. wrong shape).
    tolerance : float or None
        The bound ``error`` is held to, None when it depends on the expected
        values and the case is hidden.
    """

    passed: bool
    score: float
    message: str
    error: float | None = None
    tolerance: float | None = None


class _Reject(Exception):
    """The student's value cannot be compared; the text says why."""


# --------------------------------------------------------------------------- #
# reading untrusted values                                                    #
# --------------------------------------------------------------------------- #

def _numpy_scalar_types() -> frozenset:
    types = set()
    for code in np.typecodes["AllInteger"] + np.typecodes["AllFloat"] + "?":
        try:
            types.add(np.dtype(code).type)
        except TypeError:
            continue
    return frozenset(types)


_NUMPY_SCALARS = _numpy_scalar_types()
_KIND_NAMES = {"b": "boolean", "i": "signed integer", "u": "unsigned integer",
               "f": "floating point", "c": "complex"}
_ALLOWED = {"biuf": "numbers (boolean, integer or floating point)",
            "iuf": "numbers (integer or floating point)",
            "iu": "integers"}


def _type_name(value) -> str:
    try:
        name = type.__getattribute__(type(value), "__name__")
    except Exception:  # noqa: BLE001 - a hostile metaclass
        return "object"
    return name if isinstance(name, str) else "object"


def _what(value) -> str:
    """A description of an untrusted value that reads only its type (and the
    shape and dtype of a plain ndarray, the length of a plain list/tuple)."""
    t = type(value)
    if t is np.ndarray:
        return f"an array of shape {value.shape} and dtype {value.dtype}"
    if t in (list, tuple):
        return f"a {t.__name__} of length {len(value)}"
    if value is None:
        return "None"
    if t is str:
        return "a string"
    if isinstance(value, np.ndarray):
        return f"a {_type_name(value)} (an ndarray subclass)"
    return f"a {_type_name(value)}"


def _student_array(value, what: str = "your result", *, kinds: str = "biuf") -> np.ndarray:
    """The student's value as a plain ndarray of numbers, or _Reject."""
    t = type(value)
    if t is np.ndarray:
        if value.dtype.kind not in kinds or value.dtype.fields is not None:
            raise _Reject(f"{what} has dtype {value.dtype}; it must hold {_ALLOWED[kinds]}")
        return value
    if t is bool or t is float or (t is int and -(2**63) <= value < 2**63):
        arr = np.asarray(value)
    elif t is int:
        raise _Reject(f"{what} is an integer too large for 64 bits")
    elif t in _NUMPY_SCALARS:
        arr = np.asarray(value)
    else:
        raise _Reject(f"{what} is {_what(value)}; it must be a NumPy array of numbers")
    if arr.dtype.kind not in kinds:
        raise _Reject(f"{what} has dtype {arr.dtype}; it must hold {_ALLOWED[kinds]}")
    return arr


def _student_sequence(value, what: str = "your result") -> list:
    """A plain list or tuple from the student (its items not yet checked)."""
    if type(value) not in (list, tuple):
        raise _Reject(f"{what} is {_what(value)}; it must be a list or tuple")
    return list(value)


# --------------------------------------------------------------------------- #
# formatting                                                                  #
# --------------------------------------------------------------------------- #

def _g(x, digits: int = 4, *, nan: str = "nan") -> str:
    """A number in a message: ``digits`` significant digits; NaN and infinities by name."""
    x = float(x)
    if math.isnan(x):
        return nan
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:.{digits}g}"


def _index(idx) -> str:
    return "(" + ", ".join(str(int(i)) for i in idx) + ("," if len(idx) == 1 else "") + ")"


def _check_tolerance(value, name: str, *, allow_none: bool = False):
    if value is None and allow_none:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a non-negative number, got {value!r}")
    value = float(value)
    if not (math.isfinite(value) and value >= 0):
        raise ValueError(f"{name} must be a finite non-negative number, got {value!r}")
    return value


# --------------------------------------------------------------------------- #
# base class                                                                  #
# --------------------------------------------------------------------------- #

class Comparator:
    """Base class: ``comparator(student, expected, *, hidden) -> Outcome``.

    Subclasses implement ``_expected`` (normalise the trusted reference,
    raising on a malformed one), ``_compare`` (may raise ``_Reject`` for a
    bad student value) and ``describe``.
    """

    __slots__ = ()

    def __call__(self, student, expected, *, hidden: bool) -> Outcome:
        if not isinstance(hidden, (bool, np.bool_)):
            raise TypeError(f"hidden must be a bool, got {hidden!r}")
        reference = self._expected(expected)
        try:
            return self._compare(student, reference, bool(hidden))
        except _Reject as reason:
            return Outcome(False, 0.0, str(reason), None, None)
        except Exception as exc:  # noqa: BLE001 - never let a student value crash the grader
            return Outcome(False, 0.0, "your result could not be compared "
                           f"({type(exc).__name__} while comparing)", None, None)

    def describe(self) -> str:  # pragma: no cover - overridden
        raise NotImplementedError

    def _expected(self, expected):  # pragma: no cover - overridden
        raise NotImplementedError

    def _compare(self, student, reference, hidden: bool) -> Outcome:  # pragma: no cover
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"<{type(self).__name__}: {self.describe()}>"


# --------------------------------------------------------------------------- #
# arrays                                                                      #
# --------------------------------------------------------------------------- #

def _expected_array(value, name: str = "expected") -> np.ndarray:
    arr = np.asarray(value)
    if arr.dtype.kind not in "biuf":
        raise TypeError(f"{name} must be numeric, got dtype {arr.dtype}")
    return arr


class ArrayComparator(Comparator):
    """Element-wise comparison of arrays, numbers or tuples of arrays."""

    __slots__ = ("rtol", "atol", "equal_nan", "check_dtype_kind")

    def __init__(self, *, rtol: float, atol: float, equal_nan: bool, check_dtype_kind: bool):
        self.rtol = _check_tolerance(rtol, "rtol")
        self.atol = _check_tolerance(atol, "atol")
        self.equal_nan = bool(equal_nan)
        self.check_dtype_kind = bool(check_dtype_kind)

    def describe(self) -> str:
        text = (f"every element within atol + rtol·|expected| (atol={_g(self.atol)}, "
                f"rtol={_g(self.rtol)}) and the exact shape")
        if self.equal_nan:
            text += "; NaN exactly where the reference has NaN"
        else:
            text += "; NaN never matches"
        if self.check_dtype_kind:
            text += "; the same kind of dtype (boolean, signed/unsigned integer, float)"
        return text

    def _expected(self, expected):
        if isinstance(expected, (list, tuple)):
            return tuple(_expected_array(e, f"expected[{i}]") for i, e in enumerate(expected))
        return _expected_array(expected)

    def _compare(self, student, reference, hidden):
        if isinstance(reference, tuple):
            items = _student_sequence(student)
            if len(items) != len(reference):
                raise _Reject(f"your result has {len(items)} item(s); it must be a tuple of "
                              f"{len(reference)} arrays")
            parts = [self._compare_one(s, e, hidden, f"item {i}: ")
                     for i, (s, e) in enumerate(zip(items, reference))]
            errors = [p.error for p in parts if p.error is not None]
            worst = max(parts, key=lambda p: -1.0 if p.error is None else p.error)
            return Outcome(
                passed=all(p.passed for p in parts),
                score=float(np.mean([p.score for p in parts])) if parts else 1.0,
                message="; ".join(p.message for p in parts) if parts else "no outputs",
                error=max(errors) if errors else None,
                tolerance=worst.tolerance,
            )
        return self._compare_one(student, reference, hidden, "")

    def _compare_one(self, student, expected: np.ndarray, hidden: bool, label: str) -> Outcome:
        what = label.rstrip(": ") or "your result"
        try:
            s = _student_array(student, what)
        except _Reject as reason:
            return Outcome(False, 0.0, str(reason))
        if s.shape != expected.shape:
            msg = f"shape {s.shape} differs from the expected shape"
            if not hidden:
                msg += f" {expected.shape}"
            return Outcome(False, 0.0, label + msg)
        if self.check_dtype_kind and s.dtype.kind != expected.dtype.kind:
            msg = f"dtype {s.dtype} ({_KIND_NAMES[s.dtype.kind]}) is not of the expected kind"
            if not hidden:
                msg += f" ({_KIND_NAMES[expected.dtype.kind]}, e.g. {expected.dtype})"
            return Outcome(False, 0.0, label + msg)
        n = expected.size
        tol_text = f"atol={_g(self.atol)}, rtol={_g(self.rtol)}"
        fixed_tol = self.atol if self.rtol == 0 else None
        if n == 0:
            return Outcome(True, 1.0, label + "empty, as expected", 0.0, fixed_tol)

        sf = s.astype(np.float64)
        ef = expected.astype(np.float64)
        s_nan, e_nan = np.isnan(sf), np.isnan(ef)
        with np.errstate(invalid="ignore", over="ignore"):
            exact = s == expected
            numbers_ = ~s_nan & ~e_nan
            diff = np.where(exact, 0.0, np.abs(sf - ef))
            if s.dtype.kind in "biu" and expected.dtype.kind in "biu":
                # distinct integers differ by at least 1, even where float64 rounds
                diff = np.where(exact, 0.0, np.maximum(diff, 1.0))
            diff[~numbers_] = 0.0
            tol = self.atol + self.rtol * np.abs(ef)
            within = exact | (numbers_ & np.isfinite(ef) & (diff <= tol))
        if self.equal_nan:
            within |= s_nan & e_nan
        frac = float(np.count_nonzero(within)) / n
        passed = frac == 1.0

        notes = []
        nan_where_number = s_nan & ~e_nan
        number_where_nan = ~s_nan & e_nan
        for mask, text in ((nan_where_number, "NaN where a number is expected"),
                           (number_where_nan, "a number where NaN is expected")):
            count = int(np.count_nonzero(mask))
            if count:
                note = f"{count} element(s) with {text}"
                if not hidden:
                    note += f" (first at index {_index(np.argwhere(mask)[0])})"
                notes.append(note)
        if not self.equal_nan:
            both = int(np.count_nonzero(s_nan & e_nan))
            if both:
                notes.append(f"{both} NaN element(s) (NaN never matches here)")

        if np.any(numbers_):
            flat = int(np.argmax(np.where(numbers_, diff, -1.0)))
            where = np.unravel_index(flat, expected.shape)
            error = float(diff[where])
        else:
            where, error = None, None
        tolerance = fixed_tol
        if tolerance is None and not hidden and where is not None:
            tolerance = float(tol[where])

        bad_numbers = int(np.count_nonzero(numbers_ & ~within))
        if passed:
            msg = f"all {n} element(s) within tolerance ({tol_text})"
        else:
            msg = (f"{n - int(np.count_nonzero(within))} of {n} element(s) out of tolerance "
                   f"({tol_text})")
        if error is not None:
            msg += f"; max abs error {_g(error)}"
            if not hidden and where is not None and s.ndim:
                msg += f" at index {_index(where)}"
        if not passed and not hidden and bad_numbers:
            with np.errstate(invalid="ignore", divide="ignore"):
                ratio = np.where(numbers_ & ~within, diff / np.where(tol > 0, tol, np.inf), -1.0)
                ratio = np.where(numbers_ & ~within & (tol == 0), np.inf, ratio)
            worst = np.unravel_index(int(np.argmax(ratio)), expected.shape)
            msg += (f"; worst relative to its tolerance at index {_index(worst)}: "
                    f"got {_g(sf[worst])}, expected {_g(ef[worst])} "
                    f"(error {_g(diff[worst])} > tolerance {_g(tol[worst])})")
        if notes:
            msg = "; ".join(notes) + "; " + msg
        return Outcome(passed, frac if not passed else 1.0, label + msg, error, tolerance)


def arrays(*, rtol: float = 1e-7, atol: float = 0.0, equal_nan: bool = True,
           check_dtype_kind: bool = False) -> ArrayComparator:
    """Compare arrays (or numbers, or tuples of arrays) element-wise.

    Parameters
    ----------
    rtol, atol : float
        An element passes when ``|student - expected| <= atol + rtol *
        |expected|`` (or when both are equal, which covers equal infinities).
    equal_nan : bool
        NaN in the student's result must appear exactly where the reference
        has NaN (and counts as a match there). If false, NaN never matches.
    check_dtype_kind : bool
        Also require the same dtype kind (boolean, signed integer, unsigned
        integer, floating point).

    Returns
    -------
    ArrayComparator
        Shapes must match exactly. Score: the fraction of elements within
        tolerance (0 on a shape or dtype-kind mismatch); for a tuple of
        arrays, all items must pass and the score is their mean. ``error`` is
        the largest absolute difference over elements where neither side is
        NaN; ``tolerance`` is ``atol`` when ``rtol == 0``, else the tolerance
        at that element (None on hidden cases, where it would reveal the
        expected value).
    """
    return ArrayComparator(rtol=rtol, atol=atol, equal_nan=equal_nan,
                           check_dtype_kind=check_dtype_kind)


#: Equal to the last bit: integers, booleans, and floats a formula fixes exactly.
EXACT = arrays(rtol=0.0, atol=0.0)
#: Equal but for rounding: the same arithmetic in another order or with other temporaries.
ROUNDING = arrays(rtol=1e-12, atol=1e-12)


# --------------------------------------------------------------------------- #
# polylines                                                                   #
# --------------------------------------------------------------------------- #

def _best_line_distance(a: np.ndarray, b: np.ndarray, closed: bool, atol: float) -> float:
    """Smallest max point distance between lines a and b (same point count)
    over b's orientations and, for closed lines, cyclic shifts. Shifts that
    put b's first matched point farther than atol from a[0] are skipped (they
    cannot give a distance <= atol), so the result is exact when <= atol and
    may be inf otherwise."""
    if not closed:
        forward = float(np.sqrt(((a - b) ** 2).sum(axis=1)).max())
        backward = float(np.sqrt(((a - b[::-1]) ** 2).sum(axis=1)).max())
        return min(forward, backward)
    a, b = a[:-1], b[:-1]
    m = a.shape[0]
    best = math.inf
    base = np.arange(m)
    for ring in (b, b[::-1]):
        first = np.sqrt(((ring - a[0]) ** 2).sum(axis=1))
        shifts = np.flatnonzero(first <= atol)
        for s0 in range(0, shifts.shape[0], 64):
            idx = (base[None, :] + shifts[s0:s0 + 64, None]) % m
            d = np.sqrt(((ring[idx] - a[None, :, :]) ** 2).sum(axis=2)).max(axis=1)
            best = min(best, float(d.min()))
    return best


class PolylineComparator(Comparator):
    """Match sets of polylines regardless of order, orientation and start."""

    __slots__ = ("atol",)

    def __init__(self, *, atol: float):
        self.atol = _check_tolerance(atol, "atol")

    def describe(self) -> str:
        return (f"every expected line matched by one of yours, in any order, either direction "
                f"and (closed lines) any start point: same closedness, same number of points, "
                f"every point within {_g(self.atol)}; no extra lines; closed lines end on "
                f"their first point")

    def _expected(self, expected):
        from volvis_ref.mesh import Polylines

        return expected if isinstance(expected, Polylines) else Polylines(list(expected))

    def _student_lines(self, student, dim: int):
        items = _student_sequence(student, "your result (a list of lines)")
        lines, closed = [], []
        for i, item in enumerate(items):
            what = f"line {i}"
            arr = _student_array(item, what, kinds="iuf")
            if arr.ndim != 2 or arr.shape[1] != dim:
                raise _Reject(f"{what} has shape {arr.shape}; each line must be an (n, {dim}) "
                              "array")
            if arr.shape[0] < 2:
                raise _Reject(f"{what} has {arr.shape[0]} point(s); a line needs at least 2")
            arr = arr.astype(np.float64)
            if not np.all(np.isfinite(arr)):
                raise _Reject(f"{what} contains NaN or infinite coordinates")
            lines.append(arr)
            closed.append(arr.shape[0] >= 3
                          and float(np.sqrt(((arr[0] - arr[-1]) ** 2).sum())) <= self.atol)
        return lines, closed

    def _compare(self, student, reference, hidden):
        from scipy.sparse import csr_matrix
        from scipy.sparse.csgraph import maximum_bipartite_matching
        from scipy.spatial import cKDTree

        atol = self.atol
        got, got_closed = self._student_lines(student, reference.dim)
        exp = list(reference)
        exp_closed = [bool(c) for c in reference.closed]
        ne, ns = len(exp), len(got)

        def centroid(line, is_closed):
            return (line[:-1] if is_closed else line).mean(axis=0)

        rows, cols, dists = [], [], []
        groups: dict = {}
        for j, (line, c) in enumerate(zip(got, got_closed)):
            groups.setdefault((c, line.shape[0]), []).append(j)
        trees = {}
        for key, members in groups.items():
            trees[key] = (cKDTree(np.array([centroid(got[j], key[0]) for j in members])), members)
        for i, (line, c) in enumerate(zip(exp, exp_closed)):
            key = (c, line.shape[0])
            if key not in trees:
                continue
            tree, members = trees[key]
            # a necessary condition (the centroid of the points does not depend
            # on their order), padded for rounding in the means
            slack = 1e-9 * (1.0 + float(np.abs(line).max()))
            near = tree.query_ball_point(centroid(line, c), atol + slack)
            for k in near:
                j = members[k]
                d = _best_line_distance(line, got[j], c, atol)
                if d <= atol:
                    rows.append(i)
                    cols.append(j)
                    dists.append(d)
        if ne and ns and rows:
            graph = csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(ne, ns))
            match = maximum_bipartite_matching(graph, perm_type="column")
        else:
            match = np.full(ne, -1)
        pair_dist = {(r, c): d for r, c, d in zip(rows, cols, dists)}
        matched = [(i, int(j)) for i, j in enumerate(match) if j >= 0]
        n_matched = len(matched)
        used = {j for _, j in matched}
        missing = [i for i in range(ne) if match[i] < 0]
        extra = [j for j in range(ns) if j not in used]
        error = max((pair_dist[p] for p in matched), default=None)
        passed = not missing and not extra
        union = ne + len(extra)
        score = 1.0 if union == 0 else n_matched / union

        parts = [f"{n_matched} of {ne} expected line(s) matched within {_g(atol)}"]
        if error is not None:
            parts[0] += f" (largest point distance {_g(error)})"
        if missing:
            text = f"{len(missing)} missing"
            if not hidden:
                shown = ", ".join(
                    f"line {i} ({'closed' if exp_closed[i] else 'open'}, "
                    f"{exp[i].shape[0]} points, starting at "
                    f"[{', '.join(_g(x) for x in exp[i][0])}])" for i in missing[:3])
                text += f": expected {shown}" + (", ..." if len(missing) > 3 else "")
            parts.append(text)
        if extra:
            shown = ", ".join(
                f"{j} ({'closed' if got_closed[j] else 'open'}, {got[j].shape[0]} points)"
                for j in extra[:3])
            parts.append(f"{len(extra)} extra: your line(s) {shown}"
                         + (", ..." if len(extra) > 3 else ""))
        return Outcome(passed, float(score), "; ".join(parts), error, atol)


def polylines(*, atol: float) -> PolylineComparator:
    """Compare sets of polylines (contours).

    The student's result is a list of (n_i, d) arrays; a line whose last
    point is within ``atol`` of its first (and has at least 3 points) is
    taken as closed. The reference is a ``volvis_ref.mesh.Polylines`` or a
    list of arrays (closed when the last point repeats the first).

    Each expected line must be matched by a distinct student line with the
    same closedness and number of points whose points, after the best
    reversal and (closed lines) cyclic shift, are all within ``atol`` of the
    expected ones; the matching is a maximum bipartite matching, so the
    order of the lines does not matter.

    Returns
    -------
    PolylineComparator
        Passes when every expected line is matched and there is no extra
        line. Score: matched / (expected + extra), i.e. the fraction of
        expected lines matched, lowered by extra lines. ``error``: the
        largest point distance over matched pairs; ``tolerance``: ``atol``.
    """
    return PolylineComparator(atol=atol)


# --------------------------------------------------------------------------- #
# meshes                                                                      #
# --------------------------------------------------------------------------- #

def _face_frames(mesh) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centroids (m, 3), unit normals ``cross(v1 - v0, v2 - v0)`` (m, 3) and a
    mask of the faces whose normal is well defined (not degenerate or a
    needle: ``|cross| > 1e-9 |v1 - v0| |v2 - v0|``)."""
    tri = mesh.vertices[mesh.faces]
    ab, ac = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    cross = np.cross(ab, ac)
    size = np.linalg.norm(cross, axis=1)
    scale = np.linalg.norm(ab, axis=1) * np.linalg.norm(ac, axis=1)
    good = size > 1e-9 * scale
    unit = np.zeros_like(cross)
    unit[good] = cross[good] / size[good, None]
    return tri.mean(axis=1), unit, good


def _misoriented_edges(mesh) -> int:
    """Edges shared by exactly two faces that traverse them in the same direction
    (an edge of more than two faces is left to the manifoldness criterion; the
    edges of a degenerate face from a vertex to itself are ignored)."""
    f = np.asarray(mesh.faces, dtype=np.int64)
    if f.shape[0] == 0:
        return 0
    n = np.int64(max(mesh.n_vertices, 1))
    tail, head = f.reshape(-1), f[:, [1, 2, 0]].reshape(-1)
    keep = tail != head
    tail, head = tail[keep], head[keep]
    edges, uses = np.unique(np.minimum(tail, head) * n + np.maximum(tail, head),
                            return_counts=True)
    directed, times = np.unique(tail * n + head, return_counts=True)
    twice = directed[times == 2]
    a, b = twice // n, twice % n
    where = np.searchsorted(edges, np.minimum(a, b) * n + np.maximum(a, b))
    return int(np.count_nonzero(uses[where] == 2))


class MeshComparator(Comparator):
    """Compare triangle meshes by geometry (Hausdorff, area), topology and orientation."""

    __slots__ = ("hausdorff_tol", "area_rtol", "topology", "orientation")

    def __init__(self, *, hausdorff_tol: float, area_rtol: float, topology: bool,
                 orientation: bool = True):
        self.hausdorff_tol = _check_tolerance(hausdorff_tol, "hausdorff_tol")
        self.area_rtol = _check_tolerance(area_rtol, "area_rtol")
        self.topology = bool(topology)
        self.orientation = bool(orientation)

    def describe(self) -> str:
        text = (f"symmetric Hausdorff distance <= {_g(self.hausdorff_tol)}; area within "
                f"{_g(100 * self.area_rtol)}% of the reference")
        if self.topology:
            text += ("; the same Euler characteristic, number of connected components, "
                     "number of boundary loops and manifoldness")
        if self.orientation:
            text += ("; consistently oriented, the faces' normals cross(v1 - v0, v2 - v0) on "
                     "the same side as the reference's nearby")
        return text

    def _expected(self, expected):
        from volvis_ref.mesh import Mesh

        if isinstance(expected, Mesh):
            return expected
        if isinstance(expected, (tuple, list)) and len(expected) == 2:
            return Mesh(expected[0], expected[1])
        raise TypeError(f"expected must be a Mesh or a (vertices, faces) tuple, got "
                        f"{type(expected).__name__}")

    @staticmethod
    def _student_mesh(student):
        from volvis_ref.mesh import Mesh

        items = _student_sequence(student, "your result (vertices, faces)")
        if len(items) != 2:
            raise _Reject(f"your result has {len(items)} item(s); it must be a "
                          "(vertices, faces) tuple")
        v = _student_array(items[0], "vertices", kinds="iuf")
        f = _student_array(items[1], "faces", kinds="iu")
        if v.ndim != 2 or v.shape[1] != 3:
            raise _Reject(f"vertices have shape {v.shape}; they must be an (n, 3) array")
        if f.ndim != 2 or f.shape[1] != 3:
            raise _Reject(f"faces have shape {f.shape}; they must be an (m, 3) array")
        if not np.all(np.isfinite(v)):
            raise _Reject("vertices contain NaN or infinite coordinates")
        if f.size and (int(f.min()) < 0 or int(f.max()) >= v.shape[0]):
            raise _Reject(f"faces index vertices outside 0..{v.shape[0] - 1}")
        try:
            return Mesh(v, f)
        except (TypeError, ValueError) as exc:
            raise _Reject(f"your mesh is malformed: {exc}") from None

    @staticmethod
    def _orientation(mesh, reference) -> tuple[bool, str]:
        """Whether the student's faces are wound like the reference's.

        The reference's normal near a point is the area-weighted mean of the
        normals ``cross(v1 - v0, v2 - v0)`` of the (up to) 8 reference faces
        whose centroids are nearest to it (robust where the two meshes
        triangulate a cube differently). A student face with a well-defined
        normal points the wrong way when its normal makes an angle over 90°
        with the reference's normal at its centroid. The orientation fails
        when such faces hold more than 0.1% of the area, or when the
        student's mesh is not consistently oriented (some edge shared by two
        faces traversed twice in the same direction) where the reference is.
        """
        from scipy.spatial import cKDTree

        c_s, n_s, good_s = _face_frames(mesh)
        checked = int(np.count_nonzero(good_s))
        wrong, wrong_area = 0, 0.0
        if checked and reference.n_faces:
            tri = reference.vertices[reference.faces]
            cross_r = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
            k = min(8, reference.n_faces)
            _, nearest = cKDTree(tri.mean(axis=1)).query(c_s[good_s], k=k)
            nearest = np.asarray(nearest).reshape(checked, k)
            field = cross_r[nearest].sum(axis=1)
            bad = np.einsum("ij,ij->i", n_s[good_s], field) < 0.0
            wrong = int(np.count_nonzero(bad))
            areas = mesh.face_areas()[good_s]
            total = float(areas.sum())
            wrong_area = float(areas[bad].sum()) / total if total > 0 else 0.0
        bad_edges = _misoriented_edges(mesh) if _misoriented_edges(reference) == 0 else 0
        if wrong_area <= 1e-3 and not bad_edges:
            return True, f"orientation: {checked} faces wound like the reference's: ok"
        problems = []
        if wrong:
            problems.append(f"faces wound the wrong way: {wrong} of {checked} faces point "
                            f"inwards ({_g(100 * wrong_area)}% of the area; their normal "
                            f"cross(v1 - v0, v2 - v0) points against the reference's)")
        if bad_edges:
            problems.append(f"not consistently oriented: {bad_edges} edge(s) are traversed in "
                            f"the same direction by both of their faces (neighbouring faces "
                            f"must wind the same way)")
        return False, "orientation: " + "; ".join(problems)

    def _compare(self, student, reference, hidden):
        from volvis_ref.mesh import hausdorff

        mesh = self._student_mesh(student)
        lines, met = [], []

        h = hausdorff(mesh, reference)
        ok = h <= self.hausdorff_tol
        met.append(ok)
        lines.append(f"Hausdorff distance {_g(h)} (tolerance {_g(self.hausdorff_tol)}): "
                     + ("ok" if ok else "too large"))

        a_s, a_e = mesh.area(), reference.area()
        rel = abs(a_s - a_e) / a_e if a_e > 0 else (0.0 if a_s == 0 else math.inf)
        ok = abs(a_s - a_e) <= self.area_rtol * a_e
        met.append(ok)
        text = f"area: relative difference {_g(100 * rel)}% (tolerance {_g(100 * self.area_rtol)}%)"
        if not hidden:
            text = f"area {_g(a_s)} vs expected {_g(a_e)}: " + text[len("area: "):]
        lines.append(text + (": ok" if ok else ": differs"))

        if self.topology:
            for label, getter in (
                ("Euler characteristic", lambda m: m.euler_characteristic()),
                ("connected components", lambda m: m.n_components()),
                ("boundary loops", lambda m: len(m.boundary_loops())),
                ("manifold", lambda m: m.is_manifold()),
            ):
                mine, ref = getter(mesh), getter(reference)
                ok = mine == ref
                met.append(ok)
                shown = ("yes" if mine else "no") if isinstance(mine, bool) else str(mine)
                text = f"{label} = {shown}"
                if ok:
                    text += ": ok"
                elif hidden:
                    text += ": differs from the reference"
                else:
                    ref_shown = ("yes" if ref else "no") if isinstance(ref, bool) else str(ref)
                    text += f" (expected {ref_shown}): differs"
                lines.append(text)
        if self.orientation:
            ok, text = self._orientation(mesh, reference)
            met.append(ok)
            lines.append(text)
        score = sum(met) / len(met)
        return Outcome(all(met), float(score), "; ".join(lines), float(h), self.hausdorff_tol)


def meshes(*, hausdorff_tol: float, area_rtol: float = 0.01,
           topology: bool = True, orientation: bool = True) -> MeshComparator:
    """Compare triangle meshes.

    The student's result is a ``(vertices, faces)`` tuple: (n, 3) numbers and
    (m, 3) integers indexing them. The reference is a
    ``volvis_ref.mesh.Mesh`` or such a tuple.

    Criteria: the symmetric Hausdorff distance (``volvis_ref.mesh.hausdorff``,
    exact point-to-triangle distances from vertices and edge midpoints) at
    most ``hausdorff_tol``; the area within ``area_rtol`` (a fraction) of the
    reference's; and, if ``topology``, equal Euler characteristic, number of
    connected components, number of boundary loops and manifoldness
    (see ``volvis_ref.mesh.Mesh`` for the definitions); and, if
    ``orientation``, the student's winding agrees with the reference's: the
    faces whose normal ``cross(v1 - v0, v2 - v0)`` makes an angle over 90°
    with the reference's normal nearby (the area-weighted normal of the 8
    reference faces with the nearest centroids) hold at most 0.1% of the
    area, and, where the reference is consistently oriented, so is the
    student's mesh (every edge shared by two faces traversed once in each
    direction). A mesh wound backwards, or a table that forgets to flip some
    cases, fails with the number of faces that point the wrong way.

    Returns
    -------
    MeshComparator
        Score: the fraction of criteria met. ``error``: the Hausdorff
        distance; ``tolerance``: ``hausdorff_tol``.
    """
    return MeshComparator(hausdorff_tol=hausdorff_tol, area_rtol=area_rtol, topology=topology,
                          orientation=orientation)


# --------------------------------------------------------------------------- #
# rigid transforms                                                            #
# --------------------------------------------------------------------------- #

def _rotation_angle_deg(r_a: np.ndarray, r_b: np.ndarray) -> float:
    """Angle of the rotation r_a r_b^T, from ||r_a - r_b||_F = 2 sqrt(2) sin(θ/2)
    (accurate for small angles, unlike the trace formula)."""
    s = np.linalg.norm(r_a - r_b) / (2.0 * math.sqrt(2.0))
    return math.degrees(2.0 * math.asin(min(1.0, float(s))))


class TransformComparator(Comparator):
    """Compare 4 x 4 rigid transforms by rotation angle and translation."""

    __slots__ = ("max_angle_deg", "max_translation", "rigid_tol")

    def __init__(self, *, max_angle_deg: float, max_translation: float, rigid_tol: float):
        self.max_angle_deg = _check_tolerance(max_angle_deg, "max_angle_deg")
        self.max_translation = _check_tolerance(max_translation, "max_translation")
        self.rigid_tol = _check_tolerance(rigid_tol, "rigid_tol")

    def describe(self) -> str:
        return (f"a rigid 4 x 4 transform (rotation and translation, last row 0 0 0 1, "
                f"to within {_g(self.rigid_tol)}); rotation within {_g(self.max_angle_deg)}° "
                f"and translation within {_g(self.max_translation)} of the reference")

    def _expected(self, expected):
        arr = np.asarray(expected, dtype=np.float64)
        if arr.shape != (4, 4) or not np.all(np.isfinite(arr)):
            raise ValueError(f"expected must be a finite 4 x 4 matrix, got shape {arr.shape}")
        return arr

    def _compare(self, student, reference, hidden):
        t = _student_array(student, "your transform", kinds="iuf")
        if t.shape != (4, 4):
            raise _Reject(f"your transform has shape {t.shape}; it must be a 4 x 4 matrix")
        t = t.astype(np.float64)
        if not np.all(np.isfinite(t)):
            raise _Reject("your transform contains NaN or infinite values")
        tol = self.rigid_tol
        last = t[3]
        if np.abs(last - [0.0, 0.0, 0.0, 1.0]).max() > tol:
            raise _Reject(f"not a rigid transform: the last row is "
                          f"[{', '.join(_g(x) for x in last)}], it must be [0, 0, 0, 1]")
        r = t[:3, :3]
        ortho = float(np.abs(r.T @ r - np.eye(3)).max())
        if ortho > tol:
            raise _Reject(f"not a rigid transform: the 3 x 3 block is not a rotation "
                          f"(max |RᵀR − I| = {_g(ortho)} > {_g(tol)})")
        det = float(np.linalg.det(r))
        if det < 0:
            raise _Reject(f"not a rigid transform: det(R) = {_g(det)}, a reflection")
        angle = _rotation_angle_deg(r, reference[:3, :3])
        shift = float(np.linalg.norm(t[:3, 3] - reference[:3, 3]))
        ok_angle = angle <= self.max_angle_deg
        ok_shift = shift <= self.max_translation
        parts = [
            f"rotation differs by {_g(angle)}° (tolerance {_g(self.max_angle_deg)}°): "
            + ("ok" if ok_angle else "too large"),
            f"translation differs by {_g(shift)} (tolerance {_g(self.max_translation)}): "
            + ("ok" if ok_shift else "too large"),
        ]
        if not hidden and not ok_shift:
            parts[1] += (f" (expected [{', '.join(_g(x) for x in reference[:3, 3])}], got "
                         f"[{', '.join(_g(x) for x in t[:3, 3])}])")

        def ratio(err, bound):
            if bound > 0:
                return err / bound
            return 0.0 if err == 0 else math.inf

        error = max(ratio(angle, self.max_angle_deg), ratio(shift, self.max_translation))
        score = (ok_angle + ok_shift) / 2.0
        return Outcome(ok_angle and ok_shift, float(score), "; ".join(parts), float(error), 1.0)


def transforms(*, max_angle_deg: float, max_translation: float,
               rigid_tol: float = 1e-6) -> TransformComparator:
    """Compare 4 x 4 homogeneous rigid transforms ``[[R, t], [0, 1]]``.

    The student's matrix must be rigid to within ``rigid_tol`` (last row
    ``0 0 0 1``, ``RᵀR = I``, ``det R > 0``), or it fails with a message.
    Then the angle of ``R_student R_expectedᵀ`` must be at most
    ``max_angle_deg`` degrees and ``|t_student - t_expected|`` at most
    ``max_translation``.

    Returns
    -------
    TransformComparator
        Score: the fraction of the two criteria met. ``error``: the larger
        of ``angle / max_angle_deg`` and ``distance / max_translation``, so
        ``tolerance`` is 1 (the message gives the angle and the distance).
    """
    return TransformComparator(max_angle_deg=max_angle_deg, max_translation=max_translation,
                               rigid_tol=rigid_tol)


# --------------------------------------------------------------------------- #
# images                                                                      #
# --------------------------------------------------------------------------- #

class ImageComparator(Comparator):
    """Compare float images by maximum absolute error and PSNR."""

    __slots__ = ("max_abs", "min_psnr")

    def __init__(self, *, max_abs: float | None, min_psnr: float | None):
        self.max_abs = _check_tolerance(max_abs, "max_abs", allow_none=True)
        if min_psnr is not None:
            if isinstance(min_psnr, (bool, np.bool_)) or not isinstance(min_psnr, numbers.Real):
                raise TypeError(f"min_psnr must be a number of decibels, got {min_psnr!r}")
            min_psnr = float(min_psnr)
            if math.isnan(min_psnr):
                raise ValueError("min_psnr must not be NaN")
        self.min_psnr = min_psnr
        if self.max_abs is None and self.min_psnr is None:
            raise ValueError("give max_abs, min_psnr or both")

    def describe(self) -> str:
        parts = ["an image of the reference's shape"]
        if self.max_abs is not None:
            parts.append(f"every value within {_g(self.max_abs)}")
        if self.min_psnr is not None:
            parts.append(f"PSNR at least {_g(self.min_psnr)} dB (data range 1)")
        return "; ".join(parts)

    def _expected(self, expected):
        arr = _expected_array(expected)
        if arr.ndim not in (2, 3):
            raise ValueError(f"expected must be an (H, W) or (H, W, C) image, "
                             f"got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError("expected image contains NaN or infinite values")
        return arr.astype(np.float64)

    def _compare(self, student, reference, hidden):
        img = _student_array(student, "your image")
        if img.shape != reference.shape:
            msg = f"your image has shape {img.shape}, which differs from the expected shape"
            if not hidden:
                msg += f" {reference.shape}"
            raise _Reject(msg)
        img = img.astype(np.float64)
        bad = int(np.count_nonzero(~np.isfinite(img)))
        if bad:
            raise _Reject(f"your image has {bad} NaN or infinite value(s)")
        if img.size == 0:
            return Outcome(True, 1.0, "empty image, as expected", 0.0, self.max_abs)
        diff = np.abs(img - reference)
        max_abs = float(diff.max())
        mse = float(np.mean(diff**2))
        psnr = math.inf if mse == 0 else 10.0 * math.log10(1.0 / mse)
        parts, met = [], []
        if self.max_abs is not None:
            ok = max_abs <= self.max_abs
            met.append(ok)
            parts.append(f"max abs error {_g(max_abs)} (tolerance {_g(self.max_abs)}): "
                         + ("ok" if ok else "too large"))
        else:
            parts.append(f"max abs error {_g(max_abs)}")
        if self.min_psnr is not None:
            ok = psnr >= self.min_psnr
            met.append(ok)
            parts.append(f"PSNR {_g(psnr)} dB (minimum {_g(self.min_psnr)} dB): "
                         + ("ok" if ok else "too low"))
        if not all(met) and float(img.max()) > 2.0:
            parts.append("(your values go above 2: images hold floats in [0, 1])")
        return Outcome(all(met), sum(met) / len(met), "; ".join(parts), max_abs, self.max_abs)


def images(*, max_abs: float | None, min_psnr: float | None) -> ImageComparator:
    """Compare (H, W) or (H, W, C) float images.

    Parameters
    ----------
    max_abs : float or None
        Largest allowed absolute difference of any value (None: not checked).
    min_psnr : float or None
        Smallest allowed peak signal-to-noise ratio in dB,
        ``10 log10(1 / MSE)`` with data range 1 (``inf`` for identical
        images; None: not checked).

    Returns
    -------
    ImageComparator
        Shapes must match and the student's image must be finite. Score: the
        fraction of the criteria met. ``error``: the max abs difference;
        ``tolerance``: ``max_abs``.
    """
    return ImageComparator(max_abs=max_abs, min_psnr=min_psnr)
