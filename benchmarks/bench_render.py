"""Ray casting: volvis_ref.render.raycast against VTK's CPU ray caster.

Two float32 volumes of 256^3 samples on ``[-1, 1]^3`` (the CT phantom of
``volvis_ref.datasets.phantom`` with the ``"ct-soft-tissue"`` transfer
function, and a Gaussian blob with ``"hot"``), a 512 x 512 image, the same
perspective camera (position, focal point, view up, 30 degree view angle),
the same sample distance (half the voxel spacing) and the same piecewise
linear transfer function (its control points handed to VTK's colour and
opacity functions, with ``ScalarOpacityUnitDistance`` = the TF's
``reference_step``) on both sides.

* ours: ``raycast(..., mode="composite")`` (early termination at 0.99 and
  empty-space skipping, the defaults) and ``mode="mip"``.
* anchor: ``vtkFixedPointVolumeRayCastMapper`` through pyvista
  (``Plotter(off_screen=True)``, ``add_volume(..., mapper="fixed_point")``)
  with ``AutoAdjustSampleDistances`` off, ``LockSampleDistanceToInputSpacing``
  off, ``ImageSampleDistance`` 1 and ``SampleDistance`` set, linear
  interpolation, no shading. Each timed frame marks the mapper modified and
  calls ``plotter.render()`` (after a first ``show`` that is the warm-up).

Target ratio 0.5 for each row. ``notes`` hold the frames per second of both
(one over the median time), the CPU seconds of both
(``time.process_time`` of the median run's process, both threads; useful when
the machine is shared) and the mean absolute difference between the two
images (RGB in [0, 1] over black).
"""

from __future__ import annotations

import time

import numpy as np

from benchmarks._harness import Row, timeit


def _phantom(n):
    import volvis_ref as vr
    from volvis_ref.render.transfer import TransferFunction1D

    ph = vr.datasets.phantom(shape=(n, n, n), dtype=np.float32)
    tf = TransferFunction1D.preset("ct-soft-tissue", reference_step=float(ph.spacing.min()))
    return np.ascontiguousarray(ph.values), ph.spacing.copy(), ph.origin.copy(), tf


def _blob(n):
    from volvis_ref.render.transfer import TransferFunction1D

    x = np.linspace(-1.0, 1.0, n)
    xx, yy, zz = np.meshgrid(x, x, x, indexing="ij", sparse=True)
    vol = np.exp(-((xx - 0.1) ** 2 + 1.5 * yy**2 + 0.7 * zz**2) / (2 * 0.3**2)).astype(np.float32)
    spacing = np.full(3, 2.0 / (n - 1))
    tf = TransferFunction1D.preset("hot", 0.0, 1.0, reference_step=float(spacing[0]))
    return np.ascontiguousarray(vol), spacing, np.full(3, -1.0), tf


class _VTKScene:
    """A pyvista off-screen plotter with one volume, set up like our raycast call."""

    def __init__(self, vol, spacing, origin, tf, camera, *, mode, step):
        import pyvista as pv
        import vtk

        pv.OFF_SCREEN = True
        grid = pv.ImageData(dimensions=vol.shape, spacing=tuple(spacing), origin=tuple(origin))
        grid.point_data["values"] = vol.ravel(order="F")  # x fastest: x = axis 0, y = 1, z = 2
        h, w = camera.image_size
        self.plotter = pv.Plotter(off_screen=True, window_size=(w, h))
        self.plotter.set_background("black")
        actor = self.plotter.add_volume(grid, scalars="values", mapper="fixed_point",
                                        opacity="linear", cmap="gray", show_scalar_bar=False)
        self.mapper = actor.mapper
        prop = actor.prop
        colors = vtk.vtkColorTransferFunction()
        opacity = vtk.vtkPiecewiseFunction()
        for v, c, a in zip(tf.values, tf.colors, tf.opacities):
            colors.AddRGBPoint(float(v), float(c[0]), float(c[1]), float(c[2]))
            opacity.AddPoint(float(v), float(a))
        prop.SetColor(colors)
        prop.SetScalarOpacity(opacity)
        prop.SetScalarOpacityUnitDistance(float(tf.reference_step))
        prop.SetInterpolationTypeToLinear()
        prop.ShadeOff()
        if mode == "mip":
            self.mapper.SetBlendModeToMaximumIntensity()
        else:
            self.mapper.SetBlendModeToComposite()
        self.mapper.SetAutoAdjustSampleDistances(0)
        self.mapper.SetLockSampleDistanceToInputSpacing(0)
        self.mapper.SetImageSampleDistance(1.0)
        self.mapper.SetSampleDistance(float(step))
        cam = self.plotter.camera
        cam.position = tuple(camera.position)
        cam.focal_point = tuple(camera.focal_point)
        cam.up = tuple(camera.view_up)
        cam.view_angle = float(camera.view_angle)
        self.plotter.show(auto_close=False)
        self.plotter.renderer.ResetCameraClippingRange()

    def render(self):
        self.mapper.Modified()
        self.plotter.render()

    def image(self):
        self.render()
        return self.plotter.screenshot(return_img=True).astype(np.float64) / 255.0

    def close(self):
        self.plotter.close()


