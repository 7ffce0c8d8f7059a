"""Power Crust, screened Poisson and the Eigencrust on clean, noisy and outlier clouds.

Clouds (seeded): a unit sphere (2,000 samples), the same with Gaussian noise
of 1.5 % of the radius, the sphere with 5 % outliers (100 points uniform in
its bounding box) and with 20 % outliers (400 points), and a torus
``R = 1, r = 0.25`` (3,000 samples) with Gaussian noise of 1 % of its tube
radius.

Methods: ``vr.reconstruct.power_crust(points)``,
``vr.reconstruct.eigen_crust(points)`` and ``vr.reconstruct.poisson(points,
normals, depth=7)`` with normals *estimated* from the cloud
(``estimate_normals`` then ``orient_normals``), like the crusts, which get no
normals either.

One row per cloud and method; the anchor is Power Crust on the same cloud,
so ``ratio`` is the time relative to Power Crust (the Power Crust row is the
anchor against itself). Notes: the two-sided Hausdorff distance to the
analytic surface (``H``: the larger of mesh -> surface, measured at the
vertices, edge midpoints and centroids of the faces, and surface -> mesh, at
20,000 exact surface samples), the mean mesh -> surface distance, the number
of connected components, the genus of each closed component (from its Euler
characteristic), and whether the whole mesh is watertight and manifold.
"""

from __future__ import annotations

import numpy as np

from benchmarks._harness import Row, interleaved

R_TORUS, r_TORUS = 1.0, 0.25


def _sphere_distance(x):
    return np.abs(np.linalg.norm(x, axis=1) - 1.0)


def _torus_distance(x):
    return np.abs(np.hypot(np.hypot(x[:, 0], x[:, 1]) - R_TORUS, x[:, 2]) - r_TORUS)


def clouds(quick: bool = False) -> dict:
    """``{name: (points, distance_to_true_surface, true_surface_samples)}``."""
    import volvis_ref as vr

    n = 1000 if quick else 2000
    gen = np.random.default_rng(0)
    sphere = vr.datasets.sample_sphere(n, rng=1)[0]
    sphere_truth = vr.datasets.sample_sphere(20000, rng=2)[0]
    torus = vr.datasets.sample_torus(3 * n // 2, R=R_TORUS, r=r_TORUS, rng=3)[0]
    torus_truth = vr.datasets.sample_torus(20000, R=R_TORUS, r=r_TORUS, rng=4)[0]
    outliers = gen.uniform(sphere.min(axis=0), sphere.max(axis=0), (n // 5, 3))
    return {
        f"clean sphere, {n} points": (sphere, _sphere_distance, sphere_truth),
        f"sphere + 1.5% radius Gaussian noise, {n} points":
            (sphere + gen.normal(0.0, 0.015, sphere.shape), _sphere_distance, sphere_truth),
        f"sphere + 5% outliers, {n} + {n // 20} points":
            (np.vstack([sphere, outliers[:n // 20]]), _sphere_distance, sphere_truth),
        f"sphere + 20% outliers, {n} + {n // 5} points":
            (np.vstack([sphere, outliers]), _sphere_distance, sphere_truth),
        f"torus + 1% tube-radius noise, {3 * n // 2} points":
            (torus + gen.normal(0.0, 0.01 * r_TORUS, torus.shape), _torus_distance, torus_truth),
    }


def methods(depth: int = 7) -> dict:
    """``{name: points -> Mesh}`` for the three reconstructions."""
    import volvis_ref as vr

    rc = vr.reconstruct

    def poisson(p):
        normals = rc.orient_normals(p, rc.estimate_normals(p, k=16), k=16)
        return rc.poisson(p, normals, depth=depth)[0]

    return {"Power Crust": rc.power_crust, "Poisson (estimated normals)": poisson,
            "Eigen Crust": rc.eigen_crust}


def component_genera(mesh) -> list:
    """Genus ``(2 - chi) / 2`` of every connected component (``"open"`` if it has a boundary)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    f = mesh.faces
    nv = mesh.n_vertices
    g = coo_matrix((np.ones(2 * f.shape[0]), (np.concatenate([f[:, 0], f[:, 1]]),
                                              np.concatenate([f[:, 1], f[:, 2]]))), shape=(nv, nv))
    _, comp = connected_components(g, directed=False)
    face_comp = comp[f[:, 0]]
    edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    key = edges[:, 0] * nv + edges[:, 1]
    ukey, count = np.unique(key, return_counts=True)
    edge_comp = comp[ukey // nv]
    out = []
    for c in np.unique(face_comp):
        v = np.unique(f[face_comp == c]).shape[0]
        e = int(np.count_nonzero(edge_comp == c))
        chi = v - e + int(np.count_nonzero(face_comp == c))
        closed = bool((count[edge_comp == c] == 2).all())
        out.append((2 - chi) // 2 if closed else "open")
    return sorted(out, key=str)


def _face_points(mesh):
    v = mesh.vertices[mesh.faces]
    mids = 0.5 * (v + np.roll(v, 1, axis=1))
    return np.concatenate([v.reshape(-1, 3), mids.reshape(-1, 3), v.mean(axis=1)])


def metrics(mesh, distance, truth) -> dict:
    """The notes of one row: accuracy and topology of ``mesh``."""
    to_surface = distance(_face_points(mesh))
    to_mesh = mesh.distance(truth)
    genera = component_genera(mesh)
    return {"H": round(float(max(to_surface.max(), to_mesh.max())), 4),
            "mean": round(float(to_surface.mean()), 4),
            "components": len(genera),
            "genus": ",".join(map(str, genera[:6])) + ("..." if len(genera) > 6 else ""),
            "watertight": "yes" if mesh.is_watertight() and mesh.is_manifold() else "no"}


def run(quick: bool = False) -> list[Row]:
    repeat = 1 if quick else 3
    rows = []
    fns = methods(depth=6 if quick else 7)
    for problem, (points, distance, truth) in clouds(quick).items():
        timings = interleaved({name: (lambda f=f: f(points)) for name, f in fns.items()},
                              repeat=repeat)
        anchor = timings["Power Crust"]
        for name, fn in fns.items():
            notes = metrics(fn(points), distance, truth)
            rows.append(Row("crusts", f"{name}: {problem}", "Power Crust", timings[name], anchor,
                            notes=notes))
    return rows


if __name__ == "__main__":
    from benchmarks._harness import format_table

    print(format_table(run()))
