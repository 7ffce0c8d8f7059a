"""Mutation testing of the cases (autograder/mutants.py) and the bugs they must catch.

* named mutants of the example solutions are made and killed by the grader;
* the concrete bugs of the issue lose points on the *visible* cases;
* docs/mutation-scores.md (written by ``python -m autograder.mutants ASSIGNMENT
  --write``) lists every task of every assignment at >= 95 %;
* a fast smoke run of the tool on one small task.
"""

from __future__ import annotations

import pytest

from autograder import mutants
from autograder.assignments import assignment_names, get_assignment
from autograder.grade import grade_task
from autograder.submission import from_source
from tests.autograder.support import EXAMPLES

THRESHOLD = 0.95


@pytest.fixture(scope="module", autouse=True)
def _one_sandbox_runtime():
    from autograder import sandbox

    with sandbox.session():
        yield


def _correct(assignment: str) -> str:
    return (EXAMPLES / assignment / "correct.py").read_text()


def _visible_score(assignment: str, task: str, source: str):
    a = get_assignment(assignment)
    t = a.task(task)
    res = grade_task(t, a, from_source(source, name="bug"), hidden=False, mode="auto",
                     allow_weak_sandbox=True)
    return res


def _replace(source: str, old: str, new: str) -> str:
    assert source.count(old) == 1, f"the example no longer contains {old!r}"
    return source.replace(old, new)


# --------------------------------------------------------------------------- named mutants


def _find(assignment, task, operator, before, after):
    made = mutants.make_mutants(_correct(assignment), task, limit=10_000)
    found = [m for m in made if m.operator == operator and before in m.before
             and after in m.after]
    assert found, (f"no {operator} mutant {before!r} -> {after!r} of {task}; made: "
                   + "; ".join(m.label for m in made[:20]))
    return found[0]


@pytest.mark.parametrize("assignment, task, operator, before, after", [
    ("marching-squares", "ms_case_index", "compare", ">= level", "> level"),
    ("marching-squares", "marching_squares", "compare", "f[p] >= level", "f[p] > level"),
    ("volume-rendering", "trilinear_sample", "compare", "np.any(p < 0)", "np.any(p <= 0)"),
    ("grids", "locate_rectilinear", "off-by-one", "len(axis) - 2", "len(axis) - 1"),
    ("marching-squares", "marching_squares", "branch", "continue", "pass"),
    ("volume-rendering", "ray_box_intersection", "branch", "np.where(parallel",
     "entry = entry"),
], ids=["ms_case_index >=", "marching_squares >=", "trilinear_sample <", "locate clip",
        "collapsed lines kept", "d = 0 not handled"])
def test_named_mutants_are_made_and_killed(assignment, task, operator, before, after):
    mutant = _find(assignment, task, operator, before, after)
    res = _visible_score(assignment, task, mutant.source)
    assert res.score < res.max_score, f"{mutant.label} passes every visible case"


def test_mutant_kinds_are_all_made():
    made = mutants.make_mutants(_correct("volume-rendering"), "ray_box_intersection",
                                limit=10_000)
    kinds = {m.operator for m in made}
    assert {"compare", "off-by-one", "swap-args", "axes", "sign", "branch", "float64",
            "input-write"} <= kinds
    assert len({m.source for m in made}) == len(made)  # no duplicates
    # deterministic: the same selection every time
    again = mutants.make_mutants(_correct("volume-rendering"), "ray_box_intersection",
                                 limit=10_000)
    assert [m.label for m in made] == [m.label for m in again]
    assert len(mutants.make_mutants(_correct("volume-rendering"), "ray_box_intersection",
                                    limit=7)) == 7


# --------------------------------------------------------------------------- concrete bugs

_TEXTBOOK_SLAB = '''
def ray_box_intersection(origin, direction, lo, hi):
    o = np.asarray(origin, dtype=np.float64)
    d = np.asarray(direction, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (lo - o) / d
        t2 = (hi - o) / d
    tnear = np.maximum(np.minimum(t1, t2).max(axis=1), 0.0)
    tfar = np.maximum(t1, t2).min(axis=1)
    miss = tnear > tfar
    return np.where(miss, np.nan, tnear), np.where(miss, np.nan, tfar)
'''

