"""Latency of the lessons' widget callbacks (lessons 06-09), each against a 150 ms budget.

A widget answers a slider by running its callback; it must answer within 150 ms on the
lesson's own data for the view to follow the hand. Each row builds what the lesson builds
before its widget appears (the volume and renderer, the precomputed ICP iterations or
Poisson reconstructions, the 3D scene), then runs the callback body of the lesson, the same
call sequence, on several slider values: one call per value first (compiling, filling
caches: ``first`` is the slowest of those), then ``repeat`` rounds over all the values;
the time is the median of those calls. The anchor is the budget, so the ratio is
``median / 0.150`` and the target 1.

* 06 camera orbit (``on_move``): ``ProgressiveRenderer.preview`` of the blurred 80^3
  phantom at 256 x 256 (a quarter of the pixels per axis rendered, step 2 voxels, from
  the half-resolution volume) and the PNG of the picture widget. The full image the
  widget draws once the sliders rest (step 0.5) is reported in the notes.
* 07 transfer-function editor (``on_edit``): build the edited TF and a
  ``ProgressiveRenderer`` for it, its preview of the blurred 96^3 phantom at 128 x 128
  (half the pixels per axis, step 2 voxels, half-resolution volume), the TF strip over the
  histogram, two PNGs. The full image after the sliders rest (step 0.5) is in the notes.
* 08 ICP stepper (``show_icp``): move the source actor of a scene built once (two scans of
  2,500 points drawn as dots by ``vr.viz.plotter``) by the iteration's precomputed
  transform, render, screenshot, PNG, 560 x 420.
* 09 Poisson depth slider (``show_poisson``): put the precomputed reconstruction of the
  knot tube (6,000 samples) at the chosen (noise, depth) into a scene built once, render,
  screenshot, PNG, 560 x 420.
"""

from __future__ import annotations

import io
import itertools
import os
import statistics
import time

import numpy as np

from benchmarks import _harness
from benchmarks._harness import Row, Timing

BUDGET = 0.150


def _png(image) -> bytes:
    """The PNG the lessons put into their image widgets (uint8 as it is, floats in [0, 1])."""
    import PIL.Image

    image = np.asarray(image)
    if image.dtype != np.uint8:
        image = np.uint8(255 * image.clip(0, 1))
    buffer = io.BytesIO()
    PIL.Image.fromarray(image).save(buffer, format="png", compress_level=1)
    return buffer.getvalue()


def _latency(callback, values, *, repeat: int) -> Timing:
    """``callback(value)`` for every value once (warm-up), then ``repeat`` rounds; the median.

    Under :mod:`benchmarks.paired` or :mod:`benchmarks.counted` the values are taken in
    turn through :func:`benchmarks._harness.timeit`, which times or counts each call."""
    if _harness.PAIR is not None:
        turn = itertools.cycle(values)
        return _harness.timeit(lambda: callback(next(turn)), repeat=repeat * len(values))
    first = 0.0
    for v in values:
        t0 = time.perf_counter()
        callback(v)
        first = max(first, time.perf_counter() - t0)
    runs = []
    for _ in range(repeat):
        for v in values:
            t0 = time.perf_counter()
            callback(v)
            runs.append(time.perf_counter() - t0)
    return Timing(first=first, median=statistics.median(runs), runs=tuple(runs))


def _row(problem: str, timing: Timing, notes: dict) -> Row:
    budget = Timing(first=BUDGET, median=BUDGET, runs=(BUDGET,))
    notes = {"median callback (ms)": round(1000 * timing.median, 1),
             "slowest timed call (ms)": round(1000 * max(timing.runs), 1), **notes}
    return Row("widgets_scenes", problem, "150 ms budget", timing, budget, target=1.0,
               notes=notes)


def _quiet_vtk():
    import pyvista as pv
    from vtkmodules.vtkCommonCore import vtkLogger

    pv.OFF_SCREEN = True
    vtkLogger.SetStderrVerbosity(vtkLogger.VERBOSITY_OFF)
    return pv


# --------------------------------------------------------------------------- lesson 06
def _orbit(azimuth_deg, elevation_deg, *, distance=4.2, size=(128, 128)):
    from volvis_ref.render import Camera

    a, e = np.radians(azimuth_deg), np.radians(elevation_deg)
    eye = distance * np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    return Camera(eye, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), image_size=size)


def _lesson06_tf():
    from volvis_ref.render import TransferFunction1D

    return TransferFunction1D(
        [-1000, -100, 100, 200, 300, 400, 700, 1000],
        [[0, 0, 0], [0.9, 0.7, 0.6], [0.9, 0.7, 0.6], [0.9, 0.2, 0.1], [0.9, 0.1, 0.1],
         [0.9, 0.2, 0.1], [1, 0.95, 0.85], [1, 1, 1]],
        [0, 0, 0.03, 0, 0.9, 0, 0, 0.4], reference_step=0.1)


