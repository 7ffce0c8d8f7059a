"""Screened Poisson at scan scale: the octree method against Open3D, depths 8 to 11.

200,000 points of ``volvis_ref.datasets.sample_knot_tube`` (radius 0.4) with
their exact normals; ``vr.reconstruct.poisson(points, normals, depth=d)``
(``method="octree"``, the default) against
``open3d.geometry.TriangleMesh.create_from_point_cloud_poisson(pcd, depth=d)``.

Each (implementation, depth) runs in a fresh subprocess: a warm-up call on a
small cloud (numba's cache, Open3D's thread pool), then one timed call at full
size. Peak memory is ``VmHWM`` of that call minus ``VmRSS`` before it (the
high-water mark reset through ``/proc/self/clear_refs``), the input cloud
included in neither. Quality: the mean distance of the mesh's vertices to the
analytic tube, in percent of the bounding-box diagonal.

Targets (the scan-scale issue): at depth 10, peak memory <= 1.5 GB and time
<= 1.0x Open3D's; depth 11 completes; mean distance <= 1.5x Open3D's at every
depth.

Both octrees adapt to the sampling density (``samples_per_node`` 1.5, both
defaults): on 200,000 points they stop refining at depth 9, so depths 10 and
11 give depth 9's mesh. The rows "refined" lower ``samples_per_node`` to 0.2
for ours so that depth 10 is really solved and extracted (Open3D beside it at
its defaults). The rows "growth" are the cost against the input size: depth 8
at 50k, 200k and 800k points, with the growth exponents (least-squares slope
of log time and log peak memory against log points).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import numpy as np

from benchmarks._harness import Row, Timing, child_command, child_timing, count_in_child

N_POINTS = 200_000
DEPTHS = (8, 9, 10, 11)
TIMEOUT = 1800.0
_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def measure(impl: str, depth: int, n: int, samples_per_node: float = 1.5) -> dict:
    """In a fresh process: warm up, then one timed call (see the module docstring)."""
    import warnings

    import volvis_ref as vr
    from benchmarks.bench_scaling import _status, _trim

    warnings.simplefilter("ignore")
    points, normals, distance = vr.datasets.sample_knot_tube(n, tube_radius=0.4, rng=0)
    diag = float(np.linalg.norm(np.ptp(points, axis=0)))
    small = vr.datasets.sample_knot_tube(3000, tube_radius=0.4, rng=1)
    if impl == "ours":
        vr.reconstruct.poisson(small[0], small[1], depth=9)

        def call():
            mesh, _ = vr.reconstruct.poisson(points, normals, depth=depth,
                                             samples_per_node=samples_per_node)
            return mesh.vertices, mesh
    else:
        import open3d as o3d

        o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)

        def cloud(p, q):
            pcd = o3d.geometry.PointCloud()
            pcd.points = o3d.utility.Vector3dVector(p)
            pcd.normals = o3d.utility.Vector3dVector(q)
            return pcd

        o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(cloud(small[0], small[1]),
                                                                 depth=7)
        pcd = cloud(points, normals)

        def call():
            mesh, _ = o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(pcd, depth=depth)
            return np.asarray(mesh.vertices), None
    _trim()
    base = _status("VmRSS")
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")
    t0 = time.perf_counter()
    vertices, mesh = call()
    seconds = time.perf_counter() - t0
    peak = _status("VmHWM") - base
    err = float(np.abs(distance(vertices)).mean()) / diag * 100
    out = {"seconds": seconds, "peak": peak, "error": err, "vertices": int(len(vertices)),
           "instructions": count_in_child(call)}
    if mesh is not None:
        out.update(closed=bool(mesh.is_watertight()), euler=int(mesh.euler_characteristic()))
    return out


_CHILD = ("import json, sys; from benchmarks.bench_poisson_octree import measure; "
          "print(json.dumps(measure(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), "
          "float(sys.argv[4]))))")


def _child(impl: str, depth: int, n: int, samples_per_node: float = 1.5) -> dict:
    env = dict(os.environ, MPLBACKEND="Agg")
    try:
        out = subprocess.run(child_command([sys.executable, "-c", _CHILD, impl, str(depth),
                                            str(n), str(samples_per_node)]),
                             capture_output=True, text=True, timeout=TIMEOUT, env=env, cwd=_ROOT)
    except subprocess.TimeoutExpired:
        return {"error_message": f"timed out after {TIMEOUT:g} s"}
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
    if out.returncode != 0 or not lines:
        tail = (out.stderr or out.stdout).strip().splitlines()[-1:] or ["no output"]
        return {"error_message": f"exit {out.returncode}: {tail[0][:200]}"}
    return json.loads(lines[-1])


def _timing(m: dict) -> Timing:
    s = m.get("seconds", float("nan"))
    return child_timing(s, (s,), m.get("instructions"))


def _notes(ours: dict, theirs: dict) -> dict:
    notes = {}
    for name, m in (("ours", ours), ("Open3D", theirs)):
        if "error_message" in m:
            notes[f"{name} failed"] = m["error_message"]
            continue
        notes[f"{name} peak GB"] = round(m["peak"] / 1e9, 3)
        notes[f"{name} mean error % diag"] = round(m["error"], 5)
        notes[f"{name} vertices"] = m["vertices"]
    if "closed" in ours:
        notes["ours closed"] = ours["closed"]
        notes["ours Euler"] = ours["euler"]
    if "error" in ours and "error" in theirs:
        notes["error ratio (target <= 1.5)"] = round(ours["error"] / theirs["error"], 3)
    return notes


def _slope(sizes, values) -> float:
    return float(np.polyfit(np.log(sizes), np.log(values), 1)[0])


def run(quick: bool = False) -> list[Row]:
    from benchmarks._harness import open3d

    n = 20_000 if quick else N_POINTS
    depths = (7, 8) if quick else DEPTHS
    have_o3d = open3d("poisson_octree", "Open3D Poisson") is not None

    def anchor(depth, size):
        return _child("open3d", depth, size) if have_o3d else {"error_message": "no open3d"}

    rows = []
    for depth in depths:
        ours = _child("ours", depth, n)
        theirs = anchor(depth, n)
        notes = _notes(ours, theirs)
        if depth == 10 and "peak" in ours:
            notes["peak within 1.5 GB"] = ours["peak"] <= 1.5e9
        rows.append(Row("poisson_octree",
                        f"Poisson octree, trefoil tube, {n:,} points, depth {depth}",
                        f"Open3D create_from_point_cloud_poisson depth {depth}",
                        _timing(ours), _timing(theirs),
                        target=1.0 if depth == 10 else None, notes=notes))
        if depth == 10:
            forced = _child("ours", depth, n, samples_per_node=0.2)
            notes = _notes(forced, theirs)
            rows.append(Row("poisson_octree",
                            f"Poisson octree refined, samples_per_node 0.2, {n:,} points, "
                            f"depth {depth}",
                            f"Open3D create_from_point_cloud_poisson depth {depth}",
                            _timing(forced), _timing(theirs), notes=notes))
    sizes = (5_000, 10_000, 20_000) if quick else (50_000, 200_000, 800_000)
    grown = [(size, _child("ours", 8, size), anchor(8, size)) for size in sizes]
    for i, (size, ours, theirs) in enumerate(grown):
        notes = _notes(ours, theirs)
        if i == len(grown) - 1 and all("seconds" in o and "seconds" in t for _, o, t in grown):
            for what, key in (("time", "seconds"), ("memory", "peak")):
                a = _slope(sizes, [o[key] for _, o, _ in grown])
                b = _slope(sizes, [t[key] for _, _, t in grown])
                notes[f"{what} exponent ours/anchor"] = f"{a:.2f}/{b:.2f}"
        rows.append(Row("poisson_octree",
                        f"Poisson octree growth, trefoil tube, {size:,} points, depth 8",
                        "Open3D create_from_point_cloud_poisson depth 8",
                        _timing(ours), _timing(theirs), notes=notes))
    return rows


if __name__ == "__main__":
    from benchmarks._harness import format_table

    print(format_table(run(quick="--quick" in sys.argv)))
