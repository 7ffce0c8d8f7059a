"""A correct submission of the "registration" assignment (lesson 08), plain NumPy."""

import math

import numpy as np


def rigid_fit(source, target):
    source = np.asarray(source, dtype=np.float64)
    target = np.asarray(target, dtype=np.float64)
    cs, ct = source.mean(axis=0), target.mean(axis=0)
    h = (source - cs).T @ (target - ct)
    u, _, vt = np.linalg.svd(h)
    d = np.sign(np.linalg.det(vt.T @ u.T))
    r = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    out = np.eye(4)
    out[:3, :3] = r
    out[:3, 3] = ct - r @ cs
    return out


def icp_step(source, target, transform):
    source = np.asarray(source, dtype=np.float64)
    target = np.asarray(target, dtype=np.float64)
    moved = source @ transform[:3, :3].T + transform[:3, 3]
    d2 = ((moved[:, None, :] - target[None, :, :]) ** 2).sum(axis=2)
    nearest = target[np.argmin(d2, axis=1)]
    return rigid_fit(moved, nearest) @ transform


def ransac_trials(p, confidence):
    return max(1, math.ceil(math.log(1.0 - confidence) / math.log(1.0 - p ** 3)))


def compose_cycle(transforms):
    out = np.eye(4)
    for t in transforms:
        out = np.asarray(t) @ out
    return out
