"""Point-to-mesh distance and Hausdorff distance against VTK (and trimesh if installed).

Grading a mesh (``autograder.compare.meshes``) rests on
``volvis_ref.mesh.hausdorff``, whose cost is exact point-to-triangle distances
found by branch and bound in a bounding-volume hierarchy (``Mesh.distance``).

Problems:

* a parametric torus (major radius 1, minor radius 0.4, 512 x 256 quads cut
  into 262,144 triangles), whose exact distance ``|hypot(hypot(x, y) - 1, z) -
  0.4|`` checks ours: the difference lies within the chord error of the
  triangulation (half the largest principal curvature times the longest edge
  squared);
* the MNI152 T1 template (``volvis_ref.datasets.mni152()``, millimetres)
  contoured by ``marching_cubes`` at level 80 (304,848 triangles), a real
  surface with folds and many small components.

Each is queried from 40,000 points uniform in its bounding box grown by 10 %
on every side (seeded). Two rows per problem: *build + query* (ours: a new
``Mesh`` and ``Mesh.distance``, which builds its hierarchy; VTK: a new locator
built and queried) and *query* (the hierarchy or locator built once, before the
timing).

VTK offers no batch query on a cell locator from Python except through an
implicit function: ``vtkImplicitPolyDataDistance.FunctionValue`` (what
pyvista's ``compute_implicit_distance`` calls; a ``vtkCellLocator`` inside, a
C++ loop over the points, signed: its absolute value is compared). The
alternatives are ``vtkStaticCellLocator.FindClosestPoint`` and
``vtkCellLocator.FindClosestPoint`` (what pyvista's ``find_closest_cell``
calls) once per point from Python. All three are timed, build + query and
query alone, on a tenth of the points; the fastest at each is the anchor of
that row (its name in the anchor, every time in the notes). VTK runs with the
"Sequential" ``vtkSMPTools`` backend: under a threaded one, ``FunctionValue``
splits the points over threads, where ``vtkImplicitPolyDataDistance`` is not
safe (with VTK 9.7.2 and STDThread it crashed the process at random on the
MNI152 surface); the locator routes are serial loops in any case. A note gives
ours on one numba thread. Ours and VTK must agree to 1e-6 of the bounding-box
diagonal at every point; the notes give the largest difference.

Hausdorff: the MNI152 surfaces at levels 80 and 90. VTK's
``vtkHausdorffDistancePointSetFilter`` with ``TargetDistanceMethod``
``POINT_TO_CELL`` measures the exact distance from every point (vertex) of
each surface to the other surface (a ``vtkCellLocator`` per surface, serial
loops) and takes the largest both ways; that is what ``hausdorff(a, b,
level=1)`` measures (vertices only, both ways, exact point-to-triangle
distances), so that is the row, both sides building their structures inside
the timing. The same measure by ``FunctionValue`` on each surface's vertices,
both ways, is the other VTK route; the faster one is the anchor. A note gives
ours at ``level=2``, the grading default (edge midpoints too, about four times
the queries).

trimesh (``trimesh.proximity.closest_point``, which needs ``rtree``) is
optional: when both import, a row compares it with ours, queries only (its
R-tree built by the warm-up call), on 2,000 of the MNI152 points (it gathers
every point's candidate faces at once; 20,000 exceed its memory limit); without
them the row is skipped with a note on stderr.

``--quick``: 20,000 points, a 128 x 64 torus, the MNI152 volume at every second
sample along each axis, 1,000 points for trimesh.

Targets: ours at most 0.7 x the fastest VTK route on the distance rows (build
+ query and query), at most 1.0 x on the Hausdorff row; no target against
trimesh. Ours and the anchors are
timed in interleaved rounds (one call of each per round, after one warm-up call
each) so that they see the same load of the shared machine; the load average
is reported.
"""

from __future__ import annotations

import sys

import numpy as np

from benchmarks._harness import Row, interleaved, load_average, timeit

TORUS_MAJOR, TORUS_MINOR = 1.0, 0.4
MNI_LEVELS = (80.0, 90.0)
AGREE = 1e-6           # largest difference ours - VTK, as a fraction of the bbox diagonal
TARGET_DISTANCE = 0.7    # measured 0.27-0.46 (torus and MNI152, full and --quick)
TARGET_HAUSDORFF = 1.0   # measured 0.64 (--quick)
# FunctionValue splits the points over vtkSMPTools' threads, where vtkImplicitPolyDataDistance
# is not safe: VTK runs sequentially (its other routes are serial loops anyway)
SMP_NOTE = ("Sequential: under STDThread, FunctionValue splits the points over threads and "
            "vtkImplicitPolyDataDistance crashes the process at random (a segmentation "
            "fault) on the MNI152 surface")


