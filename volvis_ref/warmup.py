"""Compile the kernels the lessons use once, ahead of time: ``python -m volvis_ref.warmup``.

volvis_ref's numba kernels are compiled on their first call and cached on
disk (see ``_jit.py``), so only the first call in a new environment is slow:
compiling a topic's kernels takes from seconds to about a minute, the
marching-cubes kernels (one set per dtype) the longest. ``make install``
runs this module after installing volvis, so that a student's first lesson,
and every one after it, starts at full speed.

Each topic calls its public functions on tiny inputs, in the dtypes the
datasets produce (float32 volumes, float64 images and points). The topics
run in ``--jobs`` processes at once (numba compiles on one core). A kernel
missed here is not an error: it is compiled on its first call, as without a
warm-up.

``--cache-dir DIR`` writes the compiled kernels into ``DIR`` instead: an
image (JupyterHub, Binder) fills it once at build time, makes it read-only
and sets ``NUMBA_CACHE_DIR=DIR`` for every user, whose processes then load
the kernels instead of compiling them (see ``_jit.py``).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time

import numpy as np

__all__ = ["TOPICS", "warm", "main"]


def _grids():
    import volvis_ref as vr

    g = vr.grids
    probe = np.random.default_rng(0).random((20, 2)) * 2.0
    uniform = g.UniformGrid((5, 5), spacing=0.5)  # 2D, as in lesson 01
    scattered = g.ScatteredPoints(uniform.points)
    for grid in (uniform, g.RectilinearGrid(uniform.axes),
                 g.StructuredGrid(uniform.points.reshape(5, 5, 2)),
                 g.UnstructuredGrid(uniform.points, uniform.cells, uniform.cell_type),
                 scattered.triangulate()):
        grid.locate(probe)
    scattered.nearest(probe)
    g.UniformGrid((5, 5, 5), spacing=0.5).locate(np.full((3, 3), 1.2))


def _marching_cubes():
    import volvis_ref as vr

    for dtype in (np.float32, np.float64):
        ball = vr.datasets.sphere(shape=(10, 11, 12), dtype=dtype)
        for method in ("lorensen", "asymptotic", "topological"):
            vr.contour.marching_cubes(ball.values, 0.0, method=method, spacing=ball.spacing,
                                      origin=ball.origin)
    # a Fortran-ordered volume (nibabel's arrays) writes through reversed-column views
    vr.contour.marching_cubes(np.asfortranarray(ball.values), 0.0)
    # lesson 04 counts the holes of open surfaces (a ball cut by the box)
    cut = vr.datasets.sphere(shape=(10, 11, 12), radius=1.2)
    vr.contour.marching_cubes(cut.values, 0.0).boundary_loops()


def _other_contouring():
    import volvis_ref as vr

    for dtype in (np.float32, np.float64):
        ball = vr.datasets.sphere(shape=(10, 11, 12), dtype=dtype)
        geometry = dict(spacing=ball.spacing, origin=ball.origin)
        vr.contour.surface_nets(ball.values, 0.0, **geometry)
        vr.contour.dual_contouring(ball.values, 0.0, **geometry)
        vr.contour.dual_contouring(ball.values, 0.0, return_quads=True)
        vr.contour.octree_dual_contouring(ball.values, 0.0, **geometry)
        image = vr.datasets.topography(shape=(12, 13), dtype=dtype)
        vr.contour.marching_squares(image.values, 0.5, spacing=image.spacing,
                                    origin=image.origin)
        vr.contour.marching_squares(image.values, [0.3, 0.6])
        vr.contour.dual_contouring(image.values, 0.5, spacing=image.spacing, origin=image.origin)
        # lesson 05 contours uint8 masks; lesson 03 passes the 2D gradient
        vr.contour.dual_contouring((ball.values < 0).astype(np.uint8), 0.5)
        gi, gj = np.gradient(image.values.astype(np.float64))
        vr.contour.dual_contouring(image.values.astype(np.float64), 0.5,
                                   gradient=np.stack([gi, gj], axis=-1))
    # lesson 05's exact normals: a gradient function, and a gradient array; its smoothed
    # surface nets, and the distances it measures its meshes by
    vr.contour.dual_contouring(ball.values, 0.0, gradient=lambda q: -q, **geometry)
    vr.contour.octree_dual_contouring(ball.values, 0.0, gradient=lambda q: -q, **geometry)
    nets = vr.contour.surface_nets(ball.values, 0.0, smooth=1, **geometry)
    # lesson 05's QEF vertex and a cell's crossings (its check cells grade against them)
    vr.contour.qef_vertex(np.eye(3) + 0.5, np.eye(3))
    vr.contour.edge_crossings(np.linspace(-1.0, 1.0, 8).reshape(2, 2, 2), 0.1)
    nets.distance(nets.vertices[:5] * 1.1)
    nets.hausdorff(vr.contour.surface_nets(ball.values, 0.0, **geometry))
    vr.contour.dual_contouring(ball.values, 0.0, gradient=np.stack(np.gradient(ball.values), -1))
    vr.contour.marching_cubes(ball.values, 0.0).n_components()


def _interpolate():
    import volvis_ref as vr

    rng = np.random.default_rng(0)
    for dtype in (np.float32, np.float64):
        vol = vr.datasets.marschner_lobb(shape=(9, 9, 9), dtype=dtype)
        geometry = dict(spacing=vol.spacing, origin=vol.origin)
        points = vol.origin + rng.random((50, 3)) * 8 * vol.spacing
        vr.interpolate.trilinear(vol.values, points, **geometry)
        vr.interpolate.nearest(vol.values, points, **geometry)
        vr.interpolate.cubic(vol.values, points, **geometry)
        vr.interpolate.cubic(vol.values, points, kind="bspline", **geometry)
        vr.interpolate.gradient(vol.values, points=points, **geometry)
        vr.interpolate.gradient(vol.values, **geometry)
    # lesson 02 also works in 1D and 2D, and on scattered samples (float64)
    line = np.sin(np.linspace(0.0, 3.0, 9))
    q1 = rng.random((20, 1)) * 8
    image = rng.random((6, 7))
    q2 = rng.random((20, 2)) * 5
    for values, q in ((line, q1), (image, q2)):
        vr.interpolate.nearest(values, q)
        vr.interpolate.cubic(values, q)
    vr.interpolate.linear(line, q1)
    vr.interpolate.bilinear(image, q2)
    vr.interpolate.idw(rng.random(30), rng.random((10, 2)), samples=rng.random((30, 2)))


def _render():
    import volvis_ref as vr
    from volvis_ref import render as R

    ct = vr.datasets.phantom(shape=(16, 16, 16))
    camera = R.Camera((40.0, 30.0, 20.0), (8.0, 8.0, 8.0), (0.0, 0.0, 1.0), image_size=(16, 16))
    tf = R.TransferFunction1D([0.0, 0.5, 1.0], [(0, 0, 0), (1, 0.5, 0), (1, 1, 1)],
                              [0.0, 0.3, 0.8])
    for mode in R.MODES:
        if mode in ("composite", "composite_back_to_front"):
            R.raycast(ct.values, camera, transfer_function=tf, mode=mode)
        elif mode == "first_hit":
            R.raycast(ct.values, camera, mode=mode, level=0.5)
        else:
            R.raycast(ct.values, camera, mode=mode)
    R.raycast(ct.values, camera, transfer_function=tf, shading=R.Shading(), jitter=True, rng=0)
    R.render_slices(ct.values, camera, transfer_function=tf)
    R.texture_slices(ct.values, camera, transfer_function=tf)
    R.splat(ct.values, camera, transfer_function=tf)
    parallel = R.Camera((40.0, 30.0, 20.0), (8.0, 8.0, 8.0), (0.0, 0.0, 1.0),
                        projection="parallel", parallel_scale=12.0, image_size=(16, 16))
    R.shear_warp(ct.values, parallel, transfer_function=tf)
    # lesson 06 casts rays through float64 volumes and intersects them with the box itself
    R.raycast(ct.values.astype(np.float64), camera, transfer_function=tf)
    R.intersect_box(np.zeros((4, 3)), np.ones((4, 3)), np.full(3, 1.0), np.full(3, 2.0))
    R.slice_volume(ct.values, axis=0, index=8)
    R.histogram(ct.values)
    R.joint_histogram(ct.values)
    # lesson 07's transfer-function editor previews through the progressive renderer
    R.ProgressiveRenderer(ct.values, preview_scale=2, transfer_function=tf).preview(camera)


def _sphere_samples(vr):
    points, _ = vr.datasets.sample_sphere(300)
    normals = vr.reconstruct.estimate_normals(points, k=10)
    return points, vr.reconstruct.orient_normals(points, normals, k=10)


def _registration():
    import volvis_ref as vr

    reg = vr.registration
    points, normals = _sphere_samples(vr)
    moved = reg.apply_transform(reg.rotation_about((0.0, 0.0, 1.0), 3.0), points)
    reg.icp(moved, points)
    reg.icp(moved, points, max_distance=0.5)  # the fused point-to-point pass
    reg.icp(moved, points, method="point_to_plane", target_normals=normals)
    reg.feature_points(points, normals, radii=(0.3, 0.5))
    pairs = reg.match_features(reg.fpfh(moved, normals, radius=0.5),
                               reg.fpfh(points, normals, radius=0.5))
    reg.ransac(moved, points, pairs, threshold=0.05, max_iterations=200, rng=0)


def _reconstruction():
    import volvis_ref as vr

    points, normals = _sphere_samples(vr)
    vr.reconstruct.poisson(points, normals, depth=4, method="grid")
    # depth 6: levels big enough for the parallel multigrid kernels (lesson 09)
    vr.reconstruct.poisson(points, normals, depth=6, method="grid", max_cycles=1)
    queries = points[:5] * 1.1
    vr.reconstruct.mls_implicit(points, normals, queries, h=0.3)
    vr.reconstruct.mls_project(points, normals, queries, h=0.3)
    vr.reconstruct.mls_surface(points, normals, h=0.3, resolution=12)
    # the octree's band kernels: a dense level of depth 3 and two bands under it
    from volvis_ref.reconstruct import _octree_poisson as octree

    area = np.full(len(points), 4.0 * np.pi / len(points))
    levels, origin, level, _ = octree.octree_indicator(
        points, normals, area, depth=5, dense_depth=3, scale=1.1, screening=4.0,
        samples_per_node=0.05, max_cycles=2, tol=1e-2)
    vertices, _ = octree.extract(levels, origin, level)
    octree.densities(levels, origin, points, area, 0.05, vertices)
    vr.reconstruct.power_crust(points)


#: Topics, the most expensive to compile first, so that two jobs finish close together.
TOPICS = {
    "marching cubes": _marching_cubes,
    "reconstruction": _reconstruction,
    "other contouring": _other_contouring,
    "render": _render,
    "interpolate": _interpolate,
    "grids": _grids,
    "registration": _registration,
}


def warm(topic: str) -> float:
    """Run one topic's calls; returns the seconds it took."""
    if topic not in TOPICS:
        raise ValueError(f"topic must be one of {sorted(TOPICS)}, got {topic!r}")
    t0 = time.perf_counter()
    TOPICS[topic]()
    return time.perf_counter() - t0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m volvis_ref.warmup", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--jobs", type=int, default=2,
                        help="topics compiled at once, in separate processes (default 2)")
    parser.add_argument("--topic", choices=sorted(TOPICS), help="warm only this topic, here")
    parser.add_argument("--cache-dir", metavar="DIR",
                        help="write the compiled kernels into DIR (created if needed) instead "
                             "of next to the sources: a cache shared read-only by every user "
                             "whose environment sets NUMBA_CACHE_DIR=DIR (a JupyterHub or "
                             "Binder image)")
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error(f"--jobs must be >= 1, got {args.jobs}")
    if args.cache_dir:
        import os

        import numba

        path = os.path.abspath(args.cache_dir)
        try:
            os.makedirs(path, exist_ok=True)
        except OSError as exc:
            parser.error(f"--cache-dir {args.cache_dir!r} cannot be created: {exc}")
        if not os.access(path, os.W_OK):
            parser.error(f"--cache-dir {args.cache_dir!r} is not writable")
        os.environ["NUMBA_CACHE_DIR"] = path   # the topic processes inherit it
        numba.config.CACHE_DIR = path          # and this one, if numba is loaded already
    if args.topic:
        print(f"  {args.topic:<34} {warm(args.topic):6.1f} s", flush=True)
        return 0
    print("Compiling volvis_ref's kernels once (cached on disk for every later run):",
          flush=True)
    t0 = time.perf_counter()
    pending = list(TOPICS)
    running = []
    failed = []
    while pending or running:
        while pending and len(running) < args.jobs:
            topic = pending.pop(0)
            running.append((topic, subprocess.Popen(
                [sys.executable, "-m", "volvis_ref.warmup", "--topic", topic])))
        time.sleep(0.1)
        for item in list(running):
            if item[1].poll() is not None:
                running.remove(item)
                if item[1].returncode:
                    failed.append(item[0])
    print(f"  done in {time.perf_counter() - t0:.1f} s", flush=True)
    if failed:
        print(f"  warm-up failed for: {', '.join(failed)} (those kernels compile on first use)",
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