def _cpu_seconds(fn, repeat):
    runs = []
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        runs.append(time.process_time() - t0)
    return float(np.median(runs))


def run(quick: bool = False) -> list[Row]:
    from volvis_ref.render import Camera, raycast

    n, size, repeat = (64, 128, 2) if quick else (256, 512, 5)
    rows = []
    for name, make in (("phantom", _phantom), ("Gaussian blob", _blob)):
        vol, spacing, origin, tf = make(n)
        centre = origin + (np.array(vol.shape) - 1) * spacing / 2
        offset = np.array([1.2, -2.5, 1.5]) * 1.2
        camera = Camera(centre + offset, centre, (1.0, 0.0, 0.0), view_angle=30.0,
                        image_size=(size, size))
        step = 0.5  # in units of the smallest spacing; VTK gets the physical distance
        for mode in ("composite", "mip"):
            def ours():
                return raycast(vol, camera, transfer_function=tf, mode=mode, step=step,
                               spacing=spacing, origin=origin, background=(0.0, 0.0, 0.0, 1.0))

            scene = _VTKScene(vol, spacing, origin, tf, camera, mode=mode,
                              step=step * float(spacing.min()))
            try:
                t_ours = timeit(ours, repeat=repeat)
                t_vtk = timeit(scene.render, repeat=repeat)
                cpu_ours = _cpu_seconds(ours, 2)
                cpu_vtk = _cpu_seconds(scene.render, 2)
                diff = np.abs(ours()[..., :3] - scene.image()[..., :3]).mean()
            finally:
                scene.close()
            rows.append(Row("render",
                            f"{mode}, {name} {n}^3 float32, {size}x{size}, step 0.5 voxel",
                            "VTK FixedPointVolumeRayCastMapper (pyvista)", t_ours, t_vtk,
                            target=0.5, notes={"frames/s ours/vtk": f"{1.0 / t_ours.median:.2f}/"
                                                                        f"{1.0 / t_vtk.median:.2f}",
                                               "cpu s ours/vtk": f"{cpu_ours:.3f}/{cpu_vtk:.3f}",
                                               "mean |rgb diff|": f"{diff:.3f}"}))
        if name == "phantom":
            rows.append(_preview_row(vol, spacing, origin, tf, camera, n, size, repeat))
    return rows


def _preview_row(vol, spacing, origin, tf, camera, n, size, repeat):
    """Progressive ray casting while the camera orbits: the preview's frames per second.

    A :class:`ProgressiveRenderer` is built once (it halves the volume); each
    frame is a new view (the camera turned by 3 degrees about the view-up axis
    through the centre), rendered at a quarter of the size with a step of 2
    voxels; the budget is 10 frames per second.
    """
    from benchmarks._harness import Timing
    from volvis_ref.render import Camera, ProgressiveRenderer, raycast

    centre = np.asarray(camera.focal_point)
    offset = np.asarray(camera.position) - centre
    up = np.asarray(camera.view_up) / np.linalg.norm(camera.view_up)
    frames = []
    for k in range(12):
        a = np.radians(3.0 * k)
        rotated = (offset * np.cos(a) + np.cross(up, offset) * np.sin(a)
                   + up * (up @ offset) * (1.0 - np.cos(a)))
        frames.append(Camera(centre + rotated, centre, up, view_angle=camera.view_angle,
                             image_size=camera.image_size))
    opts = dict(transfer_function=tf, spacing=spacing, origin=origin,
                background=(0.0, 0.0, 0.0, 1.0))
    t_setup = timeit(lambda: ProgressiveRenderer(vol, preview_scale=4, preview_step=2.0,
                                                 **opts), repeat=2)
    renderer = ProgressiveRenderer(vol, preview_scale=4, preview_step=2.0, **opts)
    state = {"k": 0}

    def preview():
        cam = frames[state["k"] % len(frames)]
        state["k"] += 1
        return renderer.preview(cam)

    t = timeit(preview, repeat=max(repeat, 3) * 2)
    first, full = renderer.frames(frames[0])
    diff = np.abs(first[0][..., :3] - full[0][..., :3]).mean()
    t_full = timeit(lambda: raycast(vol, frames[1], step=0.5, **opts), repeat=2)
    budget = Timing(first=0.1, median=0.1, runs=(0.1,))
    return Row("render", f"progressive preview while orbiting, phantom {n}^3 float32, "
               f"{size}x{size} shown ({size // 4}x{size // 4} rendered, step 2 voxels)",
               "10 frames/s budget", t, budget, target=1.0,
               notes={"preview frames/s": f"{1.0 / t.median:.1f}",
                      "set-up once per volume and transfer function (s)":
                          f"{t_setup.median:.3f}",
                      "full image frames/s (step 0.5)": f"{1.0 / t_full.median:.2f}",
                      "mean |rgb diff| preview vs full": f"{diff:.3f}"})
