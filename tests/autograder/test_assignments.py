"""The assignment registry and the declarative task format."""

from pathlib import Path

import numpy as np
import pytest

import autograder.assignments
from autograder.assignments import (
    ASSIGNMENT_MODULES,
    Assignment,
    Case,
    Task,
    assignment_names,
    case,
    get_assignment,
    get_task,
    hidden_case,
    random_case,
    task_names,
)
from autograder.grade import expected_values
from autograder.secret import case_seed

ALL_TASKS = [(a, t.name) for a in assignment_names() for t in get_assignment(a).tasks]
ASSIGNMENTS_FOLDER = Path(autograder.assignments.__file__).parent


def test_registry_has_every_assignment_module_and_every_task_once():
    modules = {p.stem for p in ASSIGNMENTS_FOLDER.glob("*.py") if p.stem != "__init__"}
    assert set(ASSIGNMENT_MODULES.values()) == modules
    lessons = [get_assignment(a).lesson for a in assignment_names()]
    assert lessons == sorted(lessons), "assignments are listed in course order"
    names = [t for _, t in ALL_TASKS]
    assert len(names) == len(set(names)) == len(task_names())
    assert all(get_assignment(a).tasks for a in assignment_names())


@pytest.mark.parametrize("assignment, task", ALL_TASKS)
def test_lookup_by_task_name(assignment, task):
    a, t = get_task(task)
    assert a.name == assignment and t.name == task
    assert t.signature.startswith(task + "(")


@pytest.mark.parametrize("assignment, task", ALL_TASKS)
def test_every_task_has_visible_and_hidden_cases_with_working_references(
        assignment, task, course_secret):
    a, t = get_task(task)
    visible = [c for c in t.cases if not c.hidden]
    hidden = [c for c in t.cases if c.hidden]
    assert len(visible) >= 2 and len(hidden) >= 1
    assert t.time_limit > 0 and t.points > 0
    for c in t.cases:
        # a hidden case: two students' variants
        seeds = ([case_seed(course_secret, assignment, t.name, c.name, who)
                  for who in ("alice", "bob")] if c.hidden else [None])
        for seed in seeds:
            args, expected = expected_values(t, c, seed)
            assert not isinstance(expected, Exception), (c.name, expected)
            assert len(args) == len(t.args)
            # building twice gives the same inputs (seeded), as fresh objects
            again = t.arguments(c.build(seed))
            for x, y in zip(args, again):
                if isinstance(x, np.ndarray):
                    assert x is not y
                    np.testing.assert_array_equal(x, y)


def test_references_never_see_the_arrays_sent_to_students():
    _, t = get_task("trilinear")
    c = t.cases[0]
    args, expected = expected_values(t, c)
    with pytest.raises(ValueError, match="read-only"):
        args[0][...] = -1.0
    assert not np.shares_memory(args[0], expected)


def test_unknown_names_are_clear():
    with pytest.raises(ValueError, match="did you mean 'trilinear'"):
        get_task("trilinaer")
    with pytest.raises(ValueError, match="assignment must be one of"):
        get_assignment("nope")
    with pytest.raises(KeyError, match="has no task"):
        get_assignment("grids").task("lerp")


def test_task_format_is_validated():
    ref = lambda x: x  # noqa: E731
    cmp = lambda s, e, *, hidden: None  # noqa: E731
    with pytest.raises(ValueError, match="signature"):
        Task("not a signature", reference=ref, cases=[case("a", x=1.0)], compare=cmp)
    with pytest.raises(ValueError, match="visible case"):
        Task("f(x)", reference=ref, cases=[hidden_case("a", make=lambda rng: dict(x=1.0))],
             compare=cmp)
    with pytest.raises(ValueError, match="unique"):
        Task("f(x)", reference=ref, cases=[case("a", x=1.0), case("a", x=2.0)], compare=cmp)
    with pytest.raises(ValueError, match="exactly one"):
        Case("a")
    with pytest.raises(ValueError, match="seed"):
        Case("a", make=lambda rng: {})
    # hidden cases are generators without fixed inputs or seeds
    with pytest.raises(ValueError, match="hidden_case"):
        case("a", hidden=True, x=1.0)
    with pytest.raises(ValueError, match="hidden_case"):
        random_case("a", hidden=True, seed=1, make=lambda rng: {})
    with pytest.raises(ValueError, match="hidden_case"):
        Case("a", inputs={"x": 1.0}, hidden=True)
    with pytest.raises(ValueError, match="hidden_case"):
        Case("a", make=lambda rng: {}, seed=3, hidden=True)
    t = Task("f(x, y)", reference=ref, cases=[case("a", x=1.0, y=2.0)], compare=cmp)
    assert t.name == "f" and t.args == ("x", "y")
    with pytest.raises(ValueError, match="do not match"):
        t.arguments({"x": 1.0})
    with pytest.raises(ValueError, match="unique"):
        Assignment("x", tasks=[t, t])