def torus(n_major: int, n_minor: int, *, major: float = TORUS_MAJOR, minor: float = TORUS_MINOR):
    """A closed, consistently oriented triangulated torus about the z axis.

    Returns ``(vertices (n_major * n_minor, 3) float64, faces (2 * n_major *
    n_minor, 3) int64)``: vertex ``i * n_minor + j`` at angles ``2 pi i /
    n_major`` about z and ``2 pi j / n_minor`` about the tube, every vertex on
    the torus; each quad cut along the same diagonal.
    """
    u = 2.0 * np.pi * np.arange(n_major) / n_major
    v = 2.0 * np.pi * np.arange(n_minor) / n_minor
    U, V = np.meshgrid(u, v, indexing="ij")
    ring = major + minor * np.cos(V)
    vertices = np.stack([ring * np.cos(U), ring * np.sin(U), minor * np.sin(V)], axis=-1)
    i, j = np.meshgrid(np.arange(n_major), np.arange(n_minor), indexing="ij")
    a = i * n_minor + j
    b = ((i + 1) % n_major) * n_minor + j
    c = ((i + 1) % n_major) * n_minor + (j + 1) % n_minor
    d = i * n_minor + (j + 1) % n_minor
    faces = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3),
                            np.stack([a, c, d], -1).reshape(-1, 3)])
    return vertices.reshape(-1, 3), faces.astype(np.int64)


def torus_distance(points, *, major: float = TORUS_MAJOR,
                   minor: float = TORUS_MINOR) -> np.ndarray:
    """Exact unsigned distance from points (p, 3) to the torus about the z axis."""
    p = np.asarray(points, dtype=np.float64)
    return np.abs(np.hypot(np.hypot(p[:, 0], p[:, 1]) - major, p[:, 2]) - minor)


def chord_error(vertices, faces, curvature: float) -> float:
    """A bound on the distance between a triangulation with its vertices on a
    smooth surface and the surface: ``curvature * L**2 / 2`` with ``L`` the
    longest edge and ``curvature`` the largest principal curvature (a circle
    of radius ``1 / curvature`` is within ``L**2 curvature / 8`` of a chord of
    length ``L``; the factor 4 covers a triangle's interior)."""
    tri = vertices[faces]
    edges = tri - np.roll(tri, 1, axis=1)
    longest = float(np.sqrt(np.einsum("fkd,fkd->fk", edges, edges).max()))
    return 0.5 * curvature * longest**2


def box_points(vertices, n: int, *, grow: float = 0.1, seed: int = 0) -> np.ndarray:
    """``n`` points uniform in the bounding box of ``vertices`` grown by
    ``grow`` times its size on every side."""
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    pad = grow * (hi - lo)
    return np.random.default_rng(seed).uniform(lo - pad, hi + pad, size=(n, 3))


def _diagonal(vertices) -> float:
    return float(np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0)))


def _mni_surfaces(quick: bool):
    """The MNI152 surfaces at :data:`MNI_LEVELS`, ``(label, [(vertices, faces), ...])``;
    ``quick`` uses every second sample along each axis."""
    import volvis_ref as vr
    from volvis_ref.contour import marching_cubes

    mri = vr.datasets.mni152()
    if quick:
        vol = np.ascontiguousarray(mri.values[::2, ::2, ::2])
        spacing = tuple(2.0 * s for s in mri.spacing)
        meshes = [marching_cubes(vol, lv, spacing=spacing, origin=mri.origin, normals=False)
                  for lv in MNI_LEVELS]
        label = "MNI152 T1 every second sample"
    else:
        meshes = [marching_cubes(mri, lv, normals=False) for lv in MNI_LEVELS]
        label = "MNI152 T1"
    return label, [(np.asarray(m.vertices, dtype=np.float64), np.asarray(m.faces))
                   for m in meshes]


# --------------------------------------------------------------------------- #
# VTK routes: prepare(poly) builds the structure and returns query(points)    #
# --------------------------------------------------------------------------- #

