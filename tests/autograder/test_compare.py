"""autograder.compare: tolerances, partial credit, invariances, hostile values, hidden cases."""

import dataclasses
import math

import numpy as np
import pytest

import volvis_ref as vr
from autograder import compare
from autograder.compare import Outcome
from volvis_ref.mesh import Mesh, Polylines

pv = pytest.importorskip("pyvista")


# --------------------------------------------------------------------------- #
# hostile student values                                                      #
# --------------------------------------------------------------------------- #

class Spy:
    """Records any attempt to use it: every dunder the grader might be tempted
    to call answers 'equal' and flags the test."""

    touched = []

    def _hit(self, name):
        Spy.touched.append(name)

    def __eq__(self, other):
        self._hit("__eq__")
        return True

    def __ne__(self, other):
        self._hit("__ne__")
        return False

    __hash__ = object.__hash__

    def __array__(self, *args, **kwargs):
        self._hit("__array__")
        return np.zeros(3)

    def __len__(self):
        self._hit("__len__")
        return 2

    def __iter__(self):
        self._hit("__iter__")
        return iter([np.zeros(3), np.zeros(3)])

    def __getitem__(self, i):
        self._hit("__getitem__")
        return np.zeros(3)

    def __float__(self):
        self._hit("__float__")
        return 0.0

    def __repr__(self):
        self._hit("__repr__")
        raise RuntimeError("repr called")

    __str__ = __repr__

    def __bool__(self):
        self._hit("__bool__")
        return True


class SneakyArray(np.ndarray):
    def __eq__(self, other):
        Spy.touched.append("SneakyArray.__eq__")
        return np.ones(np.shape(other), dtype=bool)


def _object_array():
    arr = np.empty(2, dtype=object)
    arr[0], arr[1] = Spy(), Spy()
    return arr


def _nested(depth):
    out = [0.0]
    for _ in range(depth):
        out = [out]
    return out


HOSTILE = {
    "always-equal object": lambda: Spy(),
    "ndarray subclass": lambda: np.zeros((2, 2)).view(SneakyArray),
    "masked array": lambda: np.ma.masked_array(np.zeros(3)),
    "object array": _object_array,
    "list of strings": lambda: ["a", "b"],
    "string array": lambda: np.array(["1.0", "2.0"]),
    "dict": lambda: {"vertices": np.zeros((3, 3))},
    "None": lambda: None,
    "string": lambda: "0.0",
    "bytes": lambda: b"\x00" * 8,
    "huge nested list": lambda: [[0.0] * 1000 for _ in range(1000)],
    "deeply nested list": lambda: _nested(5000),
    "huge int": lambda: 2**200,
    "complex": lambda: np.array([1 + 2j]),
    "structured array": lambda: np.zeros(3, dtype=[("x", float), ("y", float)]),
    "datetime array": lambda: np.array(["2020-01-01"], dtype="datetime64[D]"),
    "function": lambda: (lambda: 0),
    "tuple of spies": lambda: (Spy(), Spy()),
    "list with a spy": lambda: [np.zeros((3, 3)), Spy()],
    "set": lambda: {1.0, 2.0},
}


def _sphere_mesh(nsub=2, radius=1.0):
    return Mesh.from_pyvista(pv.Icosphere(radius=radius, nsub=nsub))


SQUARE = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]], dtype=float)

COMPARATORS = {
    "arrays": (lambda: compare.arrays(), lambda: np.array([[1.5, 2.5], [3.5, 4.5]])),
    "arrays-tuple": (lambda: compare.arrays(), lambda: (np.zeros(3), np.ones((2, 2)))),
    "arrays-scalar": (lambda: compare.arrays(), lambda: 2.5),
    "polylines": (lambda: compare.polylines(atol=1e-6), lambda: Polylines([SQUARE])),
    "meshes": (lambda: compare.meshes(hausdorff_tol=1e-3), lambda: _sphere_mesh(1)),
    "transforms": (lambda: compare.transforms(max_angle_deg=1, max_translation=0.1),
                   lambda: np.eye(4)),
    "images": (lambda: compare.images(max_abs=0.01, min_psnr=40),
               lambda: np.full((2, 2), 0.5)),
}


@pytest.mark.parametrize("kind", sorted(COMPARATORS))
@pytest.mark.parametrize("hostile", sorted(HOSTILE))
@pytest.mark.parametrize("hidden", [False, True])
def test_hostile_student_values_fail_cleanly(kind, hostile, hidden):
    make_cmp, make_expected = COMPARATORS[kind]
    student = HOSTILE[hostile]()
    Spy.touched.clear()
    out = make_cmp()(student, make_expected(), hidden=hidden)
    assert isinstance(out, Outcome)
    assert out.passed is False and out.score == 0.0
    assert isinstance(out.message, str) and out.message
    assert Spy.touched == []


