"""Feature-point repeatability against Open3D's ISS keypoints.

The cloud: ``datasets.scan_surface("bunny-like")`` (bounding-box diagonal
about 3.3), sampled densely (60,000 points); cloud A is a random subset of
20,000 of them, cloud B a *different* random subset of 20,000, moved by a
random rigid motion (any rotation, a shift up to 2 units) and given Gaussian
noise of standard deviation 0, 0.5 % or 1 % of the diagonal on every
coordinate. Each detector runs on both clouds with no normals; the
repeatability is the fraction of A's features that have one of B's features
within ``epsilon = 2 %`` of the diagonal after the true motion, averaged over
5 seeded motions per noise level. For scale, the *random* baseline picks as
many random points in A and B as our detector found and measures the same.

Ours: ``feature_points(points, radii=(0.2, 0.28, 0.4), min_distance=0.3)``
(6 %, 8.5 % and 12 % of the diagonal). ISS: ``compute_iss_keypoints`` with
``salient_radius = non_max_radius = 0.2`` (tried 0.1, 0.15, 0.2 and 0.1/0.3:
0.2 repeats best and gives a similar number of keypoints) and its default
eigenvalue ratios. The time is that of one detection on a noisy B (median of
3 after a warm-up). Targets: repeatability at least ISS's at every noise
level, time at most 1.0 x ISS's.

Open3D is optional (the ``bench`` extra); without it the rows are skipped
with a note on stderr.
"""

from __future__ import annotations

import warnings

import numpy as np

from benchmarks._harness import Row, interleaved, open3d

DIAGONAL = 3.3
RADII = (0.2, 0.28, 0.4)
MIN_DISTANCE = 0.3
ISS_RADIUS = 0.2
EPSILON = 0.02 * DIAGONAL
NOISE = (0.0, 0.005, 0.01)


def _problem(seed: int, noise: float, n: int):
    """Clouds A and B (resampled, moved, noisy) and the true motion of A into B."""
    from volvis_ref import datasets
    from volvis_ref.registration import apply_transform, rotation_about

    rng = np.random.default_rng(seed)
    dense = datasets.scan_surface("bunny-like", 3 * n, rng=seed)
    a = dense[rng.permutation(3 * n)[:n]]
    b = dense[rng.permutation(3 * n)[:n]]
    motion = rotation_about(rng.normal(size=3), rng.uniform(0.0, 180.0),
                            translation=rng.uniform(-2.0, 2.0, 3))
    b = apply_transform(motion, b) + rng.normal(0.0, noise * DIAGONAL, b.shape)
    return a, b, motion


def _ours(points):
    from volvis_ref.registration import feature_points

    return points[feature_points(points, radii=RADII, min_distance=MIN_DISTANCE)]


def _iss(o3d, points):
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    keys = o3d.geometry.keypoint.compute_iss_keypoints(pcd, salient_radius=ISS_RADIUS,
                                                       non_max_radius=ISS_RADIUS)
    return np.asarray(keys.points)


def run(quick: bool = False) -> list[Row]:
    from volvis_ref.registration import repeatability

    o3d = open3d("keypoints", "ISS")
    if o3d is None:
        return []
    n = 8000 if quick else 20_000
    seeds = range(2 if quick else 5)
    repeat = 1 if quick else 3
    rows = []
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*TBB.*")
        for noise in NOISE:
            ours, iss, chance, counts = [], [], [], []
            for seed in seeds:
                a, b, motion = _problem(seed, noise, n)
                fa, fb = _ours(a), _ours(b)
                ia, ib = _iss(o3d, a), _iss(o3d, b)
                rng = np.random.default_rng(1000 + seed)
                ra = a[rng.choice(n, len(fa), replace=False)]
                rb = b[rng.choice(n, len(fb), replace=False)]
                ours.append(repeatability(fa, fb, epsilon=EPSILON, transform=motion))
                iss.append(repeatability(ia, ib, epsilon=EPSILON, transform=motion))
                chance.append(repeatability(ra, rb, epsilon=EPSILON, transform=motion))
                counts.append((len(fa), len(fb), len(ia), len(ib)))
            a, b, _ = _problem(0, noise, n)
            t = interleaved({"ours": lambda: _ours(b), "iss": lambda: _iss(o3d, b)},
                            repeat=repeat)
            c = np.mean(counts, axis=0)
            rows.append(Row(
                "keypoints",
                f"detect on {n} bunny-like points, resampled + moved, noise {noise * 100:g} % "
                f"of diagonal, {len(seeds)} motions",
                "Open3D compute_iss_keypoints", t["ours"], t["iss"], target=1.0,
                notes={"repeatability ours/ISS/random": f"{np.mean(ours):.2f}/{np.mean(iss):.2f}/"
                                                         f"{np.mean(chance):.2f}",
                       "repeatability at least ISS's": bool(np.mean(ours) >= np.mean(iss)),
                       "features A/B ours": f"{c[0]:.0f}/{c[1]:.0f}",
                       "keypoints A/B ISS": f"{c[2]:.0f}/{c[3]:.0f}",
                       "epsilon": f"{EPSILON:.3f} (2 % of diagonal)"}))
    return rows