def test_random_cases_are_seeded():
    c = random_case("r", seed=5, make=lambda rng: dict(x=rng.random(3)))
    np.testing.assert_array_equal(c.build()["x"], c.build()["x"])
    with pytest.raises(ValueError, match="takes no seed"):
        c.build(7)


def test_hidden_cases_are_built_from_the_seed_they_are_given():
    c = hidden_case("h", make=lambda rng: dict(x=rng.random(3)))
    assert c.hidden and c.seed is None and c.inputs is None
    with pytest.raises(ValueError, match="course secret"):
        c.build()
    np.testing.assert_array_equal(c.build(2**200 + 1)["x"], c.build(2**200 + 1)["x"])
    assert not np.array_equal(c.build(1)["x"], c.build(2)["x"])


def test_lists_of_numbers_become_float_arrays():
    c = case("a", x=[1, 2, 3], axes=[np.zeros(2), np.ones(3)], shape=(2, 3))
    built = c.build()
    assert built["x"].dtype == np.float64
    assert isinstance(built["axes"], list) and len(built["axes"]) == 2
    assert built["shape"] == (2, 3)


# ------------------------------------------------------------------ cases that catch bugs

@pytest.mark.parametrize("assignment, task", ALL_TASKS)
def test_cases_pass_fresh_writeable_arrays(assignment, task, course_secret):
    """A submission that writes into its inputs can be caught only if it may write."""
    _, t = get_task(task)
    for c in t.cases:
        seed = case_seed(course_secret, assignment, t.name, c.name, "alice") if c.hidden else None
        first, second = t.arguments(c.build(seed)), t.arguments(c.build(seed))
        for value, again in zip(first, second):
            # lists of arrays (grids' axes) are sent as arrays too; top-level arrays are
            # fresh, writeable objects at every build
            if isinstance(value, np.ndarray):
                assert value.flags.writeable, (c.name, "read-only input")
                assert value is not again and not np.shares_memory(value, again), c.name


def _visible(task):
    _, t = get_task(task)
    return {c.name: c.build() for c in t.visible_cases()}


def test_documented_edge_cases_are_visible():
    ms = _visible("ms_case_index")
    assert any(np.any(inp["image"] == inp["level"]) for inp in ms.values())
    edges = _visible("ms_edge_vertex")
    assert any(np.any(inp["f0"] > inp["f1"]) for inp in edges.values())
    assert any(np.any(inp["f0"] == inp["level"]) for inp in edges.values())
    lines = _visible("marching_squares")
    on_level = [inp["image"] for inp in lines.values() if np.any(inp["image"] == inp["level"])]
    assert on_level and any(im.shape[0] != im.shape[1] for im in on_level)
    assert any(not np.array_equal(im, im.T) if im.shape[0] == im.shape[1] else True
               for im in on_level)
    rays = _visible("ray_box_intersection")
    zero = [inp for inp in rays.values() if np.any(np.asarray(inp["direction"]) == 0)]
    on_face = [inp for inp in zero
               if np.any((np.asarray(inp["direction"]) == 0)
                         & ((np.asarray(inp["origin"]) == inp["lo"])
                            | (np.asarray(inp["origin"]) == inp["hi"])))]
    assert on_face, "no ray with d = 0 on a slab face"
    samples = _visible("trilinear_sample")
    assert any(np.any(np.asarray(inp["point"]) < 0) for inp in samples.values())
    assert any(np.asarray(inp["volume"]).dtype == np.float32 for inp in samples.values())
    assert any(len(inp["samples_rgba"]) == 0 for inp in _visible("composite_ray").values())
    assert any(inp["front_rgba"].dtype == np.float32 for inp in _visible("over").values())
    located = _visible("locate_rectilinear")
    assert any(np.any(np.isin(inp["points"][:, 0], inp["axes"][0][1:-1]))
               for inp in located.values()), "no point on an interior grid line"
    cleaned = _visible("clean_volume")
    assert any(np.any(np.isposinf(inp["volume"])) and not np.any(np.isneginf(inp["volume"]))
               for inp in cleaned.values())
    assert any(inp["volume"].dtype.kind == "i" for inp in cleaned.values())
    assert any(np.max(np.abs(inp["f0"])) >= 1e15 for inp in _visible("lerp").values())
    assert any(inp["index"].dtype.kind == "i" and all(isinstance(x, int) for x in inp["spacing"])
               for inp in _visible("index_to_physical").values())