def orbit_row(repeat: int) -> Row:
    from scipy.ndimage import gaussian_filter

    import volvis_ref as vr

    raw = vr.datasets.phantom(shape=(80, 80, 80))
    ct = vr.Field(gaussian_filter(raw.values, 1.0), spacing=raw.spacing, origin=raw.origin)
    size = (256, 256)
    black = (0.0, 0.0, 0.0, 1.0)
    t0 = time.perf_counter()
    renderer = vr.render.ProgressiveRenderer(ct, step=0.5, preview_step=2.0,
                                             transfer_function=_lesson06_tf(), background=black)
    build = time.perf_counter() - t0
    elevation = 20.0

    def on_move(azimuth):
        image = renderer.preview(_orbit(azimuth, elevation, size=size))
        _png(image[..., :3].clip(0, 1))

    azimuths = [-35.0 + 15.0 * k for k in range(8)]
    timing = _latency(on_move, azimuths, repeat=repeat)
    full = _latency(lambda az: renderer.full(_orbit(az, elevation, size=size)), azimuths[:3],
                    repeat=1)
    preview = renderer.preview(_orbit(-35.0, elevation, size=size))
    exact = renderer.full(_orbit(-35.0, elevation, size=size))
    return _row("06 camera orbit: azimuth slider, progressive preview, 80^3 phantom, 256x256",
                timing, {"slider values": len(azimuths),
                         "renderer built once (s)": round(build, 3),
                         "full image after the slider rests (ms)": round(1000 * full.median, 1),
                         "mean |rgb| preview vs full": round(float(np.abs(
                             preview[..., :3] - exact[..., :3]).mean()), 4)})


# --------------------------------------------------------------------------- lesson 07
def _edited_tf(skin, centre, width, peak, cmap, reference_step):
    import matplotlib

    from volvis_ref.render import TransferFunction1D

    rgb = matplotlib.colormaps[cmap]((centre + 1000) / 2000)[:3]
    merged = {v: (c, a) for v, a, c in zip([-1000.0, 50.0, 100.0, 150.0], [0.0, 0.0, skin, 0.0],
                                           [[0, 0, 0]] + [[0.9, 0.7, 0.6]] * 3)}
    for v, a in [(centre - width, 0.0), (centre, peak), (centre + width, 0.0)]:
        old = merged.get(v, ([0, 0, 0], 0.0))
        merged[v] = (rgb, max(a, old[1]))
    vals = sorted(merged)
    return TransferFunction1D(vals, [merged[v][0] for v in vals], [merged[v][1] for v in vals],
                              reference_step=reference_step)


def tf_editor_row(repeat: int) -> Row:
    from scipy.ndimage import gaussian_filter

    import volvis_ref as vr

    R = vr.render
    raw = vr.datasets.phantom(shape=(96, 96, 96), noise=5.0)
    phantom = vr.Field(gaussian_filter(raw.values, 1.0), spacing=raw.spacing, origin=raw.origin)
    camera = R.Camera((3.2, -2.2, 1.4), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), image_size=(128, 128))
    logc, edges = R.histogram(phantom.values, 220, value_range=(-1100, 1100), log=True)
    centres = 0.5 * (edges[1:] + edges[:-1])
    x_tf = np.linspace(-1100, 1100, 320)
    hist_tf = np.interp(x_tf, centres, logc / logc.max())
    rows = np.linspace(1.0, 0.0, 120)[:, None]

    def on_edit(centre):
        tf = _edited_tf(0.02, centre, 120.0, 0.6, "autumn", 0.05)
        quick = R.ProgressiveRenderer(phantom, preview_scale=2, transfer_function=tf,
                                      background=(0.0, 0.0, 0.0, 1.0))
        _png(quick.preview(camera)[..., :3])
        rgba = tf(x_tf)
        tf_image = np.where((rows <= rgba[:, 3])[..., None], rgba[:, :3],
                            np.where((rows <= hist_tf)[..., None], 0.8, 1.0))
        tf_image[-8:] = rgba[:, :3]
        _png(tf_image)

    def full_render(centre):
        tf = _edited_tf(0.02, centre, 120.0, 0.6, "autumn", 0.05)
        _png(R.raycast(phantom, camera, transfer_function=tf, step=0.5, shading=None,
                       background=(0.0, 0.0, 0.0, 1.0))[..., :3].clip(0, 1))

    centres_tried = [300.0 + 60.0 * k for k in range(-4, 5)]
    timing = _latency(on_edit, centres_tried, repeat=repeat)
    full = _latency(full_render, centres_tried[:3], repeat=1)
    return _row("07 transfer-function editor: tent centre slider, progressive preview, "
                "96^3 phantom, 128x128", timing,
                {"slider values": len(centres_tried),
                 "full image after the sliders rest (ms)": round(1000 * full.median, 1)})


