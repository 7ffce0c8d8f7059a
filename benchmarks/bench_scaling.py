"""How the cost of every public kernel grows with its input, against an anchor.

For each kernel, three input sizes spanning at least 8 x in the number of
input elements (pixels, voxels or points; :data:`KERNELS` lists them), ours and
an anchor on the same data:

* ``marching_squares``: ``sin(20 x) cos(20 y)`` on ``[-1, 1]^2`` at level 0.1,
  1024^2, 2048^2, 4096^2; anchor ``skimage.measure.find_contours``;
* ``marching_cubes`` (topological, normals on): the signed-distance sphere
  (``datasets.sphere``, radius 0.8) at 128^3, 256^3, 512^3 float32, level 0;
  anchor VTK Flying Edges (pyvista ``ImageData.contour(method="flying_edges")``,
  VTK's default SMP backend);
* ``dual_contouring``: the same sphere at 64^3, 128^3, 256^3; anchor our own
  ``marching_cubes`` on the same volume;
* ``trilinear``: 1M, 4M, 16M uniformly random points in a random 256^3 float32
  volume; anchor ``scipy.ndimage.map_coordinates(order=1)``;
* ``raycast`` composite: the Gaussian blob of ``bench_render`` at 64^3, 128^3,
  256^3, a 256 x 256 image, step 0.5 voxel; anchor VTK
  ``FixedPointVolumeRayCastMapper`` (pyvista, the same scene as ``bench_render``);
* ``icp`` point-to-plane: 50k, 200k, 800k points of ``datasets.scan_surface``
  and a copy turned 3 degrees and moved 0.02, noise 0.002, target normals
  (PCA, k = 16) given to both, correspondence distance 0.2, 20 iterations at
  most, tolerance 1e-9; anchor Open3D ``registration_icp``;
* ``fpfh`` + ``match_features`` + ``ransac``: views 0 and 1 of
  ``datasets.scan_views`` with 10k, 40k, 80k points each (normals PCA k = 20,
  towards the scanner), FPFH radius ``5 v`` and RANSAC threshold ``1.5 v``
  with ``v = 0.022 sqrt(10000 / n)`` so that a neighbourhood holds about the
  same number of points at every size; anchor Open3D (FPFH, RANSAC on feature
  matching, point-to-plane refinement, as in ``bench_registration``);
* ``poisson`` at depth 8 (``method="grid"``, the regular grid; the octree's own
  growth with the input is in ``bench_poisson_octree``): 50k, 200k, 800k points
  of ``datasets.sample_knot_tube`` with their normals; anchor Open3D
  ``create_from_point_cloud_poisson`` depth 8;
* ``power_crust`` and ``eigen_crust``: 2k, 8k, 32k points of
  ``datasets.sample_sphere`` moved radially by Gaussian noise of 0.1 % of the
  radius; anchor (the floor both are built on) ``scipy.spatial.Delaunay`` of
  the same points. Without the noise the samples are exactly cospherical
  (radii equal to 4e-16), the worst case of qhull's Delaunay: at 8k points
  ``Delaunay`` was about 50 x slower than on the moved points and
  ``power_crust`` about 13 x, and 32k points would pass the time limit.

Every (implementation, size) runs in a fresh subprocess: it first calls the
implementation on a small problem (numba compiles or loads its cache, imports
settle), then builds the input, records the resident set (``VmRSS``), resets
the peak (``/proc/self/clear_refs``) and calls the implementation once at the
full size; the peak memory reported is ``VmHWM`` after that call minus the
resident set before it, so the input (and an anchor's own copy of it, e.g. a
VTK grid or an Open3D cloud, made before the call) is not counted; output and
temporaries are. That first full-size call is the ``first`` column; the time
is the median of the calls after it (fewer at the largest sizes; at the
largest size of the five slowest kernels, ``icp`` to ``eigen_crust``, the time
is that first call alone, which keeps the topic near ten minutes). The growth
exponent is the least-squares slope of log time (or log peak memory) against
log input elements over the three sizes: 1 is linear in the input. ``--quick``
uses sizes 8 x to 64 x smaller. Ours and the anchor run one after the other,
not interleaved, so the machine's load may differ between them.

The rows' notes give, on the largest size of each kernel, both exponents for
ours and the anchor, and name the kernel when its time or memory grows faster
than its input (exponent above 1.15) or clearly faster than its anchor's
(by more than 0.15), with the reason.

Findings of the run of 2026-12-20 (exponents of time / peak memory, ours and
anchor; the table in ``RESULTS.md`` has the times):

* ``fpfh`` + ``match_features`` + ``ransac``: time 1.89 (2.88 between 40k and
  80k points) against Open3D's 1.39. The part that grows is
  ``match_features``: timed apart from 40k to 80k points, ``fpfh`` took 2.0 x,
  ``match_features`` 7.7 x, ``ransac`` 4.0 x. A k-d tree over 33-dimensional
  descriptors prunes little, so the nearest-neighbour matching tends to
  quadratic.
* ``icp`` point-to-plane: time 1.30 (Open3D 1.39), but ours stopped after 9
  iterations at 50k points and ran the full 20 at 200k and 800k; per
  iteration the exponent is 1.01, i.e. linear. Memory 0.97.
* ``eigen_crust``: time 1.34, near its floor ``scipy.spatial.Delaunay`` (1.41):
  qhull grows faster than linearly on these near-cospherical points.
  ``power_crust``: 0.96 (Delaunay 1.21 on the same points).
* ``poisson`` depth 8: time 0.80 against Open3D's 0.28, memory flat (0.03)
  at about 4.7 x Open3D's. Ours solves on the full regular ``2^depth`` grid:
  at 50k points its peak was 16, 86 and 651 MiB at depths 6, 7 and 8, about
  8 x per level (the box volume), where Open3D's adaptive octree stays near
  140 MiB at depth 8.
* ``dual_contouring``: time 0.43 against our ``marching_cubes``' 0.22, memory
  0.87 (a uint8 code per grid point); marching cubes skips empty words of its
  bit-packed rows, dual contouring visits every cell.
* Linear or below, as expected: ``trilinear`` 0.94 / 1.00 (scipy 1.27 / 1.00),
  ``marching_squares`` 0.36 / 0.81, ``marching_cubes`` 0.67 / 0.80 (VTK Flying
  Edges 0.97 / 0.78), ``raycast`` 0.29 (a ray takes ``n^(1/3)`` steps; VTK
  0.46).
* A floor under small problems: a call of a parallel kernel costs 15-25 ms
  on this shared 2-core machine whatever its size (``marching_squares`` on
  128^2: about 1 ms with ``NUMBA_NUM_THREADS=1``, 24 ms with 2; the OpenMP
  threading layer waits for its second thread), which flattens the fits over
  the smallest sizes; the exponent over the two largest sizes is given too.
"""

