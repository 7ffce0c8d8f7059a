"""Visit query points slab by slab, so that a volume too big for the cache is read once.

Random points in a volume that does not fit in the cache make every stencil
row a miss: a cubic stencil has 16 rows of 4 samples, so each point costs 16
trips to memory. Taken in the order of their cell along axis 0 (then axis
1), consecutive points share the few slabs of samples around them, which stay
in the cache while they are used, so each sample comes from memory about once
in all.

:func:`slab_order` sorts the points into that order: a counting sort by
bucket, a bucket being a block of ``wi`` cells along axis 0 by ``wj`` along
axis 1 sized so that its stencils fit the cache. A kernel then computes the
sorted points in turn and :func:`unsort` puts the results back in the order
of the caller's points. The sort splits the points into a fixed number of
blocks, so the order does not depend on the number of threads, and every
point is computed exactly as it would be unsorted: the results are identical
bit for bit.

The cubic kernels read 16 rows a point and gain more from the visit in
order than the sort and the unsort cost; trilinear reads 4 and gains less,
so it does not sort. The figures are in ``benchmarks/RESULTS.md`` (topic
``interpolate``), measured again with the hardware.
"""

from __future__ import annotations

import numpy as np

from volvis_ref._jit import parallel_kernel, prange
from volvis_ref._validate import read_only

__all__ = ["NO_ORDER", "in_slab_order", "slab_order", "unsort"]

#: The order of points visited as given.
NO_ORDER = np.empty(0, dtype=np.int32)

#: Bytes of samples one bucket's stencils may touch (within a core's L2).
_BUCKET_BYTES = 1 << 20
#: Sort only when the volume is larger than this (about a core's L2: a volume that
#: fits there is read from the cache anyway, and the sort would only cost) ...
_MIN_VOLUME_BYTES = 2 << 20
#: ... and there are at least this many points (else the sort's set-up dominates).
_MIN_POINTS = 1 << 16
#: Blocks of points in the counting sort (fixed, so the order is too).
_BLOCKS = 64
#: Points sorted at a time by :func:`in_slab_order`: bounds the temporary
#: memory (40 bytes a point, at most about 340 MB) while leaving each batch many
#: points per cache line of the volume.
_BATCH = 1 << 23