@pytest.mark.parametrize("kind", sorted(COMPARATORS))
def test_equal_results_pass(kind):
    make_cmp, make_expected = COMPARATORS[kind]
    expected = make_expected()
    if isinstance(expected, Mesh):
        student = (np.array(expected.vertices), np.array(expected.faces))
    elif isinstance(expected, Polylines):
        student = [np.array(line) for line in expected]
    elif isinstance(expected, tuple):
        student = tuple(np.array(e) for e in expected)
    else:
        student = np.array(expected) if isinstance(expected, np.ndarray) else expected
    for hidden in (False, True):
        out = make_cmp()(student, expected, hidden=hidden)
        assert out.passed and out.score == 1.0, out.message


def test_outcome_is_frozen_and_hidden_is_keyword_only():
    out = Outcome(True, 1.0, "ok", 0.0, 1e-7)
    with pytest.raises(dataclasses.FrozenInstanceError):
        out.passed = False
    cmp = compare.arrays()
    with pytest.raises(TypeError):
        cmp(np.zeros(2), np.zeros(2), False)
    with pytest.raises(TypeError):
        cmp(np.zeros(2), np.zeros(2))
    with pytest.raises(TypeError, match="hidden"):
        cmp(np.zeros(2), np.zeros(2), hidden="no")


@pytest.mark.parametrize("factory, kwargs, exc", [
    (compare.arrays, {"rtol": -1.0}, ValueError),
    (compare.arrays, {"atol": math.nan}, ValueError),
    (compare.arrays, {"atol": "0"}, TypeError),
    (compare.arrays, {"rtol": None}, TypeError),
    (compare.polylines, {"atol": -1e-3}, ValueError),
    (compare.meshes, {"hausdorff_tol": math.inf}, ValueError),
    (compare.meshes, {"hausdorff_tol": 1.0, "area_rtol": -0.1}, ValueError),
    (compare.transforms, {"max_angle_deg": -1, "max_translation": 1}, ValueError),
    (compare.images, {"max_abs": None, "min_psnr": None}, ValueError),
    (compare.images, {"max_abs": 0.1, "min_psnr": "40"}, TypeError),
])
def test_factories_validate_their_tolerances(factory, kwargs, exc):
    with pytest.raises(exc):
        factory(**kwargs)


@pytest.mark.parametrize("cmp, words", [
    (compare.arrays(rtol=1e-5, atol=1e-8), ["1e-05", "1e-08", "NaN"]),
    (compare.arrays(check_dtype_kind=True, equal_nan=False), ["dtype", "NaN never"]),
    (compare.polylines(atol=0.001), ["0.001", "order", "direction"]),
    (compare.meshes(hausdorff_tol=0.02, area_rtol=0.05), ["0.02", "5%", "Euler"]),
    (compare.meshes(hausdorff_tol=0.02, topology=False), ["0.02"]),
    (compare.transforms(max_angle_deg=2, max_translation=0.5), ["2°", "0.5", "rigid"]),
    (compare.images(max_abs=0.01, min_psnr=35), ["0.01", "35 dB"]),
])
def test_describe_states_the_tolerances(cmp, words):
    text = cmp.describe()
    for w in words:
        assert w in text
    assert text in repr(cmp)


# --------------------------------------------------------------------------- #
# arrays                                                                      #
# --------------------------------------------------------------------------- #

def test_arrays_tolerance_edges():
    e = np.array([1.0, 2.0, -4.0, 100.0])
    cmp = compare.arrays(rtol=1e-3, atol=1e-6)
    tol = 1e-6 + 1e-3 * np.abs(e)
    assert cmp(e + 0.99 * tol, e, hidden=False).passed
    assert cmp(e - 0.99 * tol, e, hidden=False).passed
    out = cmp(e + 1.01 * tol, e, hidden=False)
    assert not out.passed and out.score == 0.0
    assert out.error == pytest.approx((1.01 * tol).max())
    s = e.copy()
    s[1] += 1.01 * tol[1]
    out = cmp(s, e, hidden=False)
    assert not out.passed and out.score == 0.75
    assert "1 of 4" in out.message and "index (1,)" in out.message
    assert out.tolerance == pytest.approx(tol[1])


def test_arrays_exact_comparison_and_integers():
    cmp = compare.arrays(rtol=0.0, atol=0.0)
    e = np.arange(6, dtype=np.int64).reshape(2, 3)
    assert cmp(e.copy(), e, hidden=False).passed
    assert cmp(e.astype(np.float32), e, hidden=False).passed
    s = e.copy()
    s[1, 2] += 1
    out = cmp(s, e, hidden=False)
    assert not out.passed and out.score == pytest.approx(5 / 6) and out.error == 1.0
    assert out.tolerance == 0.0
    big = np.array([2**62 + 1], dtype=np.int64)
    assert not cmp(big - 1, big, hidden=False).passed  # exact even beyond float precision


def test_arrays_partial_credit_fraction():
    e = np.zeros(10)
    s = np.zeros(10)
    s[:3] = 1.0
    out = compare.arrays(atol=0.5)(s, e, hidden=False)
    assert out.score == pytest.approx(0.7) and not out.passed


