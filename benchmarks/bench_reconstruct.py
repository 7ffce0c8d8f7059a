"""Screened Poisson reconstruction against Open3D on a trefoil-knot tube.

50,000 points with exact outward normals on the tube of
``volvis_ref.datasets.sample_knot_tube`` (radius 0.4), depth 8 for both:
``volvis_ref.reconstruct.poisson(points, normals, depth=8)`` and
``open3d.geometry.TriangleMesh.create_from_point_cloud_poisson(pcd, depth=8)``.
Accuracy: the mean distance of each mesh's vertices to the analytic tube
surface, as a percentage of the bounding-box diagonal of the samples.
Acceptance: at most 1.0 x Open3D's time with a mean error at most 1.5 x
Open3D's. Without an importable ``open3d`` there is no row (a note says so).

Open3D is imported after our kernels have run once: Open3D loads its own TBB,
and numba refuses an old TBB as its threading layer with a warning if it sees
it first (it then uses OpenMP or workqueue, which is fine, but the warning is
noise).
"""

from __future__ import annotations

import sys

import numpy as np

from benchmarks._harness import Row, timeit


def run(quick: bool = False) -> list[Row]:
    import volvis_ref as vr

    n = 10_000 if quick else 50_000
    depth = 6 if quick else 8
    repeat = 1 if quick else 3
    points, normals, distance = vr.datasets.sample_knot_tube(n, tube_radius=0.4, rng=0)
    diag = float(np.linalg.norm(np.ptp(points, axis=0)))
    problem = f"Poisson, trefoil tube, {n} points, depth {depth}"

    ours = timeit(lambda: vr.reconstruct.poisson(points, normals, depth=depth), repeat=repeat)
    mesh, _ = vr.reconstruct.poisson(points, normals, depth=depth)
    ours_err = float(np.abs(distance(mesh.vertices)).mean()) / diag * 100
    notes = {"ours mean error % diag": round(ours_err, 5), "ours vertices": mesh.n_vertices,
             "ours closed": mesh.is_watertight(), "ours Euler": mesh.euler_characteristic()}
    try:
        import open3d as o3d
    except ImportError:
        print("bench_reconstruct: open3d is not importable, no Open3D row", file=sys.stderr)
        return []
    pcd = o3d.geometry.PointCloud()
    pcd.points = o3d.utility.Vector3dVector(points)
    pcd.normals = o3d.utility.Vector3dVector(normals)

    def o3d_run():
        return o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(pcd, depth=depth)

    theirs = timeit(o3d_run, repeat=repeat)
    o3d_mesh, _ = o3d_run()
    o3d_err = float(np.abs(distance(np.asarray(o3d_mesh.vertices))).mean()) / diag * 100
    notes.update({"Open3D mean error % diag": round(o3d_err, 5),
                  "error ratio (target <= 1.5)": round(ours_err / o3d_err, 3),
                  "Open3D vertices": len(o3d_mesh.vertices)})
    return [Row("reconstruct", problem,
                "Open3D create_from_point_cloud_poisson", ours, theirs, target=1.0, notes=notes)]


if __name__ == "__main__":
    from benchmarks._harness import format_table

    print(format_table(run()))
