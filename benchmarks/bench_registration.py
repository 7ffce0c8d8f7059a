"""Registration against Open3D: point-to-plane ICP, and FPFH + RANSAC global registration.

ICP: two overlapping scans of the bunny-like object (``datasets.scan_views``,
50,000 points each, noise 0.002), the second view's camera 60 degrees from the
first; the start is the true transform perturbed by 3 degrees and 0.05 units.
Both libraries get the same target normals (PCA, k = 16), a correspondence
distance of 0.05 and at most 30 iterations; both stop when the relative
changes of fitness and RMSE fall below 1e-6 (ours also on a step below 1e-6). Target: at most 1.0 x
Open3D's time, with a rotation error no worse.

Point-to-point ICP from a large start: 50,000 points of the bunny-like surface
(``datasets.scan_surface``) and a copy turned 0.25 rad (14 degrees) about a tilted axis
and moved by (0.02, -0.01, 0.03), with Gaussian noise 0.005; correspondence
distance 0.5, at most 30 iterations, the same convergence test as above. Ours
runs with its default acceleration (Besl & McKay's extrapolation); the notes give
its iterations, Open3D's (it reaches the cap) and ours without acceleration.
Target: at most 0.6 x Open3D's time, with a rotation error no worse.

Global registration: 20 seeded problems (scans 0 and 1 of ``scan_views``,
40,000 points per view, noise 0.002, voxel-downsampled with a 0.022 voxel to
about 9,000 points per cloud: about 8,100 in the source and 10,200 in the target).
Both libraries get the same points and normals (PCA,
k = 20, oriented towards the scanner) and run FPFH (radius 5 voxels = 0.11, at most
100 neighbours), mutual nearest-neighbour matching, RANSAC (threshold 1.5 voxels = 0.033,
edge-length check 0.9, confidence 0.999, at most 100,000 iterations) and a
point-to-plane ICP refinement. A problem is solved when the final rotation
error is below 1 degree and the translation error below 1 % of the object
size (3.3). The timed work is features + matching + RANSAC + refinement for
all 20 problems. Targets: success rate at least Open3D's, time at most 1.0 x.

Open3D is optional (the ``bench`` extra); without it the rows are skipped
with a note on stderr.
"""

from __future__ import annotations

import warnings

import numpy as np

from benchmarks._harness import Row, interleaved, open3d, timeit

OBJECT_SIZE = 3.3
VOXEL = 0.022


def _pcd(o3d, points, normals=None):
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    if normals is not None:
        pcd.normals = o3d.utility.Vector3dVector(normals)
    return pcd


def _towards_scanner(points, normals):
    out = normals.copy()
    out[np.sum(out * points, axis=1) > 0] *= -1.0
    return out


def _icp_problem(n: int):
    from volvis_ref import datasets
    from volvis_ref.reconstruct import estimate_normals
    from volvis_ref.registration import rotation_about

    views = datasets.scan_views(n_views=6, points_per_view=n, noise=0.002, rng=11)
    (a, pa), (b, pb) = views[0], views[1]
    truth = np.linalg.inv(pb) @ pa
    init = rotation_about([0.3, 1.0, -0.2], 3.0, translation=[0.05, 0.0, 0.0]) @ truth
    return a, b, estimate_normals(b, k=16), truth, init


def _p2p_problem(n: int):
    """A scan-like surface and a copy turned 0.25 rad about a tilted axis, with noise."""
    from volvis_ref import datasets
    from volvis_ref.registration import apply_transform, rotation_about

    src = datasets.scan_surface("bunny-like", n, rng=1)
    truth = rotation_about([0.3, 1.0, -0.2], np.degrees(0.25), translation=[0.02, -0.01, 0.03])
    dst = apply_transform(truth, src) + np.random.default_rng(2).normal(0.0, 0.005, src.shape)
    return src, dst, truth


def _load() -> str:
    import os

    return " / ".join(f"{x:.2f}" for x in os.getloadavg())


def _global_problems(count: int, n: int):
    from volvis_ref import datasets
    from volvis_ref.reconstruct import estimate_normals
    from volvis_ref.registration import voxel_downsample

    problems = []
    for seed in range(count):
        views = datasets.scan_views(n_views=6, points_per_view=n, noise=0.002, rng=100 + seed)
        (a, pa), (b, pb) = views[0], views[1]
        a, b = voxel_downsample(a, VOXEL), voxel_downsample(b, VOXEL)
        na = _towards_scanner(a, estimate_normals(a, k=20))
        nb = _towards_scanner(b, estimate_normals(b, k=20))
        problems.append((a, na, b, nb, np.linalg.inv(pb) @ pa, seed))
    return problems


def _ours_global(problem):
    from volvis_ref.registration import fpfh, match_features, ransac

    a, na, b, nb, _, seed = problem
    fa = fpfh(a, na, radius=5 * VOXEL, max_nn=100)
    fb = fpfh(b, nb, radius=5 * VOXEL, max_nn=100)
    corr = match_features(fa, fb, mutual=True)
    return ransac(a, b, corr, threshold=1.5 * VOXEL, rng=seed, target_normals=nb).transform


def _open3d_global(o3d, problem):
    reg = o3d.pipelines.registration
    a, na, b, nb, _, seed = problem
    o3d.utility.random.seed(seed)
    pa, pb = _pcd(o3d, a, na), _pcd(o3d, b, nb)
    param = o3d.geometry.KDTreeSearchParamHybrid(radius=5 * VOXEL, max_nn=100)
    fa, fb = reg.compute_fpfh_feature(pa, param), reg.compute_fpfh_feature(pb, param)
    thr = 1.5 * VOXEL
    res = reg.registration_ransac_based_on_feature_matching(
        pa, pb, fa, fb, True, thr, reg.TransformationEstimationPointToPoint(False), 3,
        [reg.CorrespondenceCheckerBasedOnEdgeLength(0.9),
         reg.CorrespondenceCheckerBasedOnDistance(thr)],
        reg.RANSACConvergenceCriteria(100000, 0.999))
    res = reg.registration_icp(pa, pb, thr, res.transformation,
                               reg.TransformationEstimationPointToPlane(),
                               reg.ICPConvergenceCriteria(max_iteration=30))
    return np.asarray(res.transformation)