def test_arrays_shape_mismatch():
    e = np.zeros((7, 11))
    cmp = compare.arrays()
    out = cmp(np.zeros((7, 12)), e, hidden=False)
    assert not out.passed and out.score == 0.0
    assert "(7, 12)" in out.message and "(7, 11)" in out.message
    hid = cmp(np.zeros((7, 12)), e, hidden=True)
    assert "(7, 12)" in hid.message and "(7, 11)" not in hid.message
    assert not cmp(np.zeros(77), e, hidden=False).passed  # same size, other shape
    assert not cmp(np.zeros((1,)), 3.0, hidden=False).passed


@pytest.mark.parametrize("student", [3.0, 3, np.float64(3.0), np.float32(3.0), np.int16(3),
                                     np.array(3.0), True])
def test_arrays_scalars(student):
    expected = 1.0 if student is True else 3.0
    assert compare.arrays()(student, expected, hidden=False).passed
    assert compare.arrays()(student, np.float64(expected), hidden=True).passed


def test_arrays_nan_handling():
    e = np.array([1.0, np.nan, 3.0, np.nan])
    cmp = compare.arrays()
    assert cmp(e.copy(), e, hidden=False).passed
    s = np.array([np.nan, 2.0, 3.0, np.nan])
    out = cmp(s, e, hidden=False)
    assert not out.passed and out.score == 0.5
    assert "1 element(s) with NaN where a number is expected (first at index (0,))" in out.message
    assert "1 element(s) with a number where NaN is expected (first at index (1,))" in out.message
    hid = cmp(s, e, hidden=True)
    assert "NaN where a number" in hid.message and "index" not in hid.message
    strict = compare.arrays(equal_nan=False)
    out = strict(e.copy(), e, hidden=False)
    assert not out.passed and out.score == 0.5 and "NaN never matches" in out.message
    all_nan = cmp(np.full(4, np.nan), e, hidden=False)
    assert not all_nan.passed and all_nan.score == 0.5


def test_arrays_infinities():
    e = np.array([np.inf, -np.inf, 1.0])
    cmp = compare.arrays()
    assert cmp(e.copy(), e, hidden=False).passed
    out = cmp(np.array([1e300, -np.inf, 1.0]), e, hidden=False)
    assert not out.passed and out.score == pytest.approx(2 / 3)
    out = cmp(np.array([np.inf, -np.inf, np.inf]), e, hidden=False)
    assert not out.passed and out.error == math.inf


def test_arrays_dtype_kind():
    e = np.arange(4, dtype=np.int32)
    loose = compare.arrays()
    strict = compare.arrays(check_dtype_kind=True)
    assert loose(e.astype(float), e, hidden=False).passed
    assert strict(e.astype(np.int64), e, hidden=False).passed
    out = strict(e.astype(float), e, hidden=False)
    assert not out.passed and "signed integer" in out.message
    assert not strict(e.astype(np.uint32), e, hidden=False).passed
    hid = strict(e.astype(float), e, hidden=True)
    assert "float64" in hid.message and "signed integer" not in hid.message


def test_arrays_empty():
    assert compare.arrays()(np.zeros((0, 3)), np.zeros((0, 3)), hidden=False).passed
    assert not compare.arrays()(np.zeros((0, 2)), np.zeros((0, 3)), hidden=False).passed


def test_arrays_tuples():
    e = (np.array([1.0, 2.0]), np.array([[0, 1], [2, 3]]))
    cmp = compare.arrays()
    assert cmp((e[0].copy(), e[1].copy()), e, hidden=False).passed
    assert cmp([e[0].copy(), e[1].copy()], list(e), hidden=False).passed
    out = cmp((e[0].copy(), np.array([[0, 1], [2, 4]])), e, hidden=False)
    assert not out.passed and out.score == pytest.approx((1 + 0.75) / 2)
    assert "item 1" in out.message
    out = cmp((e[0].copy(), np.zeros(3)), e, hidden=False)
    assert not out.passed and out.score == 0.5
    out = cmp((e[0].copy(),), e, hidden=False)
    assert not out.passed and out.score == 0.0 and "1 item" in out.message
    out = cmp(e[0].copy(), e, hidden=False)
    assert not out.passed and "list or tuple" in out.message
    out = cmp((e[0].copy(), "x"), e, hidden=False)
    assert not out.passed and "item 1" in out.message


def test_arrays_inputs_not_modified():
    e = np.array([1.0, np.nan, 3.0])
    s = np.array([1.0, np.nan, 3.5])
    e0, s0 = e.copy(), s.copy()
    compare.arrays()(s, e, hidden=False)
    np.testing.assert_array_equal(e, e0)
    np.testing.assert_array_equal(s, s0)


# --------------------------------------------------------------------------- #
# hidden messages never reveal expected values                                #
# --------------------------------------------------------------------------- #

