"""Local shape descriptors (FPFH) and their matching into correspondences."""

from __future__ import annotations

import numpy as np

from volvis_ref._validate import as_array, as_int, as_points, as_scalar, describe
from volvis_ref.registration._feature_kernels import N_BINS, _fpfh, _spfh
from volvis_ref.registration.neighbors import NeighborIndex

__all__ = ["fpfh", "match_features", "FPFH_SIZE"]

#: Length of an FPFH descriptor: 3 angular features x 11 bins.
FPFH_SIZE = 3 * N_BINS


def _as_normals(normals, n: int, name: str = "normals") -> np.ndarray:
    nrm = as_points(normals, name=name, dim=3)
    if nrm.shape[0] != n:
        raise ValueError(f"{name} must have one row per point ({n}), got {nrm.shape[0]}")
    length = np.linalg.norm(nrm, axis=1)
    if np.any(length < 1e-12):
        raise ValueError(f"{name} contains a zero vector (row {int(np.argmin(length))})")
    return nrm / length[:, None]


def fpfh(points, normals, *, radius: float, max_nn: int = 100) -> np.ndarray:
    """Fast point feature histograms: a 33-number description of each point's neighbourhood.

    For a point ``p`` and each neighbour ``q`` within ``radius`` (at most the
    ``max_nn`` nearest), the pair gets a Darboux frame ``u = n_s``,
    ``v = u × d``, ``w = u × v`` (``d`` the unit vector from the source ``s``
    to the target ``t`` of the pair, the source being the point whose normal
    is closer to the line) and three angles::

        alpha = v · n_t          in [-1, 1]
        phi   = u · d            in [-1, 1]
        theta = atan2(w · n_t, u · n_t)   in [-pi, pi]

    Each angle is binned into 11 equal bins; the three histograms of a
    point's pairs, each normalised to sum to 1, form its SPFH. The FPFH adds
    to a point's SPFH the mean of its neighbours' SPFHs weighted by
    ``1 / distance``; in this implementation the weights are normalised to
    sum to one (so the descriptor does not depend on the units) and each
    11-bin block of the result is rescaled to sum to 100.

    The descriptor depends on the signs of the normals: orient them
    consistently (for a scan, towards the scanner) before calling this.
    Pairs without a frame (coincident points, a normal along the line) are
    skipped; a point without neighbours gets a zero descriptor.

    Parameters
    ----------
    points : (n, 3) array_like of float
    normals : (n, 3) array_like of float
        Non-zero (normalised here).
    radius : float
        Neighbourhood radius, > 0 (typically 5 times the point spacing).
    max_nn : int
        At most this many neighbours per point, >= 1.

    Returns
    -------
    (n, 33) float64
        Blocks ``[0:11]`` alpha, ``[11:22]`` phi, ``[22:33]`` theta.

    References
    ----------
    Rusu, R. B., Blodow, N., Beetz, M. "Fast point feature histograms (FPFH)
    for 3D registration", *ICRA* 2009, 3212-3217,
    DOI 10.1109/ROBOT.2009.5152473.
    """
    pts = as_points(points, name="points", dim=3)
    nrm = _as_normals(normals, pts.shape[0])
    radius = as_scalar(radius, name="radius", positive=True)
    max_nn = as_int(max_nn, name="max_nn", low=1)
    k = min(max_nn + 1, pts.shape[0])  # +1: the point itself is its own nearest neighbour
    dist, idx = NeighborIndex(pts)._query(pts, k, radius)
    if k == 1:
        dist, idx = dist[:, None], idx[:, None]
    idx = np.ascontiguousarray(idx)
    dist = np.ascontiguousarray(dist)
    spfh = _spfh(pts, nrm, idx)
    return _fpfh(spfh, idx, dist, 1e-12 * radius)


def match_features(f_source, f_target, *, ratio: float | None = None,
                   mutual: bool = True) -> np.ndarray:
    """Candidate correspondences: nearest neighbours in descriptor space.

    Each source descriptor is paired with its nearest target descriptor
    (Euclidean distance).

    Parameters
    ----------
    f_source : (n, d) array_like of float
    f_target : (m, d) array_like of float
    ratio : float, optional
        In (0, 1]: keep a pair only if its distance is below ``ratio`` times
        the distance to the second-nearest target descriptor (Lowe's ratio
        test; ``m >= 2``).
    mutual : bool
        Keep a pair only if the source descriptor is also the nearest of the
        target descriptor among the source descriptors (cross-check).

    Returns
    -------
    (k, 2) int64
        Rows ``(source index, target index)``, sorted by source index.

    References
    ----------
    Lowe, D. G. "Distinctive image features from scale-invariant keypoints",
    *IJCV* 60(2) (2004) 91-110, DOI 10.1023/B:VISI.0000029664.99615.94.
    """
    fs = as_array(f_source, name="f_source", ndim=2)
    ft = as_array(f_target, name="f_target", ndim=2)
    if fs.shape[1] != ft.shape[1]:
        raise ValueError(f"f_source and f_target must have the same number of columns, got "
                         f"{describe(fs)} and {describe(ft)}")
    if not isinstance(mutual, (bool, np.bool_)):
        raise TypeError(f"mutual must be True or False, got {describe(mutual)}")
    if ratio is not None:
        ratio = as_scalar(ratio, name="ratio", positive=True, high=1.0)
        if ft.shape[0] < 2:
            raise ValueError("the ratio test needs at least 2 target descriptors")
    k = 1 if ratio is None else 2
    dist, idx = NeighborIndex(ft)._query(fs, k, np.inf)
    src = np.arange(fs.shape[0])
    if ratio is None:
        tgt = idx
        keep = np.ones(fs.shape[0], dtype=bool)
    else:
        tgt = idx[:, 0]
        keep = dist[:, 0] < ratio * dist[:, 1]
    if mutual:
        _, back = NeighborIndex(fs)._query(ft, 1, np.inf)
        keep &= back[tgt] == src
    return np.ascontiguousarray(np.stack([src[keep], tgt[keep]], axis=1).astype(np.int64))
