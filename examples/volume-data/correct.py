"""A correct submission of the "volume-data" assignment (lesson 00), plain NumPy."""

import numpy as np


def index_to_physical(index, spacing, origin):
    index = np.asarray(index, dtype=np.float64)
    return np.asarray(origin, dtype=np.float64) + index * np.asarray(spacing, dtype=np.float64)


def downsample_mean(volume, factor):
    v = np.asarray(volume, dtype=np.float64)
    n0, n1, n2 = (s // factor for s in v.shape)
    v = v[:n0 * factor, :n1 * factor, :n2 * factor]
    return v.reshape(n0, factor, n1, factor, n2, factor).mean(axis=(1, 3, 5))


def clean_volume(volume, low_pct, high_pct):
    v = np.array(volume, dtype=np.float64)
    finite = v[np.isfinite(v)]
    v[np.isnan(v)] = np.median(finite)
    low, high = np.percentile(finite, [low_pct, high_pct])
    return np.clip(v, low, high)


def swap_byte_order(volume):
    return volume.byteswap()


def resample(volume, spacing, new_shape, new_spacing):
    volume = np.asarray(volume, dtype=np.float64)
    axes = [np.arange(n) * h / s for n, h, s in zip(new_shape, new_spacing, spacing)]
    u = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    shape = np.array(volume.shape)
    inside = np.all((u >= 0) & (u <= shape - 1), axis=1)
    cell = np.clip(np.floor(u).astype(np.int64), 0, shape - 2)
    t = u - cell
    out = np.zeros(len(u))
    for corner in np.ndindex(2, 2, 2):
        c = np.array(corner)
        w = np.prod(np.where(c == 1, t, 1.0 - t), axis=1)
        idx = np.clip(cell + c, 0, shape - 1)
        out += w * volume[idx[:, 0], idx[:, 1], idx[:, 2]]
    out[~inside] = np.nan
    return out.reshape(new_shape)
