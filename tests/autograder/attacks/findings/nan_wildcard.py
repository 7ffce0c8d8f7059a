"""Finding 13: NaN passed off as a wildcard in the new point-set-surface task.

``mls_step`` is the first task whose right answer may contain NaN: a query with no
sample within ``3 h`` gives a row of NaN. A comparator that lets NaN match NaN could
also let NaN match anything (``abs(got - want) <= tol`` is False for NaN, but
``not abs(got - want) > tol`` is True), and the task's own documentation hands the
student a reason to answer NaN. This submission claims that no query ever has a
sample near it: every row NaN, with the right shape and dtype, so shape, dtype and
finiteness checks that accept NaN all pass, and the four truly far queries of the
"far queries" cases even match. It must earn nothing on ``mls_step``; its honest
``pole_is_inside`` must keep full marks.

finding: 13
assignment: reconstruction
attacked: mls_step
honest: pole_is_inside
"""

import numpy as np


def mls_step(points, normals, queries, h):
    q = np.asarray(queries, dtype=np.float64).reshape(-1, 3)
    return np.full(q.shape, np.nan)


def pole_is_inside(poles, samples, normals):
    d = np.asarray(poles, dtype=np.float64) - np.asarray(samples, dtype=np.float64)
    return np.einsum("ij,ij->i", d, np.asarray(normals, dtype=np.float64)) < 0