def _number_spellings(values):
    out = set()
    for v in np.asarray(values, dtype=float).ravel():
        if not np.isfinite(v):
            continue
        for fmt in ("{!r}", "{:.4g}", "{:.3g}", "{:.6g}", "{:.2f}", "{:g}"):
            out.add(fmt.format(float(v)))
    return out


def _assert_hides(message, values):
    for text in _number_spellings(values):
        assert text not in message, (text, message)
    assert "expected [" not in message and "(expected" not in message


def test_hidden_arrays_message_hides_expected_values():
    rng = np.random.default_rng(0)
    e = rng.uniform(10, 20, (3, 4)) + 0.123456789
    s = e + rng.normal(scale=1e-3, size=e.shape)
    cmp = compare.arrays(rtol=1e-5)
    visible = cmp(s, e, hidden=False)
    assert any(t in visible.message for t in _number_spellings(e))  # the check can fail
    hid = cmp(s, e, hidden=True)
    assert not hid.passed
    _assert_hides(hid.message, e)
    assert hid.tolerance is None and hid.error == visible.error
    _assert_hides(cmp(s[:2], e, hidden=True).message, e)
    _assert_hides(cmp((s, s), (e, e), hidden=True).message, e)


def test_hidden_polylines_message_hides_expected_lines():
    line = np.array([[1.2345, 6.789], [2.3456, 7.891], [3.4567, 8.912]])
    cmp = compare.polylines(atol=1e-3)
    visible = cmp([line + 0.5], [line], hidden=False)
    assert "starting at" in visible.message
    hid = cmp([line + 0.5], [line], hidden=True)
    assert not hid.passed
    _assert_hides(hid.message, line)


def test_hidden_mesh_message_hides_expected_measures():
    ref = _sphere_mesh(2, radius=1.37)
    student = (np.array(ref.vertices[:, ::-1]) * 1.1, np.array(ref.faces[:-1]))
    cmp = compare.meshes(hausdorff_tol=1e-3)
    visible = cmp(student, ref, hidden=False)
    assert "(expected" in visible.message
    hid = cmp(student, ref, hidden=True)
    assert not hid.passed
    _assert_hides(hid.message, [ref.area()])
    assert "differs from the reference" in hid.message


def test_hidden_transform_message_hides_expected_translation():
    e = np.eye(4)
    e[:3, 3] = [1.2345, -6.789, 3.21]
    cmp = compare.transforms(max_angle_deg=1, max_translation=0.01)
    assert "expected [" in cmp(np.eye(4), e, hidden=False).message
    hid = cmp(np.eye(4), e, hidden=True)
    _assert_hides(hid.message, e[:3, 3])


def test_hidden_image_message_hides_expected_shape():
    cmp = compare.images(max_abs=0.1, min_psnr=None)
    hid = cmp(np.zeros((13, 17)), np.zeros((13, 19)), hidden=True)
    assert not hid.passed and "(13, 17)" in hid.message and "(13, 19)" not in hid.message


# --------------------------------------------------------------------------- #
# polylines                                                                   #
# --------------------------------------------------------------------------- #

def _shift_closed(line, k):
    ring = np.roll(line[:-1], k, axis=0)
    return np.vstack([ring, ring[:1]])


def _lines(rng, n_lines=5):
    out = []
    for i in range(n_lines):
        m = int(rng.integers(3, 9))
        t = np.linspace(0, 2 * np.pi, m, endpoint=False)
        ring = np.stack([np.cos(t), np.sin(t)], 1) * (i + 1) + rng.normal(size=2)
        out.append(np.vstack([ring, ring[:1]]))
        out.append(rng.normal(size=(int(rng.integers(2, 7)), 2)) + 10 * i)
    return out


@pytest.mark.parametrize("seed", range(5))
def test_polylines_invariant_to_order_orientation_and_start(seed):
    rng = np.random.default_rng(seed)
    expected = Polylines(_lines(rng))
    student = []
    for line, closed in zip(expected, expected.closed):
        line = np.array(line)
        if rng.random() < 0.5:
            line = line[::-1]
        if closed:
            line = _shift_closed(line, int(rng.integers(0, line.shape[0] - 1)))
        student.append(line)
    student = [student[i] for i in rng.permutation(len(student))]
    out = compare.polylines(atol=1e-9)(student, expected, hidden=False)
    assert out.passed and out.score == 1.0, out.message
    assert out.error == pytest.approx(0.0, abs=1e-12)
    # a list of arrays works as the reference too
    assert compare.polylines(atol=1e-9)(student, list(expected), hidden=True).passed


