import numpy as np
import pytest

from tests.naive.registration import naive_compose_cycle
from volvis_ref import datasets
from volvis_ref.registration import (
    PairResult,
    align_views,
    cycle_errors,
    rotation_about,
    spanning_tree,
    transform_error,
)

N_VIEWS = 6


@pytest.fixture(scope="module")
def poses():
    return [pose for _, pose in datasets.scan_views(n_views=N_VIEWS, points_per_view=10, rng=0)]


def _pairwise(poses, *, seed=0, noise_deg=0.1, hops=(1, 2)):
    """Edges between views ``hops`` apart around the ring: truth with a small rotation error."""
    rng = np.random.default_rng(seed)
    out = {}
    for i in range(N_VIEWS):
        for h in hops:
            j = (i + h) % N_VIEWS
            key = (min(i, j), max(i, j))
            truth = np.linalg.inv(poses[key[1]]) @ poses[key[0]]
            out[key] = (rotation_about(rng.normal(size=3), noise_deg) @ truth, 0.9 - 0.1 * h)
    return out


def _true_relative(poses, root=0):
    return [np.linalg.inv(poses[root]) @ p for p in poses]


def _worst(result, poses):
    truth = _true_relative(poses)
    return max(transform_error(result.poses[i], truth[i])[0] for i in range(N_VIEWS))


def test_consistent_graph_gives_every_pose(poses):
    res = align_views(_pairwise(poses))
    assert res.removed == () and res.inconsistent == ()
    assert _worst(res, poses) < 0.5
    assert len(res.tree) == N_VIEWS - 1
    np.testing.assert_array_equal(res.poses[0], np.eye(4))


def test_one_wrong_edge_breaks_the_tree_and_the_cycle_check_saves_it(poses):
    pairwise = _pairwise(poses)
    wrong = rotation_about([0.2, 1.0, 0.1], 25.0, translation=[0.3, 0, 0]) @ pairwise[(1, 2)][0]
    pairwise[(1, 2)] = PairResult(wrong, 0.99)  # the best-scored edge: the tree takes it
    naive = align_views(pairwise, check_cycles=False)
    assert (1, 2) in naive.tree
    assert _worst(naive, poses) > 10.0
    checked = align_views(pairwise)
    assert checked.removed == ((1, 2),)
    assert _worst(checked, poses) < 0.5
    assert all((1, 2) in c.edges for c in checked.inconsistent)
    refined = align_views(pairwise, refine_iterations=5)
    assert _worst(refined, poses) < 0.5


def test_cycle_errors_compose_around_each_cycle(poses):
    pairwise = _pairwise(poses, noise_deg=0.0)
    cycles = cycle_errors(pairwise)
    assert all(c.rotation < 1e-5 and c.translation < 1e-9 for c in cycles)
    # ring of 6 with chords (i, i+2): the triangles (i, i+1, i+2) and longer cycles
    triangles = [c for c in cycles if len(c.views) == 3]
    assert len(triangles) == 6 + 2  # 6 around the ring, 2 of the chords alone
    bad = dict(pairwise)
    bad[(0, 1)] = (rotation_about([0, 0, 1], 10.0) @ pairwise[(0, 1)][0], 0.8)
    for c in cycle_errors(bad):
        if (0, 1) in c.edges:
            assert c.rotation == pytest.approx(10.0, abs=1e-6)
        else:
            assert c.rotation < 1e-5
    # against the naive product for one cycle
    c = cycles[0]
    steps = []
    for a, b in zip(c.views, c.views[1:] + c.views[:1]):
        steps.append(pairwise[(a, b)][0] if (a, b) in pairwise
                     else np.linalg.inv(pairwise[(b, a)][0]))
    total = naive_compose_cycle(steps)
    assert c.translation == pytest.approx(np.linalg.norm(total[:3, 3]), abs=1e-9)


def test_reversed_keys_and_scores(poses):
    pairwise = _pairwise(poses)
    flipped = {(j, i): (np.linalg.inv(t), s) for (i, j), (t, s) in pairwise.items()}
    a, b = align_views(pairwise), align_views(flipped)
    np.testing.assert_allclose(a.poses, b.poses, atol=1e-9)
    assert spanning_tree(pairwise)[0] in pairwise
    assert len(spanning_tree(pairwise)) == N_VIEWS - 1


def test_long_cycles_are_checked_by_the_fundamental_basis(poses):
    pairwise = _pairwise(poses, hops=(1,))  # a single ring of 6: no short cycle
    pairwise[(2, 3)] = (rotation_about([1, 0, 0], 20) @ pairwise[(2, 3)][0], 0.95)
    cycles = cycle_errors(pairwise)
    assert len(cycles) == 1 and len(cycles[0].views) == N_VIEWS
    assert cycles[0].rotation > 15


def test_disconnected_views_warn(poses):
    pairwise = {k: v for k, v in _pairwise(poses, hops=(1,)).items() if k in ((0, 1), (1, 2))}
    with pytest.warns(UserWarning, match="not connected"):
        res = align_views(pairwise, n_views=4)
    assert np.all(np.isnan(res.poses[3]))


def test_inputs_not_modified(poses):
    pairwise = _pairwise(poses)
    copies = {k: (t.copy(), s) for k, (t, s) in pairwise.items()}
    align_views(pairwise, refine_iterations=2)
    assert pairwise.keys() == copies.keys()
    for k in pairwise:
        assert np.array_equal(pairwise[k][0], copies[k][0])


def test_bad_input(poses):
    good = _pairwise(poses)
    with pytest.raises(TypeError, match="pairwise"):
        align_views([])
    with pytest.raises(TypeError, match="pairwise"):
        align_views({})
    with pytest.raises(ValueError, match="different"):
        align_views({(1, 1): (np.eye(4), 1.0)})
    with pytest.raises(ValueError, match="both"):
        align_views({(0, 1): (np.eye(4), 1.0), (1, 0): (np.eye(4), 1.0)})
    with pytest.raises(TypeError, match="keys"):
        align_views({0: (np.eye(4), 1.0)})
    with pytest.raises(ValueError, match="rigid"):
        align_views({(0, 1): (2 * np.eye(4), 1.0)})
    with pytest.raises(ValueError, match="NaN"):
        align_views({(0, 1): (np.full((4, 4), np.nan), 1.0)})
    with pytest.raises(ValueError, match="score"):
        align_views({(0, 1): (np.eye(4), np.nan)})
    with pytest.raises(ValueError, match="root"):
        align_views(good, root=10)
    with pytest.raises(ValueError, match="max_rotation"):
        align_views(good, max_rotation=0)
    with pytest.raises(ValueError, match="max_length"):
        cycle_errors(good, max_length=2)
