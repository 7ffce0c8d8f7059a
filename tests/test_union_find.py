"""The one union-find, compiled and in Python, against scipy's connected components."""

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from volvis_ref import _union_find


@pytest.mark.parametrize("impl", ["kernel", "python"])
@pytest.mark.parametrize("seed", range(4))
def test_components_match_scipy(impl, seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 60))
    e = int(rng.integers(0, 2 * n))
    a = rng.integers(0, n, e)
    b = rng.integers(0, n, e)
    comps = _union_find.components if impl == "kernel" else _union_find.py.components
    count, label = comps(n, a, b)
    want_count, want = connected_components(coo_matrix((np.ones(e), (a, b)), shape=(n, n)),
                                            directed=False)
    assert count == want_count
    # the same partition, numbered in the order of each component's lowest node
    first = {}
    for lab in want:
        first.setdefault(lab, len(first))
    np.testing.assert_array_equal(label, [first[x] for x in want])


def test_union_keeps_the_lower_root_and_reports_a_join():
    parent = np.arange(5)
    assert _union_find.union(parent, 4, 2)
    assert _union_find.union(parent, 3, 4)
    assert not _union_find.union(parent, 2, 3)
    assert _union_find.find(parent, 3) == 2 and _union_find.find(parent, 4) == 2
    plain = list(range(5))
    _union_find.py.union(plain, 4, 2)
    _union_find.py.union(plain, 3, 4)
    assert _union_find.py.find(plain, 3) == 2