def _poly(vertices, faces):
    """A pyvista PolyData of the triangles."""
    import pyvista as pv

    return pv.PolyData.from_regular_faces(vertices, faces)


def _implicit(poly):
    """vtkImplicitPolyDataDistance (a vtkCellLocator inside), FunctionValue on all points."""
    import vtk
    from vtk.util.numpy_support import numpy_to_vtk, vtk_to_numpy

    fn = vtk.vtkImplicitPolyDataDistance()
    fn.SetInput(poly)

    def query(points):
        pts = np.ascontiguousarray(points, dtype=np.float64)
        out = vtk.vtkDoubleArray()
        fn.FunctionValue(numpy_to_vtk(pts, deep=False), out)
        return np.abs(vtk_to_numpy(out))
    return query


def _locator_loop(cls_name: str):
    def prepare(poly):
        import vtk

        loc = getattr(vtk, cls_name)()
        loc.SetDataSet(poly)
        loc.BuildLocator()
        cell = vtk.vtkGenericCell()

        def query(points):
            closest = [0.0, 0.0, 0.0]
            cell_id, sub_id, dist2 = vtk.reference(0), vtk.reference(0), vtk.reference(0.0)
            out = np.empty(len(points))
            for i, p in enumerate(np.asarray(points, dtype=np.float64).tolist()):
                loc.FindClosestPoint(p, closest, cell, cell_id, sub_id, dist2)
                out[i] = float(dist2)
            return np.sqrt(out)
        return query
    return prepare


VTK_ROUTES = {
    "vtkImplicitPolyDataDistance.FunctionValue": _implicit,
    "vtkStaticCellLocator.FindClosestPoint per point": _locator_loop("vtkStaticCellLocator"),
    "vtkCellLocator.FindClosestPoint per point": _locator_loop("vtkCellLocator"),
}


def _fastest_routes(poly, points, *, repeat: int):
    """The VTK routes of :data:`VTK_ROUTES` fastest at build + query and at query
    alone (structure built before) on ``points``, timed in interleaved rounds:
    ``{"build + query": (name, {name: median s}), "query": (...)}``."""
    built = {name: prepare(poly) for name, prepare in VTK_ROUTES.items()}
    fns = {}
    for name, prepare in VTK_ROUTES.items():
        fns["build + query", name] = lambda p=prepare: p(poly)(points)
        fns["query", name] = lambda q=built[name]: q(points)
    t = interleaved(fns, repeat=repeat)
    out = {}
    for measure in ("build + query", "query"):
        medians = {name: t[measure, name].median for name in VTK_ROUTES}
        out[measure] = (min(medians, key=medians.get), medians)
    return out


def _one_thread(fn, *, repeat: int):
    """:func:`timeit` of ``fn`` with numba on one thread (VTK's routes are serial)."""
    import numba

    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        return timeit(fn, repeat=repeat)
    finally:
        numba.set_num_threads(threads)


def _seconds(medians: dict) -> str:
    return ", ".join(f"{name} {s:.4f} s" for name, s in medians.items())



# --------------------------------------------------------------------------- #
# rows                                                                        #
# --------------------------------------------------------------------------- #

