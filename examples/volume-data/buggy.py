"""A buggy submission of the "volume-data" assignment, with known mistakes.

Expected score 3.9222 / 6 (= 1 + 1 + 5/9 + 1/6 + 1.2):
- index_to_physical: correct (1 point).
- downsample_mean: correct (1 point).
- clean_volume: takes percentiles of all values with np.nanpercentile, so
  infinities shift the percentiles: fails "+inf only: clipped, not used", "-inf
  only, float32 volume" and the hidden "infinities are clipped, not used" and
  "infinities on one side only" (5/9 of 1 point).
- swap_byte_order: returns the values reinterpreted in the other byte order
  (`view(dtype.newbyteorder())`), so the dtype changes: passes only the uint8
  case, where byte order does not exist (1/6 of 1 point).
- resample: correct inside, but forgets that points beyond the volume are
  NaN (it clamps them onto the border): fails "beyond the volume -> NaN" and
  "all outside but the origin" (3/5 of 2 points).
"""

import numpy as np


def index_to_physical(index, spacing, origin):
    return np.asarray(origin, dtype=np.float64) + np.asarray(index) * np.asarray(spacing)


def downsample_mean(volume, factor):
    v = np.asarray(volume, dtype=np.float64)
    n0, n1, n2 = (s // factor for s in v.shape)
    v = v[:n0 * factor, :n1 * factor, :n2 * factor]
    return v.reshape(n0, factor, n1, factor, n2, factor).mean(axis=(1, 3, 5))


def clean_volume(volume, low_pct, high_pct):
    v = np.array(volume, dtype=np.float64)
    v[np.isnan(v)] = np.nanmedian(v[np.isfinite(v)])
    low, high = np.nanpercentile(volume.astype(np.float64), [low_pct, high_pct])  # BUG: inf used
    return np.clip(v, low, high)


def swap_byte_order(volume):
    return volume.view(volume.dtype.newbyteorder())  # BUG: changes the dtype, not the bytes


def resample(volume, spacing, new_shape, new_spacing):
    volume = np.asarray(volume, dtype=np.float64)
    axes = [np.arange(n) * h / s for n, h, s in zip(new_shape, new_spacing, spacing)]
    u = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    shape = np.array(volume.shape)
    u = np.minimum(u, shape - 1)  # BUG: clamps outside points instead of giving NaN
    cell = np.clip(np.floor(u).astype(np.int64), 0, shape - 2)
    t = u - cell
    out = np.zeros(len(u))
    for corner in np.ndindex(2, 2, 2):
        c = np.array(corner)
        w = np.prod(np.where(c == 1, t, 1.0 - t), axis=1)
        idx = cell + c
        out += w * volume[idx[:, 0], idx[:, 1], idx[:, 2]]
    return out.reshape(new_shape)