@parallel_kernel
def _bucket_keys(points, origin, inv_spacing, shape, width, keys):
    """``keys[p]``: the bucket of ``points[p]``, ``(i // wi) * nbj + j // wj``.

    ``i``, ``j`` are its cells along axes 0 and 1 (``shape`` is
    ``(n0, n1)``, ``width`` is ``(wi, wj)``, ``nbj`` the number of buckets
    along axis 1). A point outside the grid goes to the nearest bucket, a
    non-finite one to some bucket (the kernels that follow deal with such
    points). The division is a multiplication by ``1 / width``, whose
    rounding can move a point on a bucket's edge into its neighbour: that
    changes the order of the visit, never a result. A loop of its own,
    without counting, so that it vectorises (a look-up table with NaN-proof
    selects does not).
    """
    m0 = shape[0] - 1.0
    m1 = shape[1] - 1.0
    c0 = 1.0 / width[0]
    c1 = 1.0 / width[1]
    nbj = np.int32((shape[1] - 1) // width[1] + 1)
    last = np.int32(((shape[0] - 1) // width[0] + 1) * nbj - 1)
    q = points.ravel()
    for p in prange(points.shape[0]):
        u = min(max((q[3 * p] - origin[0]) * inv_spacing[0], 0.0), m0)
        v = min(max((q[3 * p + 1] - origin[1]) * inv_spacing[1], 0.0), m1)
        key = np.int32(u * c0) * nbj + np.int32(v * c1)
        keys[p] = min(max(key, np.int32(0)), last)  # a NaN coordinate converts to garbage


@parallel_kernel
def _sort_by_key(keys, nbuckets, points, moved, order):
    """Stable counting sort of ``points`` (n, 3) by ``keys``: ``moved[s] = points[order[s]]``.

    The keys are split into ``_BLOCKS`` blocks, counted per block and placed
    bucket-major, block-minor, so within a bucket the points keep their
    original order, whatever the number of threads. ``moved`` (n, 3) and
    ``order`` (n,) int32 come from the caller because NumPy asks the kernel
    for huge pages, which saves most of the page faults of their first touch.
    The points are moved, not just ranked: a kernel that read them through
    ``order`` would wait for memory on each, and moving them here costs less
    than a separate gather pass.
    """
    n = keys.shape[0]
    per_block = (n + _BLOCKS - 1) // _BLOCKS
    count = np.zeros((_BLOCKS, nbuckets), np.int64)
    for b in prange(_BLOCKS):
        here = count[b]
        for p in range(b * per_block, min((b + 1) * per_block, n)):
            here[keys[p]] += 1
    start = np.empty((_BLOCKS, nbuckets), np.int64)
    total = 0
    for key in range(nbuckets):
        for b in range(_BLOCKS):
            start[b, key] = total
            total += count[b, key]
    for b in prange(_BLOCKS):
        at = start[b]
        for p in range(b * per_block, min((b + 1) * per_block, n)):
            key = keys[p]
            s = at[key]
            at[key] = s + 1
            moved[s, 0] = points[p, 0]
            moved[s, 1] = points[p, 1]
            moved[s, 2] = points[p, 2]
            order[s] = p


@parallel_kernel
def _scatter(values, order, out):
    """``out[order[s]] = values[s]`` for every ``s``."""
    for s in prange(order.shape[0]):
        out[order[s]] = values[s]


def bucket_widths(shape, itemsize, halo):
    """``(wi, wj)``: cells per bucket along axes 0 and 1, or None if no bucket fits.

    The stencils of a bucket's points (``halo`` cells beyond it along axes 0
    and 1) touch at most ``_BUCKET_BYTES`` of samples: whole slabs when a few
    fit, else blocks of rows of a single slab.
    """
    n0, n1, n2 = shape
    rows = _BUCKET_BYTES // (n2 * itemsize)  # rows of samples one bucket may touch
    if rows >= (1 + halo) * n1:
        return rows // n1 - halo, n1
    if rows >= (1 + halo) ** 2:
        return 1, rows // (1 + halo) - halo
    return None


def slab_order(values, points, origin, inv_spacing, halo):
    """``(points to visit, order)`` for a 3D kernel whose stencil spans ``halo + 1`` cells.

    ``halo`` is 1 for trilinear (samples ``i, i + 1``), 3 for cubic
    (``i - 1 .. i + 2``). When sorting would not pay (a volume that fits in
    the cache, few points, rows of samples too long for any bucket to fit),
    returns ``(points, NO_ORDER)``; otherwise the points sorted by bucket,
    a new (n, 3) array, and the (n,) int32 ``order`` with
    ``sorted[s] = points[order[s]]``. ``points`` is not modified.
    """
    n0, n1, _ = values.shape
    n = points.shape[0]
    widths = bucket_widths(values.shape, values.itemsize, halo)
    if values.nbytes <= _MIN_VOLUME_BYTES or not _MIN_POINTS <= n < 2**31 or widths is None:
        return points, NO_ORDER
    wi, wj = widths
    nbuckets = ((n0 - 1) // wi + 1) * ((n1 - 1) // wj + 1)
    if nbuckets > 1 << 16:
        return points, NO_ORDER
    keys = np.empty(n, np.uint16)
    _bucket_keys(points, origin, inv_spacing, (n0, n1), widths, keys)
    moved = np.empty((n, 3))
    order = np.empty(n, np.int32)
    _sort_by_key(keys, nbuckets, points, moved, order)
    # read-only like the validated points, so the kernel meets one array type
    # (another compilation could round differently in the last bit)
    return read_only(moved), order


def unsort(values, order):
    """Results ``values`` computed in visiting ``order`` back in the order of the points."""
    if order.shape[0] == 0:
        return values
    out = np.empty_like(values)
    _scatter(values, order, out)
    return out


def in_slab_order(run, values, points, origin, inv_spacing, halo):
    """``run(points to visit) -> (out, nbad)`` over ``points`` in slab order; ``(out, nbad)``.

    ``run`` calls a kernel on an (m, 3) array of points and returns its
    results (m,) in that array's order and its count of non-finite points.
    The points go in batches of ``_BATCH``, each sorted by :func:`slab_order`
    (or not, when that does not pay), and the results come back in the order
    of ``points``.
    """
    n = points.shape[0]
    if n <= _BATCH:
        visit, order = slab_order(values, points, origin, inv_spacing, halo)
        out, nbad = run(visit)
        return unsort(out, order), nbad
    out = np.empty(n)
    nbad = 0
    for lo in range(0, n, _BATCH):
        part = points[lo:lo + _BATCH]
        visit, order = slab_order(values, part, origin, inv_spacing, halo)
        res, bad = run(visit)
        nbad += bad
        if order.shape[0] == 0:
            out[lo:lo + part.shape[0]] = res
        else:
            _scatter(res, order, out[lo:lo + part.shape[0]])
    return out, nbad
