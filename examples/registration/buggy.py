"""A buggy submission of the "registration" assignment, with known mistakes.

Expected score 1.9158 / 6 (= 2 * 8/12 + 2 * 1/7 + 2/13 + 1/7):
- rigid_fit: never corrects the sign of det(V Uᵀ), so a mirrored or flat
  (coplanar) cloud gets a reflection instead of a rotation: fails "mirror
  image: still a rotation" and the coplanar cases, passes the other 8 of 12
  cases (8/12 of 2 points).
- icp_step: returns only the new fit, forgetting to compose it with the current
  transform: passes only "identity start, 300 points" (1/7 of 2 points).
- ransac_trials: uses p**2 instead of p**3 (pairs instead of triplets):
  passes only "almost all inliers" and "tiny confidence: at least 1", where
  both give 1 (2/13 of 1 point).
- compose_cycle: multiplies in the wrong order (T_1 @ T_2 @ ... @ T_k):
  passes only "one view: the transform itself" (1/7 of 1 point).
"""

import math

import numpy as np


def rigid_fit(source, target):
    source = np.asarray(source, dtype=np.float64)
    target = np.asarray(target, dtype=np.float64)
    cs, ct = source.mean(axis=0), target.mean(axis=0)
    u, _, vt = np.linalg.svd((source - cs).T @ (target - ct))
    r = vt.T @ u.T  # BUG: may be a reflection
    out = np.eye(4)
    out[:3, :3] = r
    out[:3, 3] = ct - r @ cs
    return out


def icp_step(source, target, transform):
    source = np.asarray(source, dtype=np.float64)
    target = np.asarray(target, dtype=np.float64)
    moved = source @ transform[:3, :3].T + transform[:3, 3]
    d2 = ((moved[:, None, :] - target[None, :, :]) ** 2).sum(axis=2)
    return rigid_fit(moved, target[np.argmin(d2, axis=1)])  # BUG: @ transform missing


def ransac_trials(p, confidence):
    return max(1, math.ceil(math.log(1.0 - confidence) / math.log(1.0 - p ** 2)))  # BUG


def compose_cycle(transforms):
    out = np.eye(4)
    for t in transforms:
        out = out @ np.asarray(t)  # BUG: wrong order
    return out