from __future__ import annotations

import gc
import json
import math
import os
import subprocess
import sys
import time
from dataclasses import dataclass

import numpy as np

from benchmarks._harness import Row, Timing, child_command, child_timing, count_in_child, counting

_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TIMEOUT = 300.0          # seconds per subprocess; past it the size is reported as failed
COUNTED_TIMEOUT = 7200.0  # the same under benchmarks.counted (callgrind runs ~50 x slower)
FASTER = 0.15            # exponent margin that counts as "clearly faster"


@dataclass(frozen=True)
class Kernel:
    """One public kernel of ``volvis_ref`` measured at three sizes."""

    name: str
    label: str                     # the problem, without its size
    anchor: str
    sizes: tuple[int, ...]         # the size parameter of the full run
    quick: tuple[int, ...]         # the size parameter of ``--quick``
    power: int                     # input elements = size ** power
    unit: str                      # what an input element is
    repeats: tuple[int, ...]       # timed calls after the first, per size
    why: str                       # why it grows as it does (named when it grows fast)

    def elements(self, size: int) -> int:
        return int(size) ** self.power

    def describe(self, size: int) -> str:
        if self.power == 1:
            return f"{size:,} {self.unit}"
        return f"{size}^{self.power} {self.unit}"


KERNELS: tuple[Kernel, ...] = (
    Kernel("marching_squares", "marching_squares, sin(20x)cos(20y) at 0.1",
           "skimage.measure.find_contours", (1024, 2048, 4096), (128, 256, 512), 2, "pixels",
           (3, 3, 2),
           "one pass over the cells, output proportional to the contour length "
           "(n^(1/2) of the pixels)"),
    Kernel("marching_cubes", "marching_cubes topological, sphere, level 0",
           "VTK Flying Edges (pyvista, default SMP backend)", (128, 256, 512), (32, 64, 128), 3,
           "voxels float32", (3, 2, 1),
           "one pass over the cells; the mesh grows as n^(2/3) of the voxels"),
    Kernel("dual_contouring", "dual_contouring, sphere, level 0",
           "volvis_ref marching_cubes (topological)", (64, 128, 256), (16, 32, 64), 3,
           "voxels float32", (3, 2, 1),
           "every cell is visited and a uint8 code stored per grid point, while "
           "marching_cubes skips empty 64-cube words of its bit-packed rows, so dual "
           "contouring is near linear in the voxels and its anchor sub-linear"),
    Kernel("trilinear", "trilinear, random points in a random 256^3 float32 volume",
           "scipy.ndimage.map_coordinates order=1", (1_000_000, 4_000_000, 16_000_000),
           (62_500, 250_000, 1_000_000), 1, "points", (3, 2, 1),
           "eight reads per point; memory is the (n,) float64 output"),
    Kernel("raycast", "raycast composite, Gaussian blob, 256x256 image, step 0.5 voxel",
           "VTK FixedPointVolumeRayCastMapper (pyvista)", (64, 128, 256), (32, 64, 128), 3,
           "voxels float32", (3, 2, 1),
           "a ray takes n^(1/3) steps of half a voxel through the volume, so the time "
           "grows as n^(1/3) of the voxels at a fixed image size"),
    Kernel("icp", "icp point_to_plane, scan_surface bunny-like, 3 deg start, 20 iterations max",
           "Open3D registration_icp", (50_000, 200_000, 800_000), (6_250, 25_000, 100_000), 1,
           "points", (2, 1, 0),
           "the iteration count is not fixed (the 1e-9 tolerance stops the smallest problem "
           "early, see iterations ours); per iteration the cost, a k-d tree query per "
           "point, grows about linearly (see the exponent per iteration)"),
    Kernel("fpfh_ransac", "fpfh + match_features + ransac, scan_views 0 -> 1, radius 5 v",
           "Open3D FPFH + RANSAC on feature matching", (10_000, 40_000, 80_000),
           (1_250, 5_000, 10_000), 1, "points per view", (1, 1, 0),
           "match_features: nearest neighbours in the 33-dimensional FPFH space, where a "
           "k-d tree prunes little (timed apart from 40k to 80k points: fpfh 2.0 x, "
           "match_features 7.7 x, ransac 4.0 x)"),
    Kernel("poisson", "poisson depth 8, sample_knot_tube",
           "Open3D create_from_point_cloud_poisson depth 8", (50_000, 200_000, 800_000),
           (6_250, 25_000, 100_000), 1, "points", (2, 1, 0),
           "ours solves on the full regular 2^depth grid, a fixed cost at depth 8 (its "
           "memory is flat and grows 8 x per depth level), so what grows is the "
           "per-point work (splatting, density estimate)"),
    Kernel("power_crust", "power_crust, sample_sphere", "scipy.spatial.Delaunay (the floor)",
           (2_000, 8_000, 32_000), (250, 1_000, 4_000), 1, "points", (2, 1, 0),
           "qhull Delaunay of the samples (superlinear on these near-cospherical points, "
           "as the anchor shows), then the poles, their power diagram (a second "
           "Delaunay) and a labelling of the power cells"),
    Kernel("eigen_crust", "eigen_crust, sample_sphere", "scipy.spatial.Delaunay (the floor)",
           (2_000, 8_000, 32_000), (250, 1_000, 4_000), 1, "points", (2, 1, 0),
           "qhull Delaunay of the samples (superlinear on these near-cospherical points, "
           "as the anchor shows) and a sparse eigenproblem over its poles"),
)

