"""The Power Crust: a watertight surface from the power diagram of the polar balls."""

from __future__ import annotations

import numpy as np

from volvis_ref._validate import as_points, as_scalar
from volvis_ref.reconstruct import _power_crust_kernels

__all__ = ["power_crust", "poles"]


def _check_points(points):
    pts = as_points(points, name="points", dim=3, min_points=4)
    centred = pts - pts.mean(axis=0)
    sv = np.linalg.svd(centred, compute_uv=False)
    if sv[0] <= 0.0 or sv[-1] <= 1e-12 * sv[0]:
        raise ValueError("points must not be coplanar (or collinear, or all equal): the "
                         "Power Crust needs a 3D point set")
    if np.unique(pts, axis=0).shape[0] != pts.shape[0]:
        raise ValueError("points must be distinct (remove duplicate rows first)")
    return pts


def _circumcentres(pts, simplices):
    """Circumcentres and radii of tetrahedra; ``valid`` False for flat ones."""
    a = pts[simplices[:, 0]]
    u = pts[simplices[:, 1]] - a
    v = pts[simplices[:, 2]] - a
    w = pts[simplices[:, 3]] - a
    vw, wu, uv = np.cross(v, w), np.cross(w, u), np.cross(u, v)
    det = 2.0 * np.einsum("ij,ij->i", u, vw)
    scale = (np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1) * np.linalg.norm(w, axis=1))
    valid = np.abs(det) > 1e-10 * scale
    num = (np.einsum("ij,ij->i", u, u)[:, None] * vw + np.einsum("ij,ij->i", v, v)[:, None] * wu
           + np.einsum("ij,ij->i", w, w)[:, None] * uv)
    safe = np.where(valid, det, 1.0)
    offset = num / safe[:, None]
    centres = a + offset
    radii = np.where(valid, np.linalg.norm(offset, axis=1), 0.0)
    return np.where(valid[:, None], centres, 0.0), radii, valid


def _polar(pts, box_scale):
    """Normalised samples + box, Delaunay, and the poles (shared by the public functions)."""
    from scipy.spatial import Delaunay

    n = pts.shape[0]
    centre = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    size = float(np.linalg.norm(np.ptp(pts, axis=0)))
    unit = (pts - centre) / size
    corners = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float)
    allp = np.ascontiguousarray(np.vstack([unit, box_scale * corners]))
    tri = Delaunay(allp)
    simplices = np.ascontiguousarray(tri.simplices, dtype=np.int64)
    centres, radii, valid = _circumcentres(allp, simplices)
    plus, minus = _power_crust_kernels._poles(simplices, centres, radii, valid, allp, n)
    neighbors = np.ascontiguousarray(tri.neighbors, dtype=np.int64)
    return dict(centre=centre, size=size, unit=unit, allp=allp, simplices=simplices,
                neighbors=neighbors, centres=centres, radii=radii, valid=valid, plus=plus,
                minus=minus)


def poles(points, *, box_scale: float = 3.0):
    """The two poles of every sample: the far ends of its Voronoi cell.

    The first pole of a sample is the vertex of its Voronoi cell farthest
    from it; the second is the farthest vertex on the other side (making an
    obtuse angle with the first at the sample). Both approximate the medial
    axis; their balls (centred at the pole, through the sample) are the
    polar balls. The Voronoi diagram is taken of the samples plus the 8
    corners of a box ``box_scale`` times the bounding-box diagonal around
    them, so that every sample's cell is bounded; the poles of samples on the
    convex hull are then vertices far out near the box (standing in for
    poles at infinity).

    Parameters
    ----------
    points : (n, 3) array_like of float
        Distinct, not coplanar, ``n >= 4``.
    box_scale : float
        Half-size of the far box in bounding-box diagonals, ``>= 1``.

    Returns
    -------
    centres : (n, 2, 3) float64
        The first and second pole of each sample (NaN where a sample has no
        second pole, which does not happen for points in general position).
    radii : (n, 2) float64
        Radii of the polar balls.
    """
    pts = _check_points(points)
    box_scale = as_scalar(box_scale, name="box_scale", low=1.0)
    d = _polar(pts, box_scale)
    out_c = np.full((pts.shape[0], 2, 3), np.nan)
    out_r = np.full((pts.shape[0], 2), np.nan)
    for slot, which in enumerate((d["plus"], d["minus"])):
        ok = which >= 0
        out_c[ok, slot] = d["centres"][which[ok]] * d["size"] + d["centre"]
        out_r[ok, slot] = d["radii"][which[ok]] * d["size"]
    return out_c, out_r


