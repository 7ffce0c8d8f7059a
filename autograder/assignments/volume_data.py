"""Assignment "volume-data" (lesson 00): indices and physical space, downsampling,
cleaning, byte order, resampling."""

from __future__ import annotations

import numpy as np

import volvis_ref as vr
from autograder import compare
from autograder.assignments import Assignment, Task, case, hidden_case, random_case


def _index_to_physical(index, spacing, origin):
    return np.asarray(origin, float) + np.asarray(index, float) * np.asarray(spacing, float)


def _downsample_mean(volume, factor):
    v = np.asarray(volume, dtype=np.float64)
    n = [s // factor for s in v.shape]
    v = v[:n[0] * factor, :n[1] * factor, :n[2] * factor]
    return v.reshape(n[0], factor, n[1], factor, n[2], factor).mean(axis=(1, 3, 5))


def _clean_volume(volume, low_pct, high_pct):
    v = np.array(volume, dtype=np.float64)
    finite = v[np.isfinite(v)]
    v[np.isnan(v)] = np.median(finite)
    lo, hi = np.percentile(finite, [low_pct, high_pct])
    return np.clip(v, lo, hi)


def _resample(volume, spacing, new_shape, new_spacing):
    grid = vr.grids.UniformGrid(new_shape, spacing=new_spacing)
    values = vr.interpolate.trilinear(volume, grid.points, spacing=spacing)
    return values.reshape(new_shape)


def _same_bytes(student, expected, *, hidden: bool):
    """Exact comparison of the stored bytes (byte-swapped floats may be NaN or inf)."""
    if not isinstance(student, np.ndarray):
        return compare.Outcome(passed=False, score=0.0,
                               message=f"expected a numpy array, got {type(student).__name__}",
                               error=None, tolerance=0.0)
    if student.shape != expected.shape:
        return compare.Outcome(passed=False, score=0.0,
                               message=f"shape {student.shape}, expected {expected.shape}",
                               error=None, tolerance=0.0)
    same = (np.ascontiguousarray(student).view(np.uint8).reshape(student.shape + (-1,))
            == np.ascontiguousarray(expected).view(np.uint8).reshape(expected.shape + (-1,)))
    wrong = int(np.count_nonzero(~same.all(axis=-1)))
    if wrong:
        return compare.Outcome(passed=False, score=0.0,
                               message=f"{wrong} of {expected.size} elements differ "
                                       f"from volume.byteswap()",
                               error=float(wrong), tolerance=0.0)
    return compare.Outcome(passed=True, score=1.0, message="identical bytes",
                           error=0.0, tolerance=0.0)


def _shape(rng, low, high):
    """A random 3D shape, each size in ``[low, high]``."""
    return tuple(int(n) for n in rng.integers(low, high + 1, 3))


def _with_infinities(rng):
    """Random values with NaN, +inf and -inf at random places (each about 12%)."""
    v = rng.normal(0.0, 10.0, _shape(rng, 2, 4))
    kind = rng.choice(4, size=v.shape, p=[0.64, 0.12, 0.12, 0.12])
    v[kind == 1] = np.nan
    v[kind == 2] = np.inf
    v[kind == 3] = -np.inf
    flat = v.reshape(-1)  # at least one of each, and enough finite values
    picks = rng.permutation(flat.size)
    flat[picks[:3]] = [np.nan, np.inf, -np.inf]
    flat[picks[3:7]] = rng.normal(0.0, 10.0, 4)
    return dict(volume=v, low_pct=float(rng.uniform(5, 20)), high_pct=float(rng.uniform(80, 95)))


def _one_sided_infinities(rng):
    """+inf only or -inf only (about 15 %), with NaN: a percentile of the non-NaN
    values would be infinite."""
    v = rng.normal(0.0, 10.0, _shape(rng, 3, 5))
    sign = 1.0 if rng.random() < 0.5 else -1.0
    flat = v.reshape(-1)
    picks = rng.permutation(flat.size)
    k = max(2, int(0.15 * flat.size))
    flat[picks[:k]] = sign * np.inf
    flat[picks[k:k + 2]] = np.nan
    return dict(volume=v, low_pct=float(rng.uniform(1, 20)), high_pct=float(rng.uniform(80, 99)))


def _coarser(rng):
    """A coarser grid with non-integer spacing ratios whose points all lie inside."""
    shape = np.array(_shape(rng, 6, 10))
    spacing = rng.uniform(0.4, 1.2, 3)
    new_spacing = spacing * rng.uniform(1.3, 2.7, 3)
    extent = (shape - 1) * spacing
    # the last new point stays inside by a margin, so rounding cannot put it outside
    new_shape = np.floor((extent - 0.01 * new_spacing) / new_spacing).astype(int) + 1
    return dict(volume=rng.random(tuple(shape)), spacing=tuple(spacing),
                new_shape=tuple(int(n) for n in new_shape), new_spacing=tuple(new_spacing))


def _all_outside_but_origin(rng):
    """New spacing longer than the volume on every axis: only the origin is inside."""
    shape = np.array(_shape(rng, 2, 4))
    spacing = rng.uniform(0.5, 2.0, 3)
    new_spacing = (shape - 1) * spacing * rng.uniform(1.2, 3.0, 3)
    return dict(volume=rng.random(tuple(shape)), spacing=tuple(spacing),
                new_shape=_shape(rng, 2, 3), new_spacing=tuple(new_spacing))


def _with_nan(shape, fraction, seed):
    rng = np.random.default_rng(seed)
    v = rng.normal(100.0, 20.0, shape)
    v[rng.random(shape) < fraction] = np.nan
    return v


ASSIGNMENT = Assignment(
    "volume-data", lesson="00", title="Volume data: indices, physical space and cleaning", tasks=[
        Task("index_to_physical(index, spacing, origin)", reference=_index_to_physical,
             compare=compare.ROUNDING, cases=[
            case("unit spacing, origin 0", index=np.array([[0, 0, 0], [1, 2, 3], [4, 0, 2]]),
                 spacing=(1.0, 1.0, 1.0), origin=(0.0, 0.0, 0.0)),
            case("anisotropic spacing and shifted origin",
                 index=np.array([[0, 0, 0], [1, 1, 1], [10, 20, 30]]),
                 spacing=(0.5, 2.0, 1.25), origin=(-1.0, 0.0, 3.5)),
            case("integer indices, spacing and origin", index=np.array(
                 [[0, 0, 0], [3, 1, 2], [7, 5, 1]], dtype=np.int32),
                 spacing=(2, 1, 3), origin=(-4, 0, 10)),
            case("an empty index", index=np.zeros((0, 3), dtype=np.int64),
                 spacing=(0.5, 1.0, 2.0), origin=(1.0, 2.0, 3.0)),
            random_case("fractional indices", seed=1, make=lambda rng: dict(
                index=rng.uniform(0, 50, (30, 3)), spacing=(0.7, 0.7, 2.5),
                origin=(10.0, -5.0, 0.25))),
            hidden_case("no points", make=lambda rng: dict(
                index=np.zeros((0, 3), dtype=np.int64 if rng.random() < 0.5 else np.int32),
                spacing=tuple(rng.uniform(0.1, 3.0, 3)),
                origin=tuple(rng.uniform(-100, 100, 3)))),
            hidden_case("int32 indices, negative origin", make=lambda rng: dict(
                index=rng.integers(0, 512, (int(rng.integers(50, 150)), 3)).astype(np.int32),
                spacing=tuple(rng.uniform(0.2, 1.5, 3)),
                origin=tuple(-rng.uniform(1.0, 100.0, 3)))),
        ], hint="physical = origin + index * spacing, per axis, as float64 (n, 3)"),
        Task("downsample_mean(volume, factor)", reference=_downsample_mean,
             compare=compare.ROUNDING, cases=[
            case("4x4x4 by 2", volume=np.arange(64.0).reshape(4, 4, 4), factor=2),
            case("factor 1 keeps the volume", volume=np.arange(24.0).reshape(2, 3, 4),
                 factor=1),
            case("uint8 volume, not a cube, factor 2", volume=(
                 np.arange(4 * 6 * 2) * 37 % 256).astype(np.uint8).reshape(4, 6, 2), factor=2),
            random_case("remainder dropped (7, 9, 5) by 2", seed=3, make=lambda rng: dict(
                volume=rng.random((7, 9, 5)), factor=2)),
            hidden_case("factor 3, remainders", make=lambda rng: dict(
                volume=rng.random(_shape(rng, 6, 11)), factor=3)),
            hidden_case("uint8 volume (no overflow)", make=lambda rng: dict(
                volume=rng.integers(200, 256, _shape(rng, 8, 13)).astype(np.uint8),
                factor=4)),
        ], hint="crop to a multiple of factor, reshape to (n0, f, n1, f, n2, f), "
                "mean over axes 1, 3, 5"),
        Task("clean_volume(volume, low_pct, high_pct)", reference=_clean_volume,
             compare=compare.ROUNDING, cases=[
            random_case("no NaN, clip to 5..95", seed=6, make=lambda rng: dict(
                volume=rng.normal(0.0, 1.0, (6, 7, 8)), low_pct=5.0, high_pct=95.0)),
            case("NaN replaced by the median", volume=_with_nan((5, 5, 5), 0.1, 7),
                 low_pct=0.0, high_pct=100.0),
            case("NaN and clipping", volume=_with_nan((6, 6, 6), 0.05, 8),
                 low_pct=2.0, high_pct=98.0),
            case("+inf only: clipped, not used", volume=np.array(
                 [[[1.0, np.inf, 3.0], [np.nan, 5.0, np.inf]],
                  [[-2.0, 8.0, np.inf], [4.0, np.nan, 0.5]]]), low_pct=10.0, high_pct=90.0),
            case("-inf only, float32 volume", volume=np.array(
                 [[[-np.inf, 20.0, 7.3], [1000.0, -5.0, -np.inf]],
                  [[3.0, np.nan, -1.0], [-np.inf, 12.1, 900.0]]], dtype=np.float32),
                 low_pct=25.0, high_pct=95.0),
            case("an int16 volume", volume=np.array(
                 [[[-300, 20, 7], [1000, -5, 64]], [[3, 3, -1], [250, 12, 900]]],
                 dtype=np.int16), low_pct=10.0, high_pct=75.0),
            hidden_case("infinities are clipped, not used", make=_with_infinities),
            hidden_case("infinities on one side only", make=_one_sided_infinities),
            hidden_case("int16 volume", make=lambda rng: dict(
                volume=rng.integers(-1000, 3000, _shape(rng, 6, 10)).astype(np.int16),
                low_pct=float(rng.uniform(0.5, 3)), high_pct=float(rng.uniform(97, 99.5)))),
        ], hint="percentiles and the median of the finite values only "
                "(np.isfinite); replace NaN first, then np.clip"),
        Task("swap_byte_order(volume)", reference=lambda volume: volume.byteswap(),
             compare=_same_bytes, cases=[
            case("int16", volume=np.array([[[1, 256, -2]], [[1000, 0, 32767]]],
                                          dtype=np.int16)),
            random_case("float32", seed=10, make=lambda rng: dict(
                volume=rng.normal(0, 100, (3, 4, 5)).astype(np.float32))),
            random_case("uint16 CT-like", seed=11, make=lambda rng: dict(
                volume=rng.integers(0, 4096, (4, 4, 4)).astype(np.uint16))),
            hidden_case("uint8 is unchanged", make=lambda rng: dict(
                volume=rng.integers(0, 256, _shape(rng, 2, 5)).astype(np.uint8))),
            hidden_case("big-endian float64", make=lambda rng: dict(
                volume=rng.normal(0, 100, _shape(rng, 2, 4)).astype(">f8"))),
            hidden_case("int32", make=lambda rng: dict(
                volume=rng.integers(-2**31, 2**31 - 1, _shape(rng, 2, 4)).astype(np.int32))),
        ], hint="reverse the bytes of every element and keep the dtype: volume.byteswap()"),
        Task("resample(volume, spacing, new_shape, new_spacing)", reference=_resample,
             compare=compare.arrays(rtol=1e-10, atol=1e-12), points=2.0, cases=[
            case("twice as fine", volume=np.arange(27.0).reshape(3, 3, 3) ** 1.5,
                 spacing=(1.0, 1.0, 1.0), new_shape=(5, 5, 5),
                 new_spacing=(0.5, 0.5, 0.5)),
            random_case("anisotropic to isotropic", seed=14, make=lambda rng: dict(
                volume=rng.random((4, 5, 3)), spacing=(1.0, 1.0, 2.0), new_shape=(4, 5, 5),
                new_spacing=(1.0, 1.0, 1.0))),
            random_case("beyond the volume -> NaN", seed=15, make=lambda rng: dict(
                volume=rng.random((5, 5, 5)), spacing=(1.0, 1.0, 1.0), new_shape=(7, 6, 3),
                new_spacing=(0.75, 1.0, 2.0))),
            hidden_case("coarser, non-integer ratios", make=_coarser),
            hidden_case("all outside but the origin", make=_all_outside_but_origin),
        ], hint="new grid point (i, j, k) is at (i, j, k) * new_spacing; divide by spacing "
                "to get old index coordinates, interpolate trilinearly, NaN outside"),
    ],
)