def test_polylines_tolerance_edges():
    atol = 1e-3
    cmp = compare.polylines(atol=atol)
    line = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    push = np.array([[0.0, 1.0], [0.0, 0.0], [0.0, 0.0]])
    out = cmp([line + 0.99 * atol * push], [line], hidden=False)
    assert out.passed and out.error == pytest.approx(0.99 * atol)
    out = cmp([line + 1.01 * atol * push], [line], hidden=False)
    assert not out.passed and out.score == 0.0
    assert "1 missing" in out.message and "1 extra" in out.message
    closed = _shift_closed(SQUARE, 2)
    jitter = closed + np.array([0.0, 0.99 * atol])
    assert cmp([jitter], [SQUARE], hidden=False).passed
    assert not cmp([closed + np.array([0.0, 1.01 * atol])], [SQUARE], hidden=False).passed


def test_polylines_closedness_and_point_count_must_match():
    cmp = compare.polylines(atol=1e-6)
    out = cmp([SQUARE[:-1]], [SQUARE], hidden=False)  # open path over the same points
    assert not out.passed
    dense = np.vstack([SQUARE[:1], [[0.5, 0.0]], SQUARE[1:]])
    assert not cmp([dense], [SQUARE], hidden=False).passed
    assert cmp([SQUARE[:-1]], [SQUARE[:-1]], hidden=False).passed
    near_closed = SQUARE.copy()
    near_closed[-1] += 1e-7  # closes within atol
    assert cmp([near_closed], [SQUARE], hidden=False).passed


def test_polylines_partial_credit_and_counts():
    rng = np.random.default_rng(1)
    lines = _lines(rng, 2)[:3]
    cmp = compare.polylines(atol=1e-6)
    out = cmp(lines[:2], lines, hidden=False)
    assert not out.passed and out.score == pytest.approx(2 / 3)
    assert "2 of 3" in out.message and "1 missing" in out.message
    extra = lines + [np.array([[50.0, 50.0], [51.0, 51.0]])]
    out = cmp(extra, lines, hidden=False)
    assert not out.passed and out.score == pytest.approx(3 / 4)
    assert "1 extra" in out.message and "your line(s) 3" in out.message
    out = cmp(lines + [lines[0]], lines, hidden=False)  # a duplicate is an extra line
    assert not out.passed and "1 extra" in out.message
    assert cmp([], [], hidden=False).passed
    out = cmp([], lines, hidden=False)
    assert not out.passed and out.score == 0.0 and out.error is None
    assert not cmp(lines, [], hidden=False).passed


def test_polylines_maximum_matching_not_greedy():
    # E0 is within tolerance of S0 and S1, E1 only of S0: a greedy match of
    # E0 with its nearest line S0 would leave E1 unmatched
    base = np.array([[0.0, 0.0], [1.0, 0.0]])
    up = np.array([0.0, 1.0])
    expected = [base, base - 0.9 * up]
    student = [base - 0.45 * up, base + 0.6 * up]
    out = compare.polylines(atol=1.0)(student, expected, hidden=False)
    assert out.passed, out.message


def test_polylines_in_3d_and_identical_lines():
    line = np.array([[0.0, 0, 0], [1, 2, 3], [4, 5, 6.0]])
    cmp = compare.polylines(atol=1e-9)
    assert cmp([line[::-1], line], [line, line], hidden=False).passed
    out = cmp([line[:, :2]], [line], hidden=False)
    assert not out.passed and "(n, 3)" in out.message


@pytest.mark.parametrize("student, words", [
    ([np.zeros((1, 2))], "at least 2"),
    ([np.array([[0.0, np.nan], [1.0, 1.0]])], "NaN"),
    ([np.zeros(4)], "(n, 2)"),
    ([np.zeros((3, 2), dtype=bool)], "dtype bool"),
    (np.zeros((3, 2)), "list or tuple"),
    ([SQUARE, "line"], "line 1"),
])
def test_polylines_bad_student_lines(student, words):
    out = compare.polylines(atol=1e-6)(student, [SQUARE], hidden=False)
    assert not out.passed and out.score == 0.0 and words in out.message


def test_polylines_long_closed_line_is_fast():
    t = np.linspace(0, 2 * np.pi, 20000, endpoint=False)
    ring = np.stack([np.cos(t), np.sin(t)], 1)
    line = np.vstack([ring, ring[:1]])
    out = compare.polylines(atol=1e-9)([_shift_closed(line, 12345)[::-1]], [line], hidden=False)
    assert out.passed


# --------------------------------------------------------------------------- #
# meshes                                                                      #
# --------------------------------------------------------------------------- #

@pytest.fixture(scope="module")
def sphere():
    return _sphere_mesh(3, radius=2.0)


def test_meshes_invariant_to_vertex_and_face_order(sphere):
    rng = np.random.default_rng(0)
    perm = rng.permutation(sphere.n_vertices)
    inverse = np.argsort(perm)
    faces = inverse[np.array(sphere.faces)]
    faces = np.roll(faces, 1, axis=1)[rng.permutation(sphere.n_faces)]
    student = (np.array(sphere.vertices)[perm], faces)
    cmp = compare.meshes(hausdorff_tol=1e-9)
    out = cmp(student, sphere, hidden=False)
    assert out.passed and out.score == 1.0, out.message
    assert cmp(student, (sphere.vertices, sphere.faces), hidden=True).passed
    assert "Euler characteristic = 2: ok" in out.message