BY_NAME = {k.name: k for k in KERNELS}


def growth_exponent(sizes, values) -> float:
    """Least-squares slope of ``log(values)`` against ``log(sizes)``.

    Parameters
    ----------
    sizes : (n,) array_like of float
        Input sizes, positive, at least two distinct.
    values : (n,) array_like of float
        Measured costs (seconds, bytes), positive.

    Returns
    -------
    float
        ``p`` of the best fit ``values ~ c * sizes**p``; ``nan`` if a value is
        not positive or not finite (a failed or empty measurement).
    """
    x = np.asarray(sizes, dtype=np.float64)
    y = np.asarray(values, dtype=np.float64)
    if x.ndim != 1 or y.shape != x.shape:
        raise ValueError(f"sizes and values must be two 1-D arrays of the same length, got "
                         f"shapes {x.shape} and {y.shape}")
    if not np.all(np.isfinite(x)) or np.any(x <= 0):
        raise ValueError(f"sizes must be finite and positive, got {x.tolist()}")
    if np.unique(x).size < 2:
        raise ValueError(f"sizes must hold at least two distinct values, got {x.tolist()}")
    if not np.all(np.isfinite(y)) or np.any(y <= 0):
        return math.nan
    lx, ly = np.log(x), np.log(y)
    lx0 = lx - lx.mean()
    return float(np.dot(lx0, ly - ly.mean()) / np.dot(lx0, lx0))


