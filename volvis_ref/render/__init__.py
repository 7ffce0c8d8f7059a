"""Direct volume rendering: cameras, ray casting, compositing, transfer functions, slicing.

:class:`Camera` turns pixels into rays (VTK's names: position, focal point,
view up, view angle, parallel scale); :func:`raycast` samples a volume along
them and composites the samples (``composite``, ``composite_back_to_front``,
``mip``, ``minip``, ``average``, ``first_hit``); :class:`Shading` holds the
Phong parameters. Images are ``(H, W, 4)`` float64 straight RGBA, row 0 at
the top.
"""

from volvis_ref.render.camera import Camera, intersect_box
from volvis_ref.render.object_order import render_slices
from volvis_ref.render.progressive import ProgressiveRenderer, progressive, scaled_camera
from volvis_ref.render.raycast import MODES, Shading, raycast
from volvis_ref.render.shear_warp import shear_warp
from volvis_ref.render.slicing import Slice, mpr, slice_volume
from volvis_ref.render.splat import splat
from volvis_ref.render.texture_slices import texture_slices
from volvis_ref.render.transfer import (
                                       RectangleWidget,
                                       TransferFunction1D,
                                       TransferFunction2D,
                                       TriangleWidget,
                                       correct_opacity,
                                       histogram,
                                       joint_histogram,
)

__all__ = ["Camera", "intersect_box", "raycast", "Shading", "MODES"]
__all__ += ["TransferFunction1D", "TransferFunction2D", "RectangleWidget", "TriangleWidget",
            "correct_opacity", "histogram", "joint_histogram", "Slice", "slice_volume", "mpr",
            "render_slices", "shear_warp", "splat", "texture_slices", "progressive",
            "scaled_camera", "ProgressiveRenderer"]