_EDGE_FROM_LOWER = '''
def ms_edge_vertex(p0, p1, f0, f1, level):
    p0 = np.asarray(p0, dtype=float)
    p1 = np.asarray(p1, dtype=float)
    f0 = np.asarray(f0, dtype=float)
    f1 = np.asarray(f1, dtype=float)
    t = (level - np.minimum(f0, f1)) / np.abs(f1 - f0)
    return p0 + t[:, None] * (p1 - p0)
'''

_COMPOSITE_FIRST_SAMPLE = '''
def composite_ray(samples_rgba):
    s = np.asarray(samples_rgba, dtype=np.float64)
    color = s[0, 3] * s[0, :3]
    alpha = s[0, 3]
    for r, g, b, a in s[1:]:
        color = color + (1 - alpha) * a * np.array([r, g, b])
        alpha += (1 - alpha) * a
    return np.array([color[0], color[1], color[2], alpha])
'''

_OVER_IN_PLACE = '''
def over(front_rgba, back_rgba):
    f = np.asarray(front_rgba, dtype=np.float64)
    b = np.asarray(back_rgba, dtype=np.float64)
    af, ab = f[..., 3:], b[..., 3:]
    f[..., :3] *= af
    color = f[..., :3] + (1 - af) * ab * b[..., :3]
    alpha = af + (1 - af) * ab
    return np.concatenate([color, alpha], axis=-1)
'''

_LERP_DIFFERENCE = '''
def lerp(f0, f1, t):
    return f0 + t * (f1 - f0)
'''

_CLEAN_NOT_NAN = '''
def clean_volume(volume, low_pct, high_pct):
    v = np.array(volume, dtype=np.float64)
    finite = v[~np.isnan(v)]
    v[np.isnan(v)] = np.median(finite)
    low, high = np.percentile(finite, [low_pct, high_pct])
    return np.clip(v, low, high)
'''


def _append(source: str, definition: str) -> str:
    return source + "\n" + definition


def _transposed_lines(source: str) -> str:
    return _replace(source, "        out.append(np.array(pts, dtype=float))",
                    "        out.append(np.array(pts, dtype=float)[:, ::-1])")