def span(kernel: Kernel, *, quick: bool = False) -> float:
    """Largest over smallest number of input elements among ``kernel``'s sizes."""
    sizes = kernel.quick if quick else kernel.sizes
    counts = [kernel.elements(s) for s in sizes]
    return max(counts) / min(counts)


# ---------------------------------------------------------------- problems


def _image(n: int) -> np.ndarray:
    x = np.linspace(-1.0, 1.0, n)
    return np.sin(20 * x)[:, None] * np.cos(20 * x)[None, :]


def _sphere(n: int) -> np.ndarray:
    import volvis_ref as vr

    return np.ascontiguousarray(vr.datasets.sphere(shape=(n,) * 3).values.copy())


def _icp_problem(n: int):
    from volvis_ref import datasets
    from volvis_ref.reconstruct import estimate_normals
    from volvis_ref.registration import apply_transform, rotation_about

    src = datasets.scan_surface("bunny-like", n, rng=1)
    truth = rotation_about([0.3, 1.0, -0.2], 3.0, translation=[0.02, 0.0, 0.0])
    dst = apply_transform(truth, src) + np.random.default_rng(2).normal(0.0, 0.002, src.shape)
    return src, dst, estimate_normals(dst, k=16)


def _global_problem(n: int):
    from benchmarks.bench_registration import _towards_scanner
    from volvis_ref import datasets
    from volvis_ref.reconstruct import estimate_normals

    views = datasets.scan_views(n_views=6, points_per_view=n, noise=0.002, rng=100)
    (a, _), (b, _) = views[0], views[1]
    na = _towards_scanner(a, estimate_normals(a, k=20))
    nb = _towards_scanner(b, estimate_normals(b, k=20))
    return a, na, b, nb, 0.022 * math.sqrt(10_000 / n)


