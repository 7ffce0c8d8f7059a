"""Points visited slab by slab (volvis_ref.interpolate._slabs) give the same results.

``cubic`` in 3D sorts large batches of points by slab before it computes them
(volumes beyond a core's L2, at least 65,536 points). These tests run volumes
and batches just above those limits, so that the sorted path is taken, and
compare it bit for bit with the kernel run on the points as given, and with
scipy as an oracle.
"""

import sys

import numpy as np
import pytest
from scipy.ndimage import map_coordinates

from volvis_ref._validate import read_only
from volvis_ref.interpolate import cubic

slabs = sys.modules["volvis_ref.interpolate._slabs"]
cubic_module = sys.modules["volvis_ref.interpolate.cubic"]

N = slabs._MIN_POINTS + 1234

#: Shapes above the size limit: whole-slab buckets (float32 and float64), buckets
#: of a few rows (long axis 1), and rows too long for any bucket.
WHOLE_SLABS = (40, 120, 150)
ROW_BLOCKS = (6, 2400, 130)
LONG_ROWS = (3, 3, 300_000)


def _points(shape, n, seed, margin=0.02):
    rng = np.random.default_rng(seed)
    u = rng.uniform(-margin, 1 + margin, size=(n, 3)) * (np.array(shape) - 1)
    return u


def _unsorted(values, points, kind, fill=np.nan):
    """The 3D kernel on the points in the order given (no sort).

    ``values`` and ``points`` go in read-only, as ``cubic`` passes them: a
    writeable array would compile another specialization, whose
    floating-point contractions may differ in the last bit.
    """
    values, points = read_only(values), read_only(points)
    out, nbad = cubic_module._cubic_3d_kernel(values, points, kind, np.zeros(3), np.ones(3),
                                              fill, np.empty(points.shape[0]))
    assert nbad == 0
    return out


@pytest.mark.parametrize("shape, dtype", [(WHOLE_SLABS, np.float32), (WHOLE_SLABS, np.float64),
                                          (ROW_BLOCKS, np.float32)])
@pytest.mark.parametrize("kind", [0, 1])
def test_sorted_visit_is_bit_identical_to_the_given_order(shape, dtype, kind):
    values = np.random.default_rng(1).random(shape).astype(dtype)
    assert values.nbytes > slabs._MIN_VOLUME_BYTES
    points = _points(shape, N, seed=kind)
    visit, order = slabs.slab_order(values, points, np.zeros(3), np.ones(3), halo=3)
    assert order.shape == (N,)  # the sorted path is taken
    got = cubic(values, points, kind=("catmull-rom", "bspline")[kind])
    np.testing.assert_array_equal(got, _unsorted(values, points, kind))
    assert np.isnan(got).any() and not np.isnan(got).all()  # some points fall outside


def test_sorted_path_equals_scipy_bspline():
    values = np.random.default_rng(2).random(WHOLE_SLABS, dtype=np.float32)
    u = _points(WHOLE_SLABS, N, seed=3, margin=0.0)
    want = map_coordinates(values, u.T, order=3, prefilter=False, mode="nearest")
    np.testing.assert_allclose(cubic(values, u, kind="bspline"), want, rtol=0, atol=1e-6)


@pytest.mark.parametrize("shape", [WHOLE_SLABS, ROW_BLOCKS])
def test_slab_order_is_a_stable_bucket_sort(shape):
    values = np.zeros(shape, np.float32)
    points = _points(shape, N, seed=4, margin=0.1)
    points[::97] = np.nan  # non-finite points go to some bucket, and stay
    before = points.copy()
    visit, order = slabs.slab_order(values, points, np.zeros(3), np.ones(3), halo=3)
    np.testing.assert_array_equal(points, before)  # not modified
    np.testing.assert_array_equal(np.sort(order), np.arange(N))
    np.testing.assert_array_equal(visit, points[order])
    wi, wj = slabs.bucket_widths(shape, 4, halo=3)
    # 1 MiB of samples: 1747 rows of 150 float32, or 2016 rows of 130
    assert (wi, wj) == ((1747 // 120 - 3, 120) if shape == WHOLE_SLABS else (1, 2016 // 4 - 3))
    nbj = (shape[1] - 1) // wj + 1
    keys = np.empty(N, np.uint16)
    slabs._bucket_keys(visit, np.zeros(3), np.ones(3), shape[:2], (wi, wj), keys)
    assert (np.diff(keys.astype(np.int64)) >= 0).all()  # bucket after bucket
    same = np.diff(keys.astype(np.int64)) == 0
    assert (np.diff(order)[same] > 0).all()  # stable within a bucket
    # the kernel's buckets are the cells' blocks (away from the blocks' edges)
    finite = np.isfinite(visit[:, 0])
    u = np.clip(visit[finite, :2], 0, np.array(shape[:2]) - 1)
    want = (u[:, 0] // wi) * nbj + u[:, 1] // wj
    edge = (np.abs(u / (wi, wj) - np.round(u / (wi, wj))) < 1e-9).any(axis=1)
    np.testing.assert_array_equal(keys[finite][~edge], want[~edge])


def test_no_sort_for_small_volumes_few_points_or_long_rows():
    z, one = np.zeros(3), np.ones(3)
    small = np.zeros((8, 8, 8))
    big = np.zeros(WHOLE_SLABS, np.float32)
    long_rows = np.zeros(LONG_ROWS, np.float32)
    for values, n in [(small, N), (big, slabs._MIN_POINTS - 1), (long_rows, N)]:
        points = _points(values.shape, n, seed=5)
        visit, order = slabs.slab_order(values, points, z, one, halo=3)
        assert visit is points and order.shape == (0,)
    out = np.arange(5.0)
    assert slabs.unsort(out, slabs.NO_ORDER) is out


def test_nan_point_in_a_sorted_batch_names_the_first_row():
    values = np.zeros(WHOLE_SLABS, np.float32)
    points = _points(WHOLE_SLABS, N, seed=6)
    points[[40_000, 777]] = [np.nan, 1.0, 1.0], [1.0, np.inf, 1.0]
    match = r"points contains infinite coordinates \(first at row 777\)"
    with pytest.raises(ValueError, match=match):
        cubic(values, points)


def test_result_is_independent_of_the_number_of_threads():
    import numba

    values = np.random.default_rng(7).random(WHOLE_SLABS, dtype=np.float32)
    points = _points(WHOLE_SLABS, N, seed=8)
    want = cubic(values, points)
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        got = cubic(values, points)
    finally:
        numba.set_num_threads(before)
    np.testing.assert_array_equal(got, want)


def test_batches_give_the_same_results_and_name_the_right_row(monkeypatch):
    values = np.random.default_rng(9).random(WHOLE_SLABS, dtype=np.float32)
    n = 3 * N + 17
    points = _points(WHOLE_SLABS, n, seed=10)
    want = _unsorted(values, points, 0)
    monkeypatch.setattr(slabs, "_BATCH", N)  # four batches, the last of 17 points (not sorted)
    np.testing.assert_array_equal(cubic(values, points), want)
    points[2 * N + 5] = np.nan
    with pytest.raises(ValueError, match=rf"first at row {2 * N + 5}\)"):
        cubic(values, points)
