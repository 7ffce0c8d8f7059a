"""Registration: rigid fits, neighbours, ICP, features, RANSAC and multi-view alignment.

Transforms are ``(4, 4)`` float64 rigid matrices ``[[R, t], [0, 0, 0, 1]]``
acting on ``(n, 3)`` points as ``points @ R.T + t``. A registration of a
``source`` onto a ``target`` returns the transform that maps the source into
the target's frame.
"""

from volvis_ref.registration.features import FPFH_SIZE, fpfh, match_features
from volvis_ref.registration.icp import IcpResult, icp
from volvis_ref.registration.keypoints import feature_points, integral_volume, repeatability
from volvis_ref.registration.multiview import (
    AlignResult,
    CycleError,
    PairResult,
    align_views,
    cycle_errors,
    spanning_tree,
)
from volvis_ref.registration.neighbors import NeighborIndex, nearest_neighbors
from volvis_ref.registration.ransac import RansacResult, ransac, ransac_trials, success_probability
from volvis_ref.registration.rigid import (
    apply_transform,
    compose,
    invert_transform,
    rigid_transform,
    rotation_about,
    rotation_angle,
    transform_error,
)
from volvis_ref.registration.sampling import voxel_downsample

__all__ = [
    "rigid_transform", "apply_transform", "invert_transform", "compose", "rotation_angle",
    "transform_error", "rotation_about", "NeighborIndex", "nearest_neighbors", "IcpResult", "icp",
    "FPFH_SIZE", "fpfh", "match_features", "RansacResult", "ransac", "ransac_trials",
    "success_probability",
    "AlignResult", "CycleError", "PairResult", "align_views", "cycle_errors",
    "spanning_tree", "voxel_downsample",
    "feature_points", "integral_volume", "repeatability",
]