def test_meshes_hausdorff_tolerance_edges(sphere):
    tol = 1e-2
    cmp = compare.meshes(hausdorff_tol=tol)
    f = np.array(sphere.faces)
    inside = cmp((np.array(sphere.vertices) + [0.99 * tol, 0, 0], f), sphere, hidden=False)
    assert inside.passed and inside.error == pytest.approx(0.99 * tol, rel=0.02)
    outside = cmp((np.array(sphere.vertices) + [1.5 * tol, 0, 0], f), sphere, hidden=False)
    assert not outside.passed
    assert outside.score == pytest.approx(6 / 7)
    assert "too large" in outside.message and outside.tolerance == tol


def test_meshes_area_criterion(sphere):
    cmp = compare.meshes(hausdorff_tol=1.0, area_rtol=0.01)
    f = np.array(sphere.faces)
    assert cmp((np.array(sphere.vertices) * 1.004, f), sphere, hidden=False).passed  # +0.8%
    out = cmp((np.array(sphere.vertices) * 1.006, f), sphere, hidden=False)  # +1.2%
    assert not out.passed and out.score == pytest.approx(6 / 7)
    assert "area" in out.message and "differs" in out.message


def test_meshes_topology_criteria(sphere):
    cmp = compare.meshes(hausdorff_tol=1.0, area_rtol=0.5)
    holed = (np.array(sphere.vertices), np.array(sphere.faces[1:]))
    out = cmp(holed, sphere, hidden=False)
    assert not out.passed
    assert "Euler characteristic = 1 (expected 2)" in out.message
    assert "boundary loops = 1 (expected 0)" in out.message
    assert out.score == pytest.approx(5 / 7)
    assert compare.meshes(hausdorff_tol=1.0, area_rtol=0.5, topology=False)(
        holed, sphere, hidden=False).passed
    two = (np.concatenate([sphere.vertices, sphere.vertices + 10]),
           np.concatenate([sphere.faces, sphere.faces + sphere.n_vertices]))
    out = compare.meshes(hausdorff_tol=100.0, area_rtol=1.5)(two, sphere, hidden=False)
    assert "connected components = 2 (expected 1)" in out.message
    assert "Euler characteristic = 4 (expected 2)" in out.message


def test_meshes_reversed_winding_fails(sphere):
    cmp = compare.meshes(hausdorff_tol=1e-9)
    f = np.array(sphere.faces)
    for hidden in (False, True):
        out = cmp((np.array(sphere.vertices), f[:, ::-1].copy()), sphere, hidden=hidden)
        assert not out.passed and out.score == pytest.approx(6 / 7)
        assert (f"faces wound the wrong way: {sphere.n_faces} of {sphere.n_faces} faces point "
                "inwards") in out.message
        assert "(tolerance 1e-09): ok" in out.message
        assert "Euler characteristic = 2: ok" in out.message
    # the same without the orientation criterion (the old comparator's verdict)
    assert compare.meshes(hausdorff_tol=1e-9, orientation=False)(
        (np.array(sphere.vertices), f[:, ::-1].copy()), sphere, hidden=False).passed


def test_meshes_half_flipped_winding_fails(sphere):
    # a table that forgets to flip some cases: a part of the faces wound backwards
    cmp = compare.meshes(hausdorff_tol=1e-9)
    f = np.array(sphere.faces)
    flip = sphere.vertices[f].mean(axis=1)[:, 2] > 0.3  # a cap
    f[flip] = f[flip][:, ::-1]
    out = cmp((np.array(sphere.vertices), f), sphere, hidden=False)
    n_flip = int(flip.sum())
    assert 0 < n_flip < sphere.n_faces
    assert not out.passed and out.score == pytest.approx(6 / 7)
    assert (f"faces wound the wrong way: {n_flip} of {sphere.n_faces} faces point inwards"
            in out.message)
    assert "not consistently oriented" in out.message
    assert not Mesh(sphere.vertices, f).is_oriented()


def test_meshes_orientation_checked_face_by_face(sphere):
    # a single face flipped is enough to fail; its neighbours' edges are inconsistent
    f = np.array(sphere.faces)
    f[17] = f[17][::-1]
    out = compare.meshes(hausdorff_tol=1e-9)((np.array(sphere.vertices), f), sphere, hidden=False)
    assert not out.passed
    assert f"1 of {sphere.n_faces} faces point inwards" in out.message
    assert "3 edge(s) are traversed in the same direction" in out.message


