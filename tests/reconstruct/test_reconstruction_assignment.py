"""The "reconstruction" assignment's cases and references.

Its examples are graded with every assignment's, in tests/autograder/test_grading_examples.py.
"""

import numpy as np


def _inputs(task_name, course_secret):
    from autograder.assignments import get_assignment
    from autograder.secret import case_seed

    task = get_assignment("reconstruction").task(task_name)
    for c in task.cases:
        seed = (case_seed(course_secret, "reconstruction", task.name, c.name, "alice")
                if c.hidden else None)
        yield c, c.build(seed)


def test_cases_pass_fresh_writeable_float64_normals(course_secret):
    # orient_towards writing into the caller's normals is caught only if it may write
    # (and only where np.asarray(normals, float64) does not copy: float64 normals)
    float64 = 0
    for c, inputs in _inputs("orient_towards", course_secret):
        for value in inputs.values():
            if isinstance(value, np.ndarray):
                assert value.flags.writeable and value.flags.owndata, c.name
        float64 += inputs["normals"].dtype == np.float64
    assert float64 >= 4


def test_pca_cases_catch_wrong_sign_rules():
    # the sign is that of the component of largest magnitude: other rules fail a visible case
    from autograder.assignments import get_assignment

    task = get_assignment("reconstruction").task("pca_normal")
    visible = [c.build() for c in task.visible_cases()]
    rules = {
        "largest component": lambda n: n if n[np.argmax(n)] > 0 else -n,
        "first component": lambda n: n if n[0] > 0 else -n,
        "sum": lambda n: n if n.sum() > 0 else -n,
        "none": lambda n: n,
    }
    for name, rule in rules.items():
        def student(neighbours, rule=rule):
            p = np.asarray(neighbours, dtype=np.float64)
            c = p - p.mean(axis=0)
            n = np.linalg.eigh(c.T @ c)[1][:, 0]
            return rule(n / np.linalg.norm(n))
        assert any(not task.compare(student(**inp), task.reference(**inp), hidden=False).passed
                   for inp in visible), name


def test_visible_cases_cover_documented_edges():
    from autograder.assignments import get_assignment

    a = get_assignment("reconstruction")
    vis = {t.name: [c.build() for c in t.visible_cases()] for t in a.tasks}
    assert {np.asarray(i["neighbours"]).dtype.kind for i in vis["pca_normal"]} >= {"i", "f"}
    assert any(np.asarray(i["neighbours"]).dtype == np.float32 for i in vis["pca_normal"])
    dots = [np.einsum("ij,ij->i", np.asarray(i["viewpoint"]) - i["points"], i["normals"])
            for i in vis["orient_towards"]]
    assert any(np.any(d == 0) for d in dots) and any(np.any(d < 0) for d in dots)
    assert any(i["normals"].dtype.kind == "i" for i in vis["orient_towards"])
    assert any(2 in i["field"].shape[:3] for i in vis["divergence"])
    assert any(i["field"].dtype == np.float32 for i in vis["divergence"])
    on_plane = [np.einsum("ij,ij->i", i["poles"] - i["samples"], i["normals"])
                for i in vis["pole_is_inside"]]
    assert any(np.any(d == 0) for d in on_plane)


def _one_mls_step(points, normals, queries, h):
    """The step written out with numpy, one query at a time (independent of the kernel)."""
    p = np.asarray(points, dtype=np.float64)
    out = np.full((len(queries), 3), np.nan)
    for q, x in enumerate(np.asarray(queries, dtype=np.float64)):
        d2 = ((p - x) ** 2).sum(axis=1)
        near = d2 <= (3.0 * h) ** 2
        if near.any():
            w = np.exp(-d2[near] / h ** 2)
            a = w @ p[near] / w.sum()
            n = w @ np.asarray(normals, dtype=np.float64)[near]
            n /= np.linalg.norm(n)
            out[q] = x - np.dot(x - a, n) * n
    return out


def test_mls_step_reference_is_one_plane_projection(course_secret):
    from autograder.assignments import get_assignment

    task = get_assignment("reconstruction").task("mls_step")
    nan_rows = 0
    for c, inputs in _inputs("mls_step", course_secret):
        got = task.reference(**inputs)
        np.testing.assert_allclose(got, _one_mls_step(**inputs), rtol=1e-12, atol=1e-12,
                                   err_msg=c.name)
        nan_rows += int(np.isnan(got).all(axis=1).sum())
    assert nan_rows >= 8  # the far-query cases, visible and hidden


def test_mls_step_flat_patch_lands_on_the_plane():
    from autograder.assignments import get_assignment

    task = get_assignment("reconstruction").task("mls_step")
    inputs = task.visible_cases()[0].build()
    q = np.asarray(inputs["queries"], dtype=np.float64)
    np.testing.assert_array_equal(task.reference(**inputs), np.c_[q[:, :2], np.zeros(len(q))])


def test_mls_step_repeated_reaches_the_projection():
    # iterating the one-step reference converges to mls_project's fixed point
    import volvis_ref as vr
    from autograder.assignments import get_assignment

    task = get_assignment("reconstruction").task("mls_step")
    inputs = task.visible_cases()[1].build()
    x = np.asarray(inputs["queries"], dtype=np.float64)
    for _ in range(30):
        x = task.reference(inputs["points"], inputs["normals"], x, inputs["h"])
    full = vr.reconstruct.mls_project(inputs["points"], inputs["normals"], inputs["queries"],
                                      h=inputs["h"], max_iter=50, tol=1e-12)
    np.testing.assert_allclose(x, full, atol=1e-9)
    f = vr.reconstruct.mls_implicit(inputs["points"], inputs["normals"], x, h=inputs["h"])
    assert np.abs(f).max() < 1e-9


def test_mls_step_visible_cases_catch_common_slips():
    from autograder.assignments import get_assignment

    task = get_assignment("reconstruction").task("mls_step")
    visible = [c.build() for c in task.visible_cases()]

    def no_cutoff(points, normals, queries, h):
        out = []
        for x in np.asarray(queries, float):
            w = np.exp(-((points - x) ** 2).sum(1) / h ** 2)
            a = w @ points / w.sum()
            n = w @ normals
            n /= np.linalg.norm(n)
            out.append(x - np.dot(x - a, n) * n)
        return np.array(out)

    def unnormalised(points, normals, queries, h):
        out = []
        for x in np.asarray(queries, float):
            d2 = ((points - x) ** 2).sum(1)
            near = d2 <= (3 * h) ** 2
            w = np.exp(-d2[near] / h ** 2)
            if not near.any():
                out.append(np.full(3, np.nan))
                continue
            a = w @ points[near] / w.sum()
            n = w @ normals[near] / w.sum()
            out.append(x - np.dot(x - a, n) * n)
        return np.array(out)

    for slip in (no_cutoff, unnormalised):
        assert any(not task.compare(slip(**{k: np.asarray(v, dtype=float) if k != "h" else v
                                             for k, v in inp.items()}),
                                    task.reference(**inp), hidden=False).passed
                   for inp in visible), slip.__name__