def _callable(kernel: str, impl: str, size: int):
    """``(fn, close)``: the call to time on a problem of ``size``, built here
    (input and any copy the implementation keeps, outside the timed call), and
    what releases it."""
    close = lambda: None                                   # noqa: E731
    if kernel == "marching_squares":
        image = _image(size)
        if impl == "ours":
            from volvis_ref.contour import marching_squares

            return (lambda: marching_squares(image, 0.1)), close
        from skimage import measure

        return (lambda: measure.find_contours(image, 0.1)), close
    if kernel in ("marching_cubes", "dual_contouring"):
        vol = _sphere(size)
        from volvis_ref.contour import dual_contouring, marching_cubes

        if kernel == "dual_contouring" and impl == "ours":
            return (lambda: dual_contouring(vol, 0.0)), close
        if kernel == "dual_contouring" or impl == "ours":
            return (lambda: marching_cubes(vol, 0.0)), close
        from benchmarks.bench_contour3d import _flying_edges_grid

        grid = _flying_edges_grid(vol)
        del vol
        return (lambda: grid.contour([0.0], scalars="f", method="flying_edges")), close
    if kernel == "trilinear":
        from benchmarks.bench_interpolate import _data

        vol, points = _data((256, 256, 256), size)
        if impl == "ours":
            from volvis_ref.interpolate import trilinear

            return (lambda: trilinear(vol, points)), close
        from scipy.ndimage import map_coordinates

        coords = np.ascontiguousarray(points.T)
        del points
        return (lambda: map_coordinates(vol, coords, order=1)), close
    if kernel == "raycast":
        from benchmarks.bench_render import _blob, _VTKScene
        from volvis_ref.render import Camera, raycast

        vol, spacing, origin, tf = _blob(size)
        centre = origin + (np.array(vol.shape) - 1) * spacing / 2
        camera = Camera(centre + np.array([1.2, -2.5, 1.5]) * 1.2, centre, (1.0, 0.0, 0.0),
                        view_angle=30.0, image_size=(256, 256))
        if impl == "ours":
            return (lambda: raycast(vol, camera, transfer_function=tf, mode="composite",
                                    step=0.5, spacing=spacing, origin=origin,
                                    background=(0.0, 0.0, 0.0, 1.0))), close
        scene = _VTKScene(vol, spacing, origin, tf, camera, mode="composite",
                          step=0.5 * float(spacing.min()))
        return scene.render, scene.close
    if kernel == "icp":
        src, dst, normals = _icp_problem(size)
        if impl == "ours":
            from volvis_ref.registration import icp

            return (lambda: icp(src, dst, method="point_to_plane", max_iterations=20,
                                tolerance=1e-9, max_distance=0.2,
                                target_normals=normals)), close
        from benchmarks.bench_registration import _open3d, _pcd

        o3d = _open3d()
        reg = o3d.pipelines.registration
        ps, pd = _pcd(o3d, src), _pcd(o3d, dst, normals)
        criteria = reg.ICPConvergenceCriteria(relative_fitness=1e-9, relative_rmse=1e-9,
                                              max_iteration=20)
        return (lambda: reg.registration_icp(ps, pd, 0.2, np.eye(4),
                                             reg.TransformationEstimationPointToPlane(),
                                             criteria)), close
    if kernel == "fpfh_ransac":
        a, na, b, nb, voxel = _global_problem(size)
        if impl == "ours":
            from volvis_ref.registration import fpfh, match_features, ransac

            def ours():
                fa = fpfh(a, na, radius=5 * voxel, max_nn=100)
                fb = fpfh(b, nb, radius=5 * voxel, max_nn=100)
                corr = match_features(fa, fb, mutual=True)
                return ransac(a, b, corr, threshold=1.5 * voxel, rng=0, target_normals=nb)
            return ours, close
        import benchmarks.bench_registration as br
        from benchmarks.bench_registration import _open3d, _open3d_global

        o3d = _open3d()

        def theirs():
            saved, br.VOXEL = br.VOXEL, voxel      # _open3d_global reads the module's voxel
            try:
                return _open3d_global(o3d, (a, na, b, nb, None, 0))
            finally:
                br.VOXEL = saved
        return theirs, close
    if kernel == "poisson":
        import volvis_ref as vr

        points, normals, _ = vr.datasets.sample_knot_tube(size, tube_radius=0.4, rng=0)
        depth = 8 if size in BY_NAME["poisson"].sizes else 6
        if impl == "ours":
            return (lambda: vr.reconstruct.poisson(points, normals, depth=depth,
                                                   method="grid")), close
        from benchmarks.bench_registration import _open3d, _pcd

        o3d = _open3d()
        pcd = _pcd(o3d, points, normals)
        return (lambda: o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(
            pcd, depth=depth)), close
    if kernel in ("power_crust", "eigen_crust"):
        import volvis_ref as vr

        points = vr.datasets.sample_sphere(size, rng=1)[0]
        # exactly cospherical samples are qhull's worst case (see the docstring)
        points = points * (1.0 + np.random.default_rng(3).normal(0.0, 1e-3, (size, 1)))
        if impl == "ours":
            fn = getattr(vr.reconstruct, kernel)
            return (lambda: fn(points)), close
        from scipy.spatial import Delaunay

        return (lambda: Delaunay(points)), close
    raise ValueError(f"kernel must be one of {sorted(BY_NAME)}, got {kernel!r}")