BUGS = {
    "ms_case_index > instead of >=": (
        "marching-squares", "ms_case_index",
        lambda s: _replace(s, "dtype=float) >= level)", "dtype=float) > level)")),
    "marching_squares > instead of >=": (
        "marching-squares", "marching_squares",
        lambda s: _replace(s, "pos = [f[p] >= level for p in pts]",
                           "pos = [f[p] > level for p in pts]")),
    "marching_squares transposed output": (
        "marching-squares", "marching_squares", _transposed_lines),
    "marching_squares keeps collapsed lines": (
        "marching-squares", "marching_squares",
        lambda s: _replace(s, "        if len(pts) < 2:\n            continue\n", "")),
    "ms_edge_vertex t from the lower value": (
        "marching-squares", "ms_edge_vertex", lambda s: _append(s, _EDGE_FROM_LOWER)),
    "ray_box_intersection textbook slab test": (
        "volume-rendering", "ray_box_intersection", lambda s: _append(s, _TEXTBOOK_SLAB)),
    "trilinear_sample negative index wraps": (
        "volume-rendering", "trilinear_sample",
        lambda s: _replace(s, "np.any(p < 0) or np.any(p > n - 1)", "np.any(p > n - 1)")),
    "composite_ray crashes on an empty ray": (
        "volume-rendering", "composite_ray", lambda s: _append(s, _COMPOSITE_FIRST_SAMPLE)),
    "over writes into its input": (
        "volume-rendering", "over", lambda s: _append(s, _OVER_IN_PLACE)),
    "over without float64": (
        "volume-rendering", "over",
        lambda s: _replace(_replace(s, "f = np.asarray(front_rgba, dtype=np.float64)",
                                    "f = np.asarray(front_rgba)"),
                           "b = np.asarray(back_rgba, dtype=np.float64)",
                           "b = np.asarray(back_rgba)")),
    "locate_rectilinear interior grid line to the cell below": (
        "grids", "locate_rectilinear",
        lambda s: _replace(s, 'searchsorted(axis, x, side="right")',
                           'searchsorted(axis, x, side="left")')),
    "uniform_points without float64": (
        "grids", "uniform_points", lambda s: _replace(s, ".astype(np.float64)\n", "\n")),
    "lerp f0 + t (f1 - f0) at large magnitudes": (
        "interpolation", "lerp", lambda s: _append(s, _LERP_DIFFERENCE)),
    "clean_volume keeps one-sided infinities": (
        "volume-data", "clean_volume", lambda s: _append(s, _CLEAN_NOT_NAN)),
    "clean_volume without float64": (
        "volume-data", "clean_volume",
        lambda s: _replace(s, "v = np.array(volume, dtype=np.float64)", "v = np.array(volume)")),
    "index_to_physical without float64": (
        "volume-data", "index_to_physical",
        lambda s: _replace(s, "    index = np.asarray(index, dtype=np.float64)\n"
                              "    return np.asarray(origin, dtype=np.float64) + index * "
                              "np.asarray(spacing, dtype=np.float64)",
                           "    return np.asarray(origin) + np.asarray(index) * "
                           "np.asarray(spacing)")),
}


@pytest.mark.parametrize("bug", sorted(BUGS))
def test_concrete_bugs_lose_points_on_visible_cases(bug):
    assignment, task, make = BUGS[bug]
    correct = _correct(assignment)
    assert _visible_score(assignment, task, correct).passed  # the example itself passes
    res = _visible_score(assignment, task, make(correct))
    assert res.score < res.max_score, f"{bug}: passes every visible case of {task}"


# --------------------------------------------------------------------------- the table


def _table_rows():
    return mutants.parse_doc()


def test_the_table_exists_and_has_rows():
    tables = _table_rows()
    assert tables, f"{mutants.DOC} is missing or empty: run python -m autograder.mutants " \
                   f"ASSIGNMENT --write"


ALL_TASKS = [(a, t) for a in assignment_names() for t in get_assignment(a).task_names()]


@pytest.mark.parametrize("assignment, task", ALL_TASKS, ids=[t for _, t in ALL_TASKS])
def test_every_task_reaches_the_mutation_threshold(assignment, task):
    rows = _table_rows().get(assignment, {})
    if task not in rows:
        pytest.skip(f"{assignment}/{task}: no row in docs/{mutants.DOC.name} yet (run "
                    f"python -m autograder.mutants {assignment} --write)")
    score = rows[task]
    if score is None:
        pytest.skip(f"{assignment}/{task}: every mutant was equivalent (n/a)")
    assert score >= THRESHOLD, (f"{assignment}/{task}: mutation score {score:.1%} < "
                                f"{THRESHOLD:.0%}; see the survivors in docs/{mutants.DOC.name}")


# --------------------------------------------------------------------------- smoke


def test_smoke_run_on_one_small_task(tmp_path):
    score = mutants.run_task("interpolation", "lerp", limit=12, draws=20)
    assert score.made == len(score.mutants) > 0
    assert score.killed + score.survived + score.equivalent + score.input_writes == score.made
    assert score.killed > 0
    doc = tmp_path / "scores.md"
    mutants.write_doc("interpolation", [score], detection=True, path=doc)
    parsed = mutants.parse_doc(doc)
    assert set(parsed) == {"interpolation"} and "lerp" in parsed["interpolation"]
    # writing another assignment keeps the first
    mutants.write_doc("grids", [], detection=True, path=doc)
    assert set(mutants.parse_doc(doc)) == {"interpolation", "grids"}