def _solved(estimate, truth) -> bool:
    from volvis_ref.registration import transform_error

    angle, dist = transform_error(estimate, truth)
    return angle < 1.0 and dist < 0.01 * OBJECT_SIZE


def run(quick: bool = False) -> list[Row]:
    from volvis_ref.registration import icp, transform_error

    o3d = open3d("registration", "Open3D")
    if o3d is None:
        return []
    rows = []
    with warnings.catch_warnings():
        # Open3D ships an older TBB than numba wants; numba falls back to OpenMP and warns.
        warnings.filterwarnings("ignore", message=".*TBB.*")
        n = 10_000 if quick else 50_000
        a, b, nb, truth, init = _icp_problem(n)
        repeat = 3 if quick else 5

        def ours_icp():
            return icp(a, b, method="point_to_plane", init=init, max_iterations=30,
                       tolerance=1e-6, max_distance=0.05, target_normals=nb)

        reg = o3d.pipelines.registration
        pa, pb = _pcd(o3d, a), _pcd(o3d, b, nb)

        def their_icp():
            return reg.registration_icp(pa, pb, 0.05, init,
                                        reg.TransformationEstimationPointToPlane(),
                                        reg.ICPConvergenceCriteria(max_iteration=30))

        t_ours, t_theirs = timeit(ours_icp, repeat=repeat), timeit(their_icp, repeat=repeat)
        r_ours, r_theirs = ours_icp(), their_icp()
        e_ours = transform_error(r_ours.transform, truth)
        e_theirs = transform_error(np.asarray(r_theirs.transformation), truth)
        rows.append(Row(
            "registration", f"point-to-plane ICP, {n} points, 3 deg start",
            "Open3D registration_icp", t_ours, t_theirs, target=1.0,
            notes={"rotation error ours/Open3D (deg)": f"{e_ours[0]:.4f}/{e_theirs[0]:.4f}",
                   "no worse": e_ours[0] <= e_theirs[0] + 1e-9,
                   "iterations ours": r_ours.iterations,
                   "fitness ours/Open3D": f"{r_ours.fitness:.3f}/{r_theirs.fitness:.3f}"}))

        # point-to-point from a large start: Open3D's KD-tree is at its best here (one
        # nearest neighbour within a wide bound); ours accelerates the crawl (Besl & McKay)
        src, dst, truth_pp = _p2p_problem(n)
        pa, pb = _pcd(o3d, src), _pcd(o3d, dst)

        def ours_p2p():
            return icp(src, dst, method="point_to_point", max_iterations=30, tolerance=1e-6,
                       max_distance=0.5)

        def their_p2p():
            return reg.registration_icp(pa, pb, 0.5, np.eye(4),
                                        reg.TransformationEstimationPointToPoint(),
                                        reg.ICPConvergenceCriteria(max_iteration=30))

        timed = interleaved({"ours": ours_p2p, "theirs": their_p2p}, repeat=repeat + 2)
        r_ours, r_theirs = ours_p2p(), their_p2p()
        plain = icp(src, dst, method="point_to_point", max_iterations=30, tolerance=1e-6,
                    max_distance=0.5, accelerate=False)
        e_ours = transform_error(r_ours.transform, truth_pp)
        e_theirs = transform_error(np.asarray(r_theirs.transformation), truth_pp)
        e_plain = transform_error(plain.transform, truth_pp)
        rows.append(Row(
            "registration", f"point-to-point ICP, {n} points, 14 deg start (0.25 rad), "
            "noise 0.005, max distance 0.5", "Open3D registration_icp", timed["ours"],
            timed["theirs"], target=0.6,
            notes={"iterations ours (converged) / Open3D": f"{r_ours.iterations} "
                   f"({r_ours.converged}) / 30 (its cap)",
                   "rotation error ours/Open3D (deg)": f"{e_ours[0]:.4f}/{e_theirs[0]:.4f}",
                   "no worse": e_ours[0] <= e_theirs[0] + 1e-9,
                   "ours without acceleration: iterations, rotation error (deg)":
                       f"{plain.iterations}, {e_plain[0]:.4f}",
                   "fitness ours/Open3D": f"{r_ours.fitness:.3f}/{r_theirs.fitness:.3f}",
                   "timed interleaved, runs": repeat + 2, "load average": _load()}))

        count = 5 if quick else 20
        problems = _global_problems(count, 10_000 if quick else 40_000)
        sizes = [len(p[k]) for p in problems for k in (0, 2)]
        t_ours = timeit(lambda: [_ours_global(p) for p in problems], repeat=1)
        t_theirs = timeit(lambda: [_open3d_global(o3d, p) for p in problems], repeat=1)
        ok_ours = sum(_solved(_ours_global(p), p[4]) for p in problems)
        ok_theirs = sum(_solved(_open3d_global(o3d, p), p[4]) for p in problems)
        rows.append(Row(
            "registration", f"FPFH + RANSAC + ICP, {count} problems, ~{int(np.mean(sizes))} points",
            "Open3D ransac_based_on_feature_matching", t_ours, t_theirs, target=1.0,
            notes={"solved ours/Open3D": f"{ok_ours}/{ok_theirs} of {count}",
                   "success rate at least Open3D's": ok_ours >= ok_theirs}))
    return rows