# ---------------------------------------------------------------- measurement


def _status(field: str) -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1]) * 1024
    raise RuntimeError(f"no {field} in /proc/self/status")


def _trim() -> None:
    """Hand the C heap's free pages back to the system (glibc), so that the
    peak of the call is not hidden by memory a warm-up freed."""
    import ctypes

    try:
        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):
        pass


def measure(kernel: str, impl: str, size: int, repeat: int, warm: int) -> dict:
    """Run in a fresh process: warm up at ``warm``, then time and measure one
    implementation at ``size``. Returns seconds of the first call and of
    ``repeat`` more, and the peak resident-set growth of the first call."""
    import warnings

    warnings.simplefilter("ignore")          # Open3D's TBB vs numba's, in this child only
    fn, close = _callable(kernel, impl, warm)
    fn()
    close()
    del fn, close
    fn, close = _callable(kernel, impl, size)
    gc.collect()
    _trim()
    base = _status("VmRSS")
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")                     # VmHWM := VmRSS
        reset = True
    except OSError:
        reset = False
    t0 = time.perf_counter()
    out = fn()
    first = time.perf_counter() - t0
    peak = _status("VmHWM") - base
    iterations = getattr(out, "iterations", None)
    del out
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        runs.append(time.perf_counter() - t0)
    instructions = count_in_child(fn)
    close()
    return {"first": first, "runs": runs, "peak": peak, "peak_reset": reset,
            "iterations": None if iterations is None else int(iterations),
            "instructions": instructions}


_CHILD = ("import json, sys; from benchmarks.bench_scaling import measure; "
          "print(json.dumps(measure(sys.argv[1], sys.argv[2], int(sys.argv[3]), "
          "int(sys.argv[4]), int(sys.argv[5]))))")


def _run_child(kernel: Kernel, impl: str, size: int, repeat: int, warm: int) -> dict:
    timeout = COUNTED_TIMEOUT if counting() else TIMEOUT
    env = dict(os.environ)
    env.setdefault("MPLBACKEND", "Agg")
    env.setdefault("PYVISTA_OFF_SCREEN", "true")
    try:
        out = subprocess.run(child_command([sys.executable, "-c", _CHILD, kernel.name, impl,
                                            str(size), str(repeat), str(warm)]),
                             capture_output=True, text=True,
                             timeout=timeout, env=env, cwd=_ROOT)
    except subprocess.TimeoutExpired:
        return {"error": f"timed out after {timeout:g} s"}
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
    if out.returncode != 0 or not lines:
        tail = (out.stderr.strip().splitlines() or ["no output"])[-1][:200]
        return {"error": f"exit {out.returncode}: {tail}"}
    return json.loads(lines[-1])


def _timing(m: dict) -> Timing:
    if "error" in m:
        return Timing(first=math.nan, median=math.nan, runs=())
    return child_timing(m["first"], tuple(m["runs"]), m.get("instructions"))


def _mib(m: dict) -> str:
    return "failed" if "error" in m else f"{m['peak'] / 2**20:.1f}"


def _exp(x: float) -> str:
    return "n/a" if math.isnan(x) else f"{x:.2f}"