def _csr(rows, cols, vals, n):
    order = np.argsort(rows, kind="stable")
    ptr = np.zeros(n + 1, dtype=np.int64)
    np.add.at(ptr, rows + 1, 1)
    return np.cumsum(ptr), np.ascontiguousarray(cols[order]), np.ascontiguousarray(vals[order])


def power_crust(points, *, box_scale: float = 3.0, return_labels: bool = False):
    """Power Crust surface reconstruction (Amenta, Choi, Kolluri 2001).

    1. Poles: see :func:`poles` (Voronoi vertices of the samples, computed as
       circumcentres of the Delaunay tetrahedra from :class:`scipy.spatial.Delaunay`,
       the same qhull triangulation :class:`scipy.spatial.Voronoi` uses).
       Poles shared by several samples are merged.
    2. The power diagram of the polar balls (weights ``r^2``): its dual, the
       weighted Delaunay triangulation, is the lower convex hull of the poles
       lifted to ``(c, |c|^2 - r^2)`` in 4D (:class:`scipy.spatial.ConvexHull`).
    3. Labelling: poles of hull samples near the far box start outside; then
       the greedy propagation of the paper (the two poles of a sample are on
       opposite sides; deeply intersecting neighbouring balls on the same
       side), most confident pole first.
    4. The crust: every power-diagram face between an inside and an outside
       cell, a convex polygon whose vertices are the power centres of the
       weighted Delaunay tetrahedra around the corresponding edge, fan
       triangulated and oriented outward.

    Parameters
    ----------
    points : (n, 3) array_like of float
        Distinct samples, not coplanar, ``n >= 4``. No normals needed.
    box_scale : float
        Half-size of the far box in bounding-box diagonals, ``>= 1``.
    return_labels : bool
        Also return the poles and their labels.

    Returns
    -------
    mesh : Mesh
        The power crust. Its vertices are power-diagram vertices (not the
        samples); a sample whose two poles get opposite labels lies *on* the
        crust (inside one of its faces, up to rounding), because it has power
        distance 0 to both of its polar balls and non-negative power to every
        other polar ball. The surface is the boundary of the union of the
        inside cells; with one mesh vertex per weighted Delaunay tetrahedron
        it is closed and manifold whenever all its faces are bounded.
    poles, labels : (p, 3) float64, (p,) int64
        Only with ``return_labels``: the merged poles and +1 (inside) / -1
        (outside).

    References
    ----------
    Amenta, N., Choi, S., Kolluri, R. K. "The power crust", *Proceedings of
    the ACM Symposium on Solid Modeling and Applications* 2001, 249-266,
    DOI 10.1145/376957.376986.
    """
    from scipy.spatial import ConvexHull

    from volvis_ref.mesh import Mesh

    pts = _check_points(points)
    box_scale = as_scalar(box_scale, name="box_scale", low=1.0)
    if not isinstance(return_labels, (bool, np.bool_)):
        raise TypeError(f"return_labels must be a bool, got {type(return_labels).__name__}")
    n = pts.shape[0]
    d = _polar(pts, box_scale)
    plus, minus = d["plus"], d["minus"]
    # merge poles: one per tetrahedron used as a pole
    tets = np.unique(np.concatenate([plus[plus >= 0], minus[minus >= 0]]))
    pole_of_tet = -np.ones(d["simplices"].shape[0], dtype=np.int64)
    pole_of_tet[tets] = np.arange(tets.shape[0])
    centres = np.ascontiguousarray(d["centres"][tets])
    radii = d["radii"][tets]
    n_poles = tets.shape[0]
    # siblings: the two poles of each sample, weight -cos(angle at the sample)
    both = (plus >= 0) & (minus >= 0)
    s_idx = np.flatnonzero(both)
    p1, p2 = pole_of_tet[plus[both]], pole_of_tet[minus[both]]
    v1 = centres[p1] - d["unit"][s_idx]
    v2 = centres[p2] - d["unit"][s_idx]
    cos_s = (np.einsum("ij,ij->i", v1, v2)
             / (np.linalg.norm(v1, axis=1) * np.linalg.norm(v2, axis=1)))
    sib_ptr, sib, sib_w = _csr(np.concatenate([p1, p2]), np.concatenate([p2, p1]),
                               np.concatenate([-cos_s, -cos_s]), n_poles)
    # weighted Delaunay of the poles: lower hull of the lifted poles
    lifted = np.column_stack([centres, np.einsum("ij,ij->i", centres, centres) - radii ** 2])
    hull = ConvexHull(lifted, qhull_options="QJ")
    facets = np.ascontiguousarray(hull.simplices, dtype=np.int64)
    neighbors = np.ascontiguousarray(hull.neighbors, dtype=np.int64)
    lower = hull.equations[:, 3] < 0.0
    low_facets = np.flatnonzero(lower)
    pairs = np.array([(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)])
    ea = facets[low_facets][:, pairs[:, 0]].reshape(-1)
    eb = facets[low_facets][:, pairs[:, 1]].reshape(-1)
    ef = np.repeat(low_facets, 6)
    key = np.minimum(ea, eb) * n_poles + np.maximum(ea, eb)
    key, first = np.unique(key, return_index=True)
    ea, eb, ef = key // n_poles, key % n_poles, ef[first]
    dist2 = np.einsum("ij,ij->i", centres[ea] - centres[eb], centres[ea] - centres[eb])
    ra, rb = radii[ea], radii[eb]
    cos_b = (ra ** 2 + rb ** 2 - dist2) / np.maximum(2.0 * ra * rb, 1e-300)
    adj_ptr, adj, adj_cos = _csr(np.concatenate([ea, eb]), np.concatenate([eb, ea]),
                                 np.concatenate([cos_b, cos_b]), n_poles)
    # seeds: poles that are Voronoi vertices of a tetrahedron with a box corner
    touches_box = (d["simplices"][tets] >= n).any(axis=1)
    seeds = np.ascontiguousarray(np.flatnonzero(touches_box), dtype=np.int64)
    labels = _power_crust_kernels._label(n_poles, adj_ptr, adj, adj_cos, sib_ptr, sib, sib_w, seeds)
    # crust faces between differently labelled cells
    cross = labels[ea] != labels[eb]
    edges = np.ascontiguousarray(np.column_stack([ea[cross], eb[cross]]))
    # power centres of the facets: the lifted facet plane is x4 = 2 q . x - const
    eq = hull.equations
    q_all = np.ascontiguousarray(-eq[:, :3] / (2.0 * np.where(lower, eq[:, 3], -1.0)[:, None]))
    ptr, ring = _power_crust_kernels._crust_polygons(edges, np.ascontiguousarray(ef[cross]),
                                                     facets, neighbors, lower, labels, centres,
                                                     q_all)
    used, vid = np.unique(ring, return_inverse=True)
    q = q_all[used]
    sizes = np.diff(ptr)
    poly = np.repeat(np.arange(sizes.shape[0]), np.maximum(sizes - 2, 0))
    local = np.arange(poly.shape[0]) - np.repeat(np.cumsum(np.maximum(sizes - 2, 0))
                                                  - np.maximum(sizes - 2, 0),
                                                  np.maximum(sizes - 2, 0))
    start = ptr[:-1][poly]
    faces = np.column_stack([vid[start], vid[start + local + 1], vid[start + local + 2]])
    mesh = Mesh(q * d["size"] + d["centre"], faces.astype(np.int64))
    if return_labels:
        return mesh, centres * d["size"] + d["centre"], labels
    return mesh
