"""Iterative closest point: local rigid registration of two point clouds."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from volvis_ref._validate import as_choice, as_int, as_points, as_scalar
from volvis_ref.registration import _nn_kernels
from volvis_ref.registration.neighbors import NeighborIndex, _RadiusGrid, _spatial_order
from volvis_ref.registration.rigid import _kabsch, _rodrigues, as_transform

__all__ = ["IcpResult", "icp", "point_to_plane_step"]

METHODS = ("point_to_point", "point_to_plane")


@dataclass(frozen=True)
class IcpResult:
    """What :func:`icp` found.

    Attributes
    ----------
    transform : (4, 4) float64
        Maps the source into the target's frame.
    rmse : float
        Root mean square distance of the correspondences used at
        ``transform`` (inf when there are none).
    fitness : float
        Fraction of the source points with a target point within
        ``max_distance`` at ``transform`` (1 when there is no bound).
    iterations : int
        Number of steps taken.
    history : tuple of float
        ``rmse`` before the first step and after every step
        (``iterations + 1`` values).
    converged : bool
        Whether the loop ended because it converged (rather than because of
        ``max_iterations`` or too few correspondences).
    """

    transform: np.ndarray
    rmse: float
    fitness: float
    iterations: int
    history: tuple
    converged: bool


def point_to_plane_step(points, targets, normals) -> np.ndarray:
    """One linearised point-to-plane least-squares step.

    Minimises ``sum_i ((R p_i + t - q_i) · n_i)^2`` with the small-angle
    approximation ``R ≈ I + [ω]×``: each pair gives the linear equation
    ``(p_i × n_i) · ω + n_i · t = (q_i - p_i) · n_i``, solved in the least
    squares sense (6 x 6 normal equations); the rotation returned is the exact
    rotation of the vector ``ω`` (Rodrigues), so the result is rigid.

    Parameters
    ----------
    points, targets, normals : (m, 3) float64
        Validated, ``m >= 6``; ``normals`` are unit target normals.

    Returns
    -------
    (4, 4) float64
        The step, to be applied after the current transform.

    References
    ----------
    Chen, Y., Medioni, G. "Object modelling by registration of multiple range
    images", *Image Vision Comput.* 10(3) (1992) 145-155,
    DOI 10.1016/0262-8856(92)90066-C.
    Low, K.-L. "Linear least-squares optimization for point-to-plane ICP
    surface registration", Tech. Rep. TR04-004, UNC Chapel Hill, 2004.
    """
    a = np.empty((points.shape[0], 6))
    a[:, :3] = np.cross(points, normals)
    a[:, 3:] = normals
    b = np.einsum("ij,ij->i", targets - points, normals)
    return _solve_plane_step(a.T @ a, a.T @ b)


def _solve_plane_step(ata: np.ndarray, atb: np.ndarray) -> np.ndarray:
    """The rigid step of the point-to-plane normal equations ``ata x = atb``."""
    try:
        x = np.linalg.solve(ata, atb)
    except np.linalg.LinAlgError:
        x = np.linalg.lstsq(ata, atb, rcond=None)[0]
    out = np.eye(4)
    out[:3, :3] = _rodrigues(x[:3])
    out[:3, 3] = x[3:]
    return out


def _plane_step_from_sums(sums: np.ndarray) -> np.ndarray:
    """:func:`point_to_plane_step` from the point-to-plane sums of :func:`_nn_kernels._fit_pass`."""
    ata = np.empty((6, 6))
    s = _nn_kernels.PLANE_ATA
    for u in range(6):
        for v in range(u, 6):
            ata[u, v] = ata[v, u] = sums[s]
            s += 1
    atb = _nn_kernels.PLANE_ATB
    return _solve_plane_step(ata, sums[atb:atb + 6].copy())


def _point_step_from_sums(sums: np.ndarray, centre: np.ndarray) -> tuple[np.ndarray, float]:
    """The Kabsch fit and its mean squared residual from point-to-point fit-pass sums.

    ``sums`` is the sum over blocks of :func:`_nn_kernels._fit_pass` with
    :data:`~_nn_kernels.POINT_TO_POINT`.

    With ``p``, ``q`` the pairs relative to ``centre`` and ``H`` the covariance
    ``sum (p - p_mean) (q - q_mean)^T``, the rotation is that of the SVD
    ``H = U S V^T`` (``R = V diag(1, 1, det) U^T``) and the residual is
    ``(sum |p - p_mean|^2 + sum |q - q_mean|^2 - 2 trace(R H)) / count``.
    """
    p0, q0, pq0 = _nn_kernels.POINT_P, _nn_kernels.POINT_Q, _nn_kernels.POINT_PQ
    count = sums[_nn_kernels.POINT_COUNT]
    cp = sums[p0:p0 + 3] / count
    cq = sums[q0:q0 + 3] / count
    h = sums[pq0:pq0 + 9].reshape(3, 3) - count * np.outer(cp, cq)
    u, _, vt = np.linalg.svd(h)
    d = np.sign(np.linalg.det(vt.T @ u.T)) or 1.0
    rot = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    out = np.eye(4)
    out[:3, :3] = rot
    out[:3, 3] = (cq + centre) - rot @ (cp + centre)
    spread = (sums[_nn_kernels.POINT_PP] - count * (cp @ cp)
              + sums[_nn_kernels.POINT_QQ] - count * (cq @ cq))
    return out, max(float(spread - 2.0 * np.trace(rot @ h)) / count, 0.0)


def _unit_normals(normals, n: int) -> np.ndarray:
    nrm = as_points(normals, name="target_normals", dim=3)
    if nrm.shape[0] != n:
        raise ValueError(f"target_normals must have one row per target point ({n}), "
                         f"got {nrm.shape[0]}")
    length = np.linalg.norm(nrm, axis=1)
    if np.any(length < 1e-12):
        raise ValueError(f"target_normals contains a zero vector (row {int(np.argmin(length))})")
    return nrm / length[:, None]


def icp(source, target, *, method: str = "point_to_point", init=None, max_iterations: int = 50,
        tolerance: float = 1e-6, max_distance: float | None = None, trim: float | None = None,
        target_normals=None, accelerate: bool = True) -> IcpResult:
    """Align ``source`` to ``target`` by iterating closest points and rigid fits.

    Each iteration moves the source by the current transform, pairs every
    moved point with its nearest target point (dropping pairs farther than
    ``max_distance``, then keeping only the closest fraction ``trim`` of the
    rest), and computes a step that reduces the pairs' error:

    ``"point_to_point"``
        the rigid fit of the pairs (:func:`rigid_transform`), minimising the
        squared distances (Besl & McKay);
    ``"point_to_plane"``
        the linearised least-squares step of :func:`point_to_plane_step`,
        minimising the squared distances to the target's tangent planes
        (Chen & Medioni); converges in far fewer iterations on smooth surfaces.

    With ``accelerate`` (point-to-point only), when three successive steps
    point the same way the pose jumps ahead along them, to where a line and
    a parabola fitted to the last three fits' errors predict the least error
    (Besl & McKay's accelerated ICP, their Section IV-C); a jump that does
    not lower the error, or that loses pairs, is undone. Point-to-point ICP
    crawls along a valley from a large start (its convergence is linear):
    from a 14 degree start on 50,000 points it converges in 26 iterations
    instead of 67. Pass ``accelerate=False`` for the plain iteration (one
    closest-point step after the other, as the lesson writes it).

    The loop stops when it has converged: a step rotates by less than
    ``tolerance`` radians and translates by less than ``tolerance`` times the
    source's bounding-box diagonal, or a step changes both the RMSE and the
    fitness by less than ``tolerance`` relative to their previous values (the
    correspondences have settled). It also stops after ``max_iterations``
    steps, or when fewer than 6 pairs are left.

    Parameters
    ----------
    source : (n, 3) array_like of float
        The moving cloud, ``n >= 3``.
    target : (m, 3) array_like of float
        The fixed cloud, ``m >= 3``.
    method : {"point_to_point", "point_to_plane"}
    init : (4, 4) array_like of float, optional
        Initial rigid transform (identity by default).
    max_iterations : int
        ``>= 0``.
    tolerance : float
        Step size and relative change of RMSE and fitness below which the
        iteration has converged, ``>= 0`` (0: run ``max_iterations`` steps,
        unless a step is exactly zero).
    max_distance : float, optional
        Pairs farther apart are ignored (outliers, non-overlapping parts).
    trim : float, optional
        In (0, 1]: keep this fraction of the closest pairs (trimmed ICP).
    target_normals : (m, 3) array_like of float, optional
        For ``"point_to_plane"``; estimated with
        :func:`volvis_ref.reconstruct.estimate_normals` (k = 16) when not given
        (the sign of a normal does not matter here).
    accelerate : bool
        Extrapolate steady point-to-point steps (see above); ignored by
        ``"point_to_plane"``, which converges fast without it.

    Returns
    -------
    IcpResult

    References
    ----------
    Besl, P. J., McKay, N. D. "A method for registration of 3-D shapes",
    *IEEE TPAMI* 14(2) (1992) 239-256, DOI 10.1109/34.121791.
    Chen, Y., Medioni, G. (1992), DOI 10.1016/0262-8856(92)90066-C.
    Chetverikov, D., Svirko, D., Stepanov, D., Krsek, P. "The trimmed
    iterative closest point algorithm", *ICPR* 2002,
    DOI 10.1109/ICPR.2002.1047997.
    """
    src = as_points(source, name="source", dim=3, min_points=3)
    dst = as_points(target, name="target", dim=3, min_points=3)
    method = as_choice(method, METHODS, name="method")
    transform = np.eye(4) if init is None else as_transform(init, name="init")
    max_iterations = as_int(max_iterations, name="max_iterations", low=0)
    tolerance = as_scalar(tolerance, name="tolerance", nonnegative=True)
    bound = np.inf if max_distance is None else as_scalar(
        max_distance, name="max_distance", positive=True)
    if trim is not None:
        trim = as_scalar(trim, name="trim", low=0.0, high=1.0)
        if trim == 0.0:
            raise ValueError("trim must be in (0, 1], got 0.0")
    normals = None
    if method == "point_to_plane":
        if target_normals is None:
            from volvis_ref.reconstruct.normals import estimate_normals

            normals = estimate_normals(dst, k=16)
        else:
            normals = _unit_normals(target_normals, dst.shape[0])
    elif target_normals is not None:
        _unit_normals(target_normals, dst.shape[0])
    if not isinstance(accelerate, (bool, np.bool_)):
        raise TypeError(f"accelerate must be True or False, got {accelerate!r}")
    return _icp(src, dst, normals, method, transform, max_iterations, tolerance, bound, trim,
                accelerate=bool(accelerate))


#: Points with no target within ``max_distance`` are searched once up to this
#: multiple of it, to learn how far they are (see :func:`_closest`).
_FAR_FACTOR = 1.5


def _closest(index, moved, bound, far, previous):
    """Closest target points within ``bound``, skipping points known to have none.

    ``far`` holds, per point, a lower bound on its distance to the target
    (``0`` when unknown); a point moved by ``delta`` since the last call keeps
    ``far - |delta|`` as a valid lower bound, and when that still exceeds
    ``bound`` the point has no target within ``bound``: its query is skipped.
    The points that are searched and not found get searched once more up to
    ``_FAR_FACTOR * bound`` to learn their distance. The result is exactly
    that of querying every point with ``bound``.
    """
    n = moved.shape[0]
    if not np.isfinite(bound):
        dist, idx = index._query(moved, 1, bound)
        return dist, idx, None
    if far is None:
        far = np.zeros(n)
    else:
        far = np.maximum(far - np.linalg.norm(moved - previous, axis=1), 0.0)
    dist = np.full(n, np.inf)
    idx = np.full(n, index.n, dtype=np.int64)
    ask = np.flatnonzero(far <= bound)
    d, i = index._query(moved[ask], 1, bound)
    dist[ask], idx[ask] = d, i
    missed = ask[~np.isfinite(d)]
    if missed.size:
        d2, _ = index._query(moved[missed], 1, _FAR_FACTOR * bound)
        far[missed] = np.where(np.isfinite(d2), d2, _FAR_FACTOR * bound)
    found = ask[np.isfinite(d)]
    far[found] = 0.0
    return dist, idx, far


def _interleaved_blocks(nblocks: int, stride: int = 16) -> np.ndarray:
    """Blocks ``0, s, 2s, ..., 1, 1 + s, ...``: neighbouring blocks go to different threads."""
    return np.concatenate([np.arange(r, nblocks, stride, dtype=np.int64)
                           for r in range(min(stride, nblocks))])


def _rotvec(rot: np.ndarray) -> np.ndarray:
    """Rotation vector (axis times angle) of a rotation matrix with angle below pi."""
    angle = math.acos(min(1.0, max(-1.0, (np.trace(rot) - 1.0) / 2.0)))
    axis = np.array([rot[2, 1] - rot[1, 2], rot[0, 2] - rot[2, 0], rot[1, 0] - rot[0, 1]])
    norm = float(np.linalg.norm(axis))
    if norm < 1e-300:
        return np.zeros(3)
    return axis / norm * angle


class _Accelerator:
    """Besl and McKay's accelerated ICP: extrapolate the pose along steady steps.

    The pose is a point of R^6 (rotation vector, translation over the cloud's
    size). When the last three steps point the same way (within
    ``ANGLE`` of each other), the fit's mean squared residuals at the last
    three poses, against the arc length along the path, are fitted by a line
    and by a parabola; the pose jumps forward along the last step to the
    parabola's minimum or the line's zero (the nearer that is positive), at
    most ``MAX_JUMP`` last steps. The caller checks the pose reached: a jump
    that does not beat the pose it started from is undone
    (:meth:`undo`), and the path restarts from there.
    """

    ANGLE = math.radians(10.0)
    MAX_JUMP = 25.0

    def __init__(self, scale: float):
        self.scale = scale
        self.poses: list = []
        self.mse: list = []

    def _vector(self, transform: np.ndarray) -> np.ndarray:
        return np.concatenate([_rotvec(transform[:3, :3]), transform[:3, 3] / self.scale])

    def reset(self) -> None:
        self.poses.clear()
        self.mse.clear()

    def jump(self, transform: np.ndarray, mse: float) -> np.ndarray | None:
        """Record the fit at ``transform``; the extrapolated pose, or None."""
        q = self._vector(transform)
        self.poses.append(q)
        self.mse.append(mse)
        if len(self.poses) < 3:
            return None
        q0, q1, q2 = self.poses[-3:]
        d1, d2 = q1 - q0, q2 - q1
        n1, n2 = float(np.linalg.norm(d1)), float(np.linalg.norm(d2))
        if not (n1 > 0.0 and n2 > 0.0) or np.trace(transform[:3, :3]) < -0.9:
            return None
        cos = float(d1 @ d2) / (n1 * n2)
        if cos < math.cos(self.ANGLE):
            return None
        # residuals at arc lengths -n2 - n1, -n2, 0 (the last pose)
        v = np.array([-n2 - n1, -n2, 0.0])
        e = np.array(self.mse[-3:])
        slope, icept = np.polyfit(v, e, 1)
        a, b, _ = np.polyfit(v, e, 2)
        v_line = -icept / slope if slope < 0.0 else math.inf
        v_par = -b / (2.0 * a) if a > 0.0 else math.inf
        v_max = self.MAX_JUMP * n2
        cands = [x for x in (v_line, v_par) if 0.0 < x]
        if not cands:
            return None
        step = min(min(cands), v_max)
        q = q2 + step * d2 / n2
        out = np.eye(4)
        out[:3, :3] = _rodrigues(q[:3])
        out[:3, 3] = q[3:] * self.scale
        self.reset()  # three fresh poses before the next jump
        return out


def _icp(src, dst, normals, method, transform, max_iterations, tolerance, bound, trim,
         index: NeighborIndex | None = None, accelerate: bool = False) -> IcpResult:
    """:func:`icp` on validated inputs (also used by RANSAC's refinement).

    With a finite ``bound`` the correspondences come from a :class:`_RadiusGrid`
    (the k-d tree ``index`` otherwise, or when the grid would be too coarse);
    both give the exact nearest target point within ``bound`` (the grid skips
    the searches whose answer is certain, see :func:`_nn_kernels._correspond`).
    Without ``trim`` each iteration runs as one fused kernel
    (:func:`_nn_kernels._fit_pass`: move, search, the fit's sums).
    """
    grid = _RadiusGrid.build(dst, bound) if np.isfinite(bound) else None
    if grid is None and index is None:
        index = NeighborIndex(dst)
    scale = float(np.linalg.norm(src.max(axis=0) - src.min(axis=0))) or 1.0
    history = []
    fitness_history = []
    far = previous = None
    iterations = 0
    converged = False
    n = src.shape[0]
    fused = grid is not None and trim is None
    accel = _Accelerator(scale) if accelerate and method == "point_to_point" else None
    pending = None
    if grid is not None:
        src = np.ascontiguousarray(src, dtype=np.float64)
        state = _nn_kernels.MatchState(moved=np.empty((n, 3)), far=np.zeros(n),
                                       hint=np.full(n, -1, dtype=np.int64), margin=np.empty(n))
        first = True
        if fused:
            # queries in spatial order touch the grid coherently; the sums do not need
            # the original order
            src = src[_spatial_order(src, grid.cells.h)]
            perm = _interleaved_blocks(-(-n // _nn_kernels.BLOCK))
            if method == "point_to_plane":
                fit = _nn_kernels.Fit(_nn_kernels.POINT_TO_PLANE, np.ascontiguousarray(
                    normals[grid.cells.order], dtype=np.float64), np.zeros(3))
                k_count, k_d2 = _nn_kernels.PLANE_COUNT, _nn_kernels.PLANE_D2
            else:
                fit = _nn_kernels.Fit(_nn_kernels.POINT_TO_POINT, np.empty((0, 3)),
                                      dst.mean(axis=0))
                k_count, k_d2 = _nn_kernels.POINT_COUNT, _nn_kernels.POINT_D2
    while True:
        rot = np.ascontiguousarray(transform[:3, :3])
        tr = np.ascontiguousarray(transform[:3, 3])
        if fused:
            sums = _nn_kernels._fit_pass(src, rot, tr, grid.cells, bound, state, not first, fit,
                                         perm).sum(axis=0)
            first = False
            count = int(sums[k_count])
            fitness = count / n
            rmse = math.sqrt(sums[k_d2] / count) if count else math.inf
        else:
            if grid is not None:
                dist, idx = _nn_kernels._query_pass(src, rot, tr, grid.cells, bound, state,
                                                    not first)
                moved = state.moved
                first = False
            else:
                moved = src @ rot.T + tr
                dist, idx, far = _closest(index, moved, bound, far, previous)
                previous = moved
            sel = np.flatnonzero(np.isfinite(dist))
            fitness = sel.size / n
            if trim is not None and sel.size:
                keep = max(1, int(math.ceil(trim * sel.size)))
                sel = sel[np.argsort(dist[sel], kind="stable")[:keep]]
            count = sel.size
            rmse = float(np.sqrt(np.mean(dist[sel] ** 2))) if sel.size else math.inf
        if pending is not None:  # the pose reached by a jump: keep it only if it is better
            fallback, fallback_mse, fallback_fitness = pending
            pending = None
            if not (rmse * rmse < fallback_mse and fitness >= fallback_fitness - 1e-3):
                transform = fallback
                continue
        history.append(rmse)
        if iterations and not converged:  # the fit stopped improving (as Open3D's criterion)
            prev_rmse, prev_fitness = history[-2], fitness_history[-1]
            converged = (abs(prev_rmse - rmse) <= tolerance * prev_rmse
                         and abs(prev_fitness - fitness) <= tolerance * max(prev_fitness, 1e-300))
        fitness_history.append(fitness)
        if converged or iterations >= max_iterations or count < 6:
            break
        if fused and method == "point_to_plane":
            step = _plane_step_from_sums(sums)
        elif fused:
            step, fit_mse = _point_step_from_sums(sums, fit.centre)
        else:
            p = moved[sel]
            q = dst[idx[sel]]
            if method == "point_to_point":
                step = _kabsch(p, q, np.ones(sel.size))
                moved_p = p @ step[:3, :3].T + step[:3, 3]
                fit_mse = float(np.mean(np.sum((moved_p - q) ** 2, axis=1)))
            else:
                step = point_to_plane_step(p, q, normals[idx[sel]])
        transform = step @ transform
        iterations += 1
        if accel is not None:
            jumped = accel.jump(transform, fit_mse)
            if jumped is not None:
                pending = (transform, fit_mse, fitness)
                transform = jumped
        angle = math.acos(min(1.0, max(-1.0, (np.trace(step[:3, :3]) - 1.0) / 2.0)))
        converged = angle <= tolerance and np.linalg.norm(step[:3, 3]) <= tolerance * scale
    return IcpResult(transform=transform, rmse=rmse, fitness=float(fitness),
                     iterations=iterations, history=tuple(history), converged=bool(converged))