def _distance_rows(label, vertices, faces, points, *, repeat, truth=None):
    from volvis_ref.mesh import Mesh

    mesh = Mesh(vertices, faces)
    poly = _poly(vertices, faces)
    subset = points[::10]
    routes = _fastest_routes(poly, subset, repeat=max(2, repeat // 2))

    d_ours = mesh.distance(points)
    best_query = routes["query"][0]
    query = VTK_ROUTES[best_query](poly)
    d_vtk = query(points)
    diag = _diagonal(vertices)
    diff = float(np.abs(d_ours - d_vtk).max())
    common = {"points": len(points), "faces": mesh.n_faces, "vertices": mesh.n_vertices,
              f"max abs difference ours - {best_query}":
                  f"{diff:.3g} (bbox diagonal {diag:.4g})",
              f"agree to {AGREE:g} x diagonal": diff <= AGREE * diag}
    if truth is not None:
        exact, bound = truth
        err = float(np.abs(d_ours - exact).max())
        common["max abs difference ours - exact torus"] = f"{err:.3g}"
        common["within the chord error bound"] = f"{err <= bound} ({bound:.3g})"

    def picked(measure):
        best, medians = routes[measure]
        return (f"{best}, the fastest of {len(VTK_ROUTES)} VTK routes at {measure} on "
                f"{len(subset)} of the points: {_seconds(medians)}")

    rows = []
    best = routes["build + query"][0]
    prepare = VTK_ROUTES[best]
    load = load_average()
    t = interleaved({"ours": lambda: Mesh(vertices, faces).distance(points),
                     "vtk": lambda: prepare(poly)(points)}, repeat=repeat)
    rows.append(Row("mesh", f"distance, {label}, {len(points)} points, build + query",
                    f"VTK {best}", t["ours"], t["vtk"], target=TARGET_DISTANCE,
                    notes={**common, "VTK route": picked("build + query"),
                           "load average": load, "timed interleaved, runs": repeat}))
    load = load_average()
    t = interleaved({"ours": lambda: mesh.distance(points), "vtk": lambda: query(points)},
                    repeat=repeat)
    one = _one_thread(lambda: mesh.distance(points), repeat=max(1, repeat // 2))
    rows.append(Row("mesh", f"distance, {label}, {len(points)} points, query (structure "
                    "built once)", f"VTK {best_query}", t["ours"], t["vtk"], target=TARGET_DISTANCE,
                    notes={"points": len(points), "faces": mesh.n_faces,
                           "VTK route": picked("query"),
                           "ours on 1 thread (s)": f"{one.median:.4f}",
                           "load average": load, "timed interleaved, runs": repeat}))
    return rows


def _vtk_hausdorff(pa, pb):
    """vtkHausdorffDistancePointSetFilter, point to cell: ``(H, (h(a, b), h(b, a)))``."""
    import vtk

    f = vtk.vtkHausdorffDistancePointSetFilter()
    f.SetInputData(0, pa)
    f.SetInputData(1, pb)
    f.SetTargetDistanceMethodToPointToCell()
    f.Update()
    return f.GetHausdorffDistance(), tuple(f.GetRelativeDistance())


def _implicit_hausdorff(pa, pb, va, vb):
    """The same measure by FunctionValue: vertices of each to the other surface."""
    ab = float(_implicit(pb)(va).max())
    ba = float(_implicit(pa)(vb).max())
    return max(ab, ba), (ab, ba)


def _hausdorff_row(label, surfaces, *, repeat):
    from volvis_ref.mesh import Mesh, hausdorff

    (va, fa), (vb, fb) = surfaces
    a, b = Mesh(va, fa), Mesh(vb, fb)
    pa, pb = _poly(va, fa), _poly(vb, fb)
    load = load_average()
    t = interleaved({
        "ours": lambda: hausdorff(Mesh(va, fa), Mesh(vb, fb), level=1),
        "ours level 2": lambda: hausdorff(Mesh(va, fa), Mesh(vb, fb), level=2),
        "filter": lambda: _vtk_hausdorff(pa, pb),
        "implicit": lambda: _implicit_hausdorff(pa, pb, va, vb)}, repeat=repeat)
    one = _one_thread(lambda: hausdorff(Mesh(va, fa), Mesh(vb, fb), level=1),
                      repeat=max(1, repeat // 2))
    h_ours = hausdorff(a, b, level=1)
    one_way = (float(b.distance(va).max()), float(a.distance(vb).max()))
    h_filter, rel_filter = _vtk_hausdorff(pa, pb)
    h_implicit, _ = _implicit_hausdorff(pa, pb, va, vb)
    names = {"filter": "vtkHausdorffDistancePointSetFilter (point to cell)",
             "implicit": "vtkImplicitPolyDataDistance.FunctionValue both ways"}
    best = min(names, key=lambda k: t[k].median)
    diag = max(_diagonal(va), _diagonal(vb))
    diff = max(abs(h_ours - h_filter), abs(h_ours - h_implicit))
    lv = " and ".join(f"{x:g}" for x in MNI_LEVELS)
    return Row(
        "mesh", f"Hausdorff, {label} levels {lv}, vertices to surface both ways "
        "(level=1)", f"VTK {names[best]}", t["ours"], t[best], target=TARGET_HAUSDORFF,
        notes={"faces": f"{a.n_faces} and {b.n_faces}",
               "queries (vertices)": a.n_vertices + b.n_vertices,
               "measured, both sides": "exact distance from every vertex of each surface to "
               "the other surface (point to triangle), the largest both ways",
               "Hausdorff ours/VTK filter/VTK implicit": f"{h_ours:.6f}/{h_filter:.6f}/"
               f"{h_implicit:.6f}",
               "one way a->b, b->a ours/VTK filter": f"{one_way[0]:.6f}, {one_way[1]:.6f}/"
               f"{rel_filter[0]:.6f}, {rel_filter[1]:.6f}",
               f"agree to {AGREE:g} x diagonal": diff <= AGREE * diag,
               "VTK routes": ", ".join(f"{names[k]} {t[k].median:.4f} s" for k in names),
               "ours level=2 (grading default)": f"{t['ours level 2'].median:.4f} s",
               "ours on 1 thread": f"{one.median:.4f} s",
               "load average": load, "timed interleaved, runs": repeat})


def _trimesh_row(label, vertices, faces, points, *, repeat):
    import importlib.util

    if not all(importlib.util.find_spec(name) for name in ("trimesh", "rtree")):
        # rtree: trimesh.proximity's candidate search
        print("bench_mesh: trimesh or rtree is not importable; skipping the trimesh row "
              "(pip install trimesh rtree)", file=sys.stderr)
        return []
    import trimesh

    from volvis_ref.mesh import Mesh

    mesh = Mesh(vertices, faces)
    tm = trimesh.Trimesh(vertices=vertices, faces=faces, process=False)
    load = load_average()
    try:
        t = interleaved({"ours": lambda: mesh.distance(points),
                         "trimesh": lambda: trimesh.proximity.closest_point(tm, points)},
                        repeat=repeat)
    except MemoryError as err:     # its candidate faces of every point at once
        print(f"bench_mesh: skipping the trimesh row: {err}", file=sys.stderr)
        return []
    diff = float(np.abs(mesh.distance(points)
                        - trimesh.proximity.closest_point(tm, points)[1]).max())
    return [Row("mesh", f"distance, {label}, {len(points)} points, query (structure built "
                "once)", f"trimesh {trimesh.__version__} proximity.closest_point", t["ours"],
                t["trimesh"],
                notes={"points": len(points), "faces": mesh.n_faces,
                       "max abs difference ours - trimesh": f"{diff:.3g}",
                       "trimesh first call (builds its R-tree) (s)":
                           f"{t['trimesh'].first:.3f}",
                       "load average": load, "timed interleaved, runs": repeat})]


def run(quick: bool = False) -> list[Row]:
    import vtk

    n_points = 20_000 if quick else 40_000
    repeat = 3
    mni_label, surfaces = _mni_surfaces(quick)
    head_v, head_f = surfaces[0]
    head_points = box_points(head_v, n_points, seed=1)
    n_major, n_minor = (128, 64) if quick else (512, 256)
    tv, tf = torus(n_major, n_minor)
    torus_points = box_points(tv, n_points, seed=2)
    bound = chord_error(tv, tf, 1.0 / min(TORUS_MINOR, TORUS_MAJOR - TORUS_MINOR))
    torus_label = f"torus R {TORUS_MAJOR:g} r {TORUS_MINOR:g} {n_major} x {n_minor} quads"
    head_label = f"{mni_label} level {MNI_LEVELS[0]:g} surface"

    smp_before = vtk.vtkSMPTools.GetBackend()
    rows = []
    try:
        vtk.vtkSMPTools.SetBackend("Sequential")           # see SMP_NOTE
        rows += _report(_distance_rows(torus_label, tv, tf, torus_points, repeat=repeat,
                                       truth=(torus_distance(torus_points), bound)))
        rows += _report(_distance_rows(head_label, head_v, head_f, head_points, repeat=repeat))
        rows += _report([_hausdorff_row(mni_label, surfaces, repeat=repeat)])
        rows += _report(_trimesh_row(head_label, head_v, head_f,
                                     head_points[:1_000 if quick else 2_000],
                                     repeat=repeat))
    finally:
        vtk.vtkSMPTools.SetBackend(smp_before)
    for row in rows:
        if row.anchor.startswith("VTK"):
            row.notes["VTK SMP backend"] = SMP_NOTE
    return rows


def _report(rows: list[Row]) -> list[Row]:
    """``rows``, each also printed on stderr as it is measured (a long run shows progress)."""
    from benchmarks._harness import format_table

    for line in format_table(rows).splitlines()[2:]:
        print(line, file=sys.stderr, flush=True)
    return rows


if __name__ == "__main__":
    from benchmarks._harness import format_table

    print(format_table(run()))