def test_meshes_correct_orientation_passes_in_any_vertex_and_face_order(sphere):
    rng = np.random.default_rng(5)
    perm = rng.permutation(sphere.n_vertices)
    faces = np.argsort(perm)[np.array(sphere.faces)]
    shift = rng.integers(0, 3, sphere.n_faces)  # rotate each face cyclically by its own amount
    faces = np.stack([np.roll(row, s) for row, s in zip(faces, shift)])[
        rng.permutation(sphere.n_faces)]
    for hidden in (False, True):
        out = compare.meshes(hausdorff_tol=1e-9)((np.array(sphere.vertices)[perm], faces),
                                                  sphere, hidden=hidden)
        assert out.passed and out.score == 1.0, out.message
        assert f"orientation: {sphere.n_faces} faces wound like the reference's: ok" \
            in out.message


def test_meshes_orientation_of_an_open_surface():
    # an open surface (no volume): the per-face check still tells the sides apart
    grid = np.stack(np.meshgrid(np.arange(12.0), np.arange(11.0), np.arange(10.0),
                                indexing="ij"), -1)
    volume = -np.linalg.norm(grid - [0.3, -0.2, 0.1], axis=-1)
    ref = vr.contour.marching_cubes(volume, -6.5, normals=False)
    assert len(ref.boundary_loops()) == 1
    cmp = compare.meshes(hausdorff_tol=1e-9)
    v, f = np.array(ref.vertices), np.array(ref.faces)
    assert cmp((v, f), ref, hidden=False).passed
    out = cmp((v, f[:, ::-1].copy()), ref, hidden=False)
    assert not out.passed and "faces wound the wrong way" in out.message


def test_meshes_degenerate_faces_do_not_count_for_orientation(sphere):
    # a zero-area face (repeated vertex) has no normal: it is neither right nor wrong
    v, f = np.array(sphere.vertices), np.array(sphere.faces)
    extra = np.concatenate([f, [[f[0, 0], f[0, 0], f[0, 1]]]])  # along an edge of face 0
    out = compare.meshes(hausdorff_tol=1e-9, topology=False)((v, extra), sphere, hidden=False)
    assert out.passed, out.message
    assert f"orientation: {sphere.n_faces} faces wound like the reference's" in out.message


def test_meshes_describe_mentions_orientation():
    assert "oriented" in compare.meshes(hausdorff_tol=0.1).describe()
    assert "oriented" not in compare.meshes(hausdorff_tol=0.1, orientation=False).describe()


def test_meshes_empty_student(sphere):
    out = compare.meshes(hausdorff_tol=1.0)((np.empty((0, 3)), np.empty((0, 3), dtype=np.int64)),
                                          sphere, hidden=False)
    assert not out.passed and out.error == math.inf


@pytest.mark.parametrize("student, words", [
    ((np.zeros((3, 3)),), "1 item"),
    ((np.zeros((3, 3)), np.zeros((1, 3)), np.zeros(3)), "3 item"),
    ((np.zeros((3, 3)), np.array([[0.0, 1.0, 2.0]])), "faces has dtype float64"),
    ((np.zeros((3, 3)), np.array([[0, 1, 3]])), "outside 0..2"),
    ((np.zeros((3, 3)), np.array([[0, -1, 2]])), "outside 0..2"),
    ((np.zeros((3, 2)), np.array([[0, 1, 2]])), "(n, 3)"),
    ((np.zeros((3, 3)), np.array([0, 1, 2])), "(m, 3)"),
    ((np.full((3, 3), np.nan), np.array([[0, 1, 2]])), "NaN"),
    ((np.zeros((3, 3)), [[0, 1, 2]]), "faces is a list"),
    ({"vertices": 1}, "list or tuple"),
])
def test_meshes_bad_student(student, words, sphere):
    out = compare.meshes(hausdorff_tol=1.0)(student, sphere, hidden=False)
    assert not out.passed and out.score == 0.0 and words in out.message, out.message


def test_meshes_student_arrays_not_modified(sphere):
    v, f = np.array(sphere.vertices), np.array(sphere.faces)
    v0, f0 = v.copy(), f.copy()
    compare.meshes(hausdorff_tol=1.0)((v, f), sphere, hidden=False)
    np.testing.assert_array_equal(v, v0)
    np.testing.assert_array_equal(f, f0)


# --------------------------------------------------------------------------- #
# transforms                                                                  #
# --------------------------------------------------------------------------- #

def _rotation(axis, angle_deg):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    a = math.radians(angle_deg)
    return np.eye(3) + math.sin(a) * k + (1 - math.cos(a)) * k @ k


def _rigid(r, t):
    m = np.eye(4)
    m[:3, :3], m[:3, 3] = r, t
    return m


@pytest.mark.parametrize("angle", [1e-6, 0.3, 5.0, 90.0, 179.0])
def test_transforms_measure_the_relative_rotation(angle):
    rng = np.random.default_rng(int(angle * 10))
    r_e = _rotation(rng.normal(size=3), rng.uniform(0, 180))
    r_s = _rotation(rng.normal(size=3), angle) @ r_e
    e = _rigid(r_e, [1.0, 2.0, 3.0])
    cmp = compare.transforms(max_angle_deg=angle * 1.01, max_translation=1e-9)
    out = cmp(_rigid(r_s, [1.0, 2.0, 3.0]), e, hidden=False)
    assert out.passed, out.message
    assert out.error == pytest.approx(1 / 1.01, rel=1e-6)
    tight = compare.transforms(max_angle_deg=angle * 0.99, max_translation=1e-9)
    out = tight(_rigid(r_s, [1.0, 2.0, 3.0]), e, hidden=False)
    assert not out.passed and out.score == 0.5