def verdict(kernel: Kernel, exponents: dict) -> str:
    """Which of ``kernel``'s costs grow faster than its input or its anchor's.

    ``exponents`` holds ``time ours``, ``time anchor``, ``memory ours`` and
    ``memory anchor``. Returns "" when neither the time nor the memory of ours
    grows faster than ``1 + FASTER`` or than the anchor's plus ``FASTER``.
    """
    fast = []
    for what in ("time", "memory"):
        ours, theirs = exponents[f"{what} ours"], exponents[f"{what} anchor"]
        if math.isnan(ours):
            continue
        if ours > 1.0 + FASTER:
            fast.append(f"{what} (exponent {ours:.2f} > 1)")
        elif not math.isnan(theirs) and ours > theirs + FASTER:
            fast.append(f"{what} (exponent {ours:.2f} > anchor's {theirs:.2f})")
    return "" if not fast else f"{' and '.join(fast)}: {kernel.why}"


def run(quick: bool = False) -> list[Row]:
    rows = []
    for kernel in KERNELS:
        sizes = kernel.quick if quick else kernel.sizes
        warm = kernel.quick[0]
        measured = []
        # Counted: no timed calls, and no anchor (its count only shows that counts repeat,
        # which the other topics' anchors show; under callgrind it would double the hour).
        repeats = [0] * len(sizes) if counting() else kernel.repeats
        for size, repeat in zip(sizes, repeats):
            ours = _run_child(kernel, "ours", size, repeat, warm)
            theirs = ({"error": "the anchor is not run while counting"} if counting()
                      else _run_child(kernel, "anchor", size, repeat, warm))
            measured.append((size, ours, theirs))
            print(f"[scaling] {kernel.name} {size}: ours {_timing(ours).median:.4f} s, "
                  f"anchor {_timing(theirs).median:.4f} s", file=sys.stderr, flush=True)
        counts = [kernel.elements(s) for s, _, _ in measured]

        def fit(side, what):
            ms = [row[1 + side] for row in measured]
            vals = [_timing(m).median if what == "time" else m.get("peak", math.nan)
                    for m in ms]
            return growth_exponent(counts, vals)

        def top_two(side):                  # less swayed by a fixed cost per call
            return growth_exponent(counts[1:], [_timing(row[1 + side]).median
                                                for row in measured[1:]])

        exponents = {"time ours": fit(0, "time"), "time anchor": fit(1, "time"),
                     "memory ours": fit(0, "memory"), "memory anchor": fit(1, "memory")}
        for i, (size, ours, theirs) in enumerate(measured):
            notes = {"input": f"{kernel.elements(size):,} {kernel.unit.split()[0]}",
                     "peak MiB ours/anchor": f"{_mib(ours)}/{_mib(theirs)}",
                     "timed runs": len(_timing(ours).runs)}
            if ours.get("iterations") is not None:
                notes["iterations ours"] = ours["iterations"]
            for name, m in (("ours", ours), ("anchor", theirs)):
                if "error" in m:
                    notes[f"{name} FAILED"] = m["error"]
                elif not m["peak_reset"]:
                    notes[f"{name} peak"] = "VmHWM not reset: the peak since the start"
            if i == len(measured) - 1:
                notes.update({
                    "time exponent ours/anchor": f"{_exp(exponents['time ours'])}/"
                                                 f"{_exp(exponents['time anchor'])}",
                    "memory exponent ours/anchor": f"{_exp(exponents['memory ours'])}/"
                                                   f"{_exp(exponents['memory anchor'])}",
                    "time exponent of the two largest ours/anchor":
                        f"{_exp(top_two(0))}/{_exp(top_two(1))}"})
                its = [row[1].get("iterations") for row in measured]
                if kernel.name == "icp" and all(isinstance(x, int) and x > 0 for x in its):
                    per = [_timing(row[1]).median / x for row, x in zip(measured, its)]
                    notes["time exponent per iteration ours"] = _exp(
                        growth_exponent(counts, per))
                why = verdict(kernel, exponents)
                notes["grows faster than input"] = why or "no"
            rows.append(Row("scaling", f"{kernel.label}, {kernel.describe(size)}", kernel.anchor,
                            _timing(ours), _timing(theirs), notes=notes))
    return rows


if __name__ == "__main__":
    from benchmarks._harness import format_table

    print(format_table(run()))