# --------------------------------------------------------------------------- lesson 08
def icp_row(repeat: int) -> Row:
    import volvis_ref as vr

    pv = _quiet_vtk()
    reg = vr.registration
    views = vr.datasets.scan_views(n_views=6, points_per_view=10000, noise=0.002, rng=0)
    a = views[2][0][::4]
    b, pose_b = vr.datasets.scan_views(n_views=6, points_per_view=2500, noise=0.002, rng=1)[2]
    truth_ab = np.linalg.inv(pose_b) @ views[2][1]
    start = reg.rotation_about([0.2, 1.0, 0.3], 12.0) @ truth_ab
    t0 = time.perf_counter()
    icp_steps = [reg.icp(a, b, init=start, max_iterations=k, tolerance=0.0) for k in range(21)]
    precompute = time.perf_counter() - t0
    history = icp_steps[-1].history
    t0 = time.perf_counter()
    scene = vr.viz.plotter([pv.PointSet(b), pv.PointSet(a)], window_size=(560, 420))
    build = time.perf_counter() - t0
    source_actor = list(scene.renderer.actors.values())[1]
    captions = []
    try:
        def show_icp(iteration):
            res = icp_steps[iteration]
            source_actor.user_matrix = res.transform
            scene.render()
            _png(scene.screenshot(return_img=True))
            angle = reg.transform_error(res.transform, truth_ab)[0]
            captions.append(f"iteration {iteration}: {angle:.2f} degrees off, "
                            f"RMSE of closest pairs {history[iteration]:.4f}")

        timing = _latency(show_icp, list(range(21)), repeat=repeat)
        # the picture moves with the slider: iterations 0 and 20 differ
        show_icp(0)
        first = np.asarray(scene.screenshot(return_img=True)).astype(float)
        show_icp(20)
        last = np.asarray(scene.screenshot(return_img=True)).astype(float)
        changed = float(np.mean(np.any(first != last, axis=-1)))
    finally:
        scene.close()
    return _row("08 ICP stepper: iteration slider, 2 x 2500 points (dots), 560x420", timing,
                {"slider values": 21, "ICP iterations precomputed (s)": round(precompute, 2),
                 "scene built once (s)": round(build, 2),
                 "pixels changed iteration 0 -> 20": round(changed, 3)})


# --------------------------------------------------------------------------- lesson 09
def poisson_row(repeat: int) -> Row:
    import volvis_ref as vr

    _quiet_vtk()
    knot_pts, knot_nrm, knot_d = vr.datasets.sample_knot_tube(6000, rng=8)
    diag = np.linalg.norm(np.ptp(knot_pts, axis=0))
    depths, noise_levels = (4, 5, 6, 7), (0.0, 0.04)
    reconstructions = {}
    t0 = time.perf_counter()
    for noise in noise_levels:
        p = knot_pts + noise * np.random.default_rng(9).standard_normal(knot_pts.shape)
        for depth in depths:
            m, _ = vr.reconstruct.poisson(p, knot_nrm, depth=depth)
            reconstructions[noise, depth] = (m.to_pyvista(),
                                             np.abs(knot_d(m.vertices)).mean() / diag * 100)
    precompute = time.perf_counter() - t0
    t0 = time.perf_counter()
    scene = vr.viz.plotter(vr.mesh.Mesh.from_pyvista(reconstructions[0.0, 5][0]),
                           window_size=(560, 420))
    build = time.perf_counter() - t0
    mesh_actor = list(scene.renderer.actors.values())[0]
    captions = []
    try:
        def show_poisson(key):
            surface, err = reconstructions[key]
            mesh_actor.mapper.dataset = surface
            scene.render()
            _png(scene.screenshot(return_img=True))
            captions.append(f"noise {key[0]:.2f}, depth {key[1]}: {surface.n_cells} triangles, "
                            f"mean error {err:.3f} % of the diagonal")

        keys = list(reconstructions)
        timing = _latency(show_poisson, keys, repeat=repeat)
        largest = max(s.n_cells for s, _ in reconstructions.values())
    finally:
        scene.close()
    return _row("09 Poisson depth slider: knot tube 6000 samples, depths 4-7 x 2 noise "
                "levels, 560x420", timing,
                {"slider values": len(keys),
                 "reconstructions precomputed (s)": round(precompute, 2),
                 "scene built once (s)": round(build, 2), "largest mesh (triangles)": largest})


def run(quick: bool = False) -> list[Row]:
    repeat = 2 if quick else 3
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    rows = [orbit_row(repeat), tf_editor_row(repeat), icp_row(repeat), poisson_row(repeat)]
    for r in rows:
        r.notes["load average"] = load
    return rows


if __name__ == "__main__":
    from benchmarks._harness import format_table

    print(format_table(run()))