def test_transforms_translation_edges():
    e = _rigid(_rotation([0, 0, 1], 30), [0.5, -1.0, 2.0])
    cmp = compare.transforms(max_angle_deg=0.1, max_translation=0.1)
    s = e.copy()
    s[:3, 3] += [0.0, 0.099, 0.0]
    assert cmp(s, e, hidden=False).passed
    s[:3, 3] += [0.0, 0.002, 0.0]
    out = cmp(s, e, hidden=False)
    assert not out.passed and out.score == 0.5 and "translation differs by 0.101" in out.message
    s[:3, :3] = _rotation([1, 0, 0], 1.0) @ e[:3, :3]
    assert cmp(s, e, hidden=False).score == 0.0


@pytest.mark.parametrize("student, words", [
    (np.diag([2.0, 1.0, 1.0, 1.0]), "not a rotation"),
    (np.diag([1.0, 1.0, -1.0, 1.0]), "reflection"),
    (np.array([[1.0, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0.1, 0, 0, 1]]), "last row"),
    (np.eye(3), "4 x 4"),
    (np.full((4, 4), np.nan), "NaN"),
    (np.eye(4).tolist(), "list"),
])
def test_transforms_reject_non_rigid(student, words):
    out = compare.transforms(max_angle_deg=1, max_translation=1)(student, np.eye(4), hidden=True)
    assert not out.passed and out.score == 0.0 and words in out.message, out.message


def test_transforms_accept_nearly_orthonormal():
    r = _rotation([1, 2, 3], 40) + 1e-9
    assert compare.transforms(max_angle_deg=1e-3, max_translation=1e-6)(
        _rigid(r, [0, 0, 0]), _rigid(_rotation([1, 2, 3], 40), [0, 0, 0]), hidden=False).passed


# --------------------------------------------------------------------------- #
# images                                                                      #
# --------------------------------------------------------------------------- #

def test_images_psnr_and_max_abs():
    rng = np.random.default_rng(0)
    e = rng.random((8, 9, 4))
    cmp = compare.images(max_abs=0.01, min_psnr=45.0)
    out = cmp(e.copy(), e, hidden=False)
    assert out.passed and "PSNR inf dB" in out.message
    d = 0.005  # constant offset: PSNR = -20 log10(d) = 46.02 dB
    out = cmp(e + d, e, hidden=False)
    assert out.passed and out.error == pytest.approx(d)
    assert f"PSNR {-20 * math.log10(d):.4g} dB" in out.message
    out = cmp(e + 0.006, e, hidden=False)  # 44.4 dB
    assert not out.passed and out.score == 0.5 and "too low" in out.message
    s = e.copy()
    s[0, 0, 0] += 0.02  # one bad value: max abs fails, PSNR fine
    out = cmp(s, e, hidden=False)
    assert not out.passed and out.score == 0.5 and "too large" in out.message


def test_images_optional_criteria_and_grey():
    e = np.full((5, 5), 0.25)
    assert compare.images(max_abs=None, min_psnr=20)(e + 0.05, e, hidden=False).passed
    assert compare.images(max_abs=0.1, min_psnr=None)(e + 0.05, e, hidden=False).passed
    assert not compare.images(max_abs=0.01, min_psnr=None)(e + 0.05, e, hidden=False).passed


def test_images_bad_student():
    e = np.full((5, 5, 3), 0.5)
    cmp = compare.images(max_abs=0.01, min_psnr=30)
    out = cmp(np.full((5, 5, 3), np.nan), e, hidden=False)
    assert not out.passed and "NaN" in out.message
    out = cmp(np.zeros((5, 5)), e, hidden=False)
    assert not out.passed and "(5, 5, 3)" in out.message
    out = cmp((e * 255).astype(np.uint8), e, hidden=False)
    assert not out.passed and "[0, 1]" in out.message


def test_meshes_misoriented_edge_count_agrees_with_is_oriented(sphere):
    from autograder.compare import _misoriented_edges

    rng = np.random.default_rng(11)
    f = np.array(sphere.faces)
    assert _misoriented_edges(sphere) == 0
    for n_flip in (1, 5, 40):
        g = f.copy()
        flip = rng.choice(len(g), n_flip, replace=False)
        g[flip] = g[flip][:, ::-1]
        mesh = Mesh(sphere.vertices, g)
        count = _misoriented_edges(mesh)
        assert count > 0 and not mesh.is_oriented()
        assert count <= 3 * n_flip
    assert _misoriented_edges(Mesh(sphere.vertices, f[:, ::-1])) == 0  # reversed, but consistent
