"""The Eigencrust: a watertight surface from a spectral inside/outside partition.

The samples' Delaunay tetrahedra are split into inside and outside by the
eigenvector of the smallest eigenvalue of a generalised eigenproblem (a
spectral graph partition), first on the graph of the poles, then on the graph
of all tetrahedra; the surface is the set of triangles between the two sides,
repaired into a single watertight 2-manifold.
"""

from __future__ import annotations

import warnings

import numpy as np

from volvis_ref._validate import as_scalar
from volvis_ref.reconstruct.power_crust import _check_points, _polar

__all__ = ["eigen_crust"]

#: ``G`` in the edge weights ``exp(G + G cos)`` and ``-exp(G - G cos)`` of the paper.
GAIN = 4.0
#: Relative accuracy and iteration cap of the Lanczos eigensolver.
TOL = 1e-10
MAX_ITER = 20_000
#: Local repair rounds before the last-resort carving of :func:`_make_manifold`.
MAX_REPAIR_ROUNDS = 60

# local vertices of the face of a tetrahedron opposite local vertex a
_FACE = np.array([[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]], dtype=np.int64)
# the six edges of a tetrahedron, and the local edge index of a pair of local vertices
_EDGES = np.array([(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)], dtype=np.int64)
_EDGE_OF = -np.ones((4, 4), dtype=np.int64)
_EDGE_OF[_EDGES[:, 0], _EDGES[:, 1]] = np.arange(6)
_EDGE_OF[_EDGES[:, 1], _EDGES[:, 0]] = np.arange(6)


def _ball_cos(ca, ra, cb, rb):
    """Cosine of the angle at which two spheres meet: ``(ra^2 + rb^2 - d^2) / (2 ra rb)``.

    1 for concentric equal balls, 0 for orthogonal ones, -1 for balls that
    just touch from outside, below -1 for disjoint balls.
    """
    d2 = np.einsum("ij,ij->i", ca - cb, ca - cb)
    return (ra ** 2 + rb ** 2 - d2) / np.maximum(2.0 * ra * rb, 1e-300)


def _signed_graph(a, b, w, n_nodes):
    """The symmetric weight matrix ``W`` of a signed graph (parallel edges
    summed, self loops ``a == b`` dropped) and its degrees ``sum_j |w_ij|``
    (the diagonal of ``D``; the Laplacian is ``L = D - W``)."""
    from scipy.sparse import coo_matrix

    keep = a != b
    a, b, w = a[keep], b[keep], w[keep]
    W = coo_matrix((np.concatenate([w, w]), (np.concatenate([a, b]), np.concatenate([b, a]))),
                   shape=(n_nodes, n_nodes)).tocsr()
    W.sum_duplicates()
    deg = np.asarray(abs(W).sum(axis=1)).ravel()
    return W, deg


def _smallest_eigenvector(W, deg, anchor):
    """The generalised eigenvector ``L x = lambda D x`` of the smallest ``lambda``.

    Solved on the connected component of node ``anchor`` only (the other
    components' signs would be arbitrary). With ``D = diag(deg)`` and
    ``L = D - W``, ``y = D^(1/2) x`` is the eigenvector of the largest
    eigenvalue ``1 - lambda`` of ``D^(-1/2) W D^(-1/2)``, found by Lanczos
    iteration (:func:`scipy.sparse.linalg.eigsh`, ``which="LA"``), which
    needs only products with ``W`` (a shift-invert solve would factorise a
    matrix whose fill-in grows fast on these 3D graphs). The sign is chosen
    so that ``x[anchor] < 0`` (the anchor is outside).

    Returns
    -------
    (n_nodes,) float64
        The eigenvector, 0 off the anchor's component.
    """
    from scipy.sparse import diags
    from scipy.sparse.csgraph import connected_components
    from scipy.sparse.linalg import eigsh

    _, comp = connected_components(W, directed=False)
    mine = np.flatnonzero(comp == comp[anchor])
    x = np.zeros(W.shape[0])
    if mine.shape[0] < 2:
        return x
    scale = 1.0 / np.sqrt(deg[mine])
    M = (diags(scale) @ W[mine][:, mine] @ diags(scale)).tocsr()
    if mine.shape[0] <= 3:
        y = np.linalg.eigh(M.toarray())[1][:, -1]
    else:
        y = eigsh(M, k=1, which="LA", v0=np.sqrt(deg[mine]), tol=TOL, maxiter=MAX_ITER)[1][:, 0]
    y = y * scale
    at = int(np.flatnonzero(mine == anchor)[0])
    if y[at] > 0 or (y[at] == 0 and y.sum() > 0):
        y = -y
    x[mine] = y
    return x


def _pole_labels(d, n):
    """Stage 1: inside/outside of the poles from the pole graph.

    Nodes are the pole tetrahedra, with every tetrahedron that has a far-box
    corner merged into one node 0 ("infinity", outside): the outer poles of
    the samples on the convex hull. Edges:

    * negative, between the two poles ``u, v`` of each sample ``s`` (they should
      lie on opposite sides): weight ``-exp(G - G cos(angle u s v))``, strongest
      for antipodal poles;
    * positive, between a pole of ``s`` and a pole of ``s'`` for every Delaunay
      edge ``s s'`` whose polar balls intersect (they should lie on the same
      side): weight ``exp(G + G cos phi)``, ``phi`` the angle at which the
      balls meet (see :func:`_ball_cos`): large for deeply intersecting balls,
      about 1 for balls that only touch at the surface.

    Each edge is counted once per pair of tetrahedra; parallel edges into the
    infinity node add up.

    Returns
    -------
    tets : (p,) int64
        Pole tetrahedra (none with a box corner).
    labels : (p,) int64
        +1 inside, -1 outside, 0 where the graph component of infinity does
        not reach.
    x : (p,) float64
        The eigenvector entries of the poles (``x[infinity] < 0``).
    """
    simplices, centres, radii = d["simplices"], d["centres"], d["radii"]
    plus, minus = d["plus"], d["minus"]
    m = simplices.shape[0]
    outer = (simplices >= n).any(axis=1)
    is_pole = np.zeros(m, dtype=bool)
    is_pole[plus[plus >= 0]] = True
    is_pole[minus[minus >= 0]] = True
    tets = np.flatnonzero(is_pole & ~outer)
    node = -np.ones(m, dtype=np.int64)
    node[outer] = 0
    node[tets] = np.arange(1, tets.shape[0] + 1)
    # negative edges: the two poles of a sample
    both = np.flatnonzero((plus >= 0) & (minus >= 0))
    ta, tb = plus[both], minus[both]
    va = centres[ta] - d["unit"][both]
    vb = centres[tb] - d["unit"][both]
    cos_s = (np.einsum("ij,ij->i", va, vb)
             / (np.linalg.norm(va, axis=1) * np.linalg.norm(vb, axis=1)))
    neg = np.column_stack([np.minimum(ta, tb), np.maximum(ta, tb)])
    neg, first = np.unique(neg, axis=0, return_index=True)
    w_neg = -np.exp(GAIN - GAIN * cos_s[first])
    # positive edges: poles of Delaunay neighbours whose balls intersect
    pairs = simplices[:, _EDGES].reshape(-1, 2)
    pairs = pairs[(pairs < n).all(axis=1)]
    pairs = np.unique(np.sort(pairs, axis=1), axis=0)
    cand = np.concatenate([np.column_stack([pa[pairs[:, 0]], pb[pairs[:, 1]]])
                           for pa in (plus, minus) for pb in (plus, minus)])
    cand = cand[(cand >= 0).all(axis=1) & (cand[:, 0] != cand[:, 1])]
    cand = np.unique(np.sort(cand, axis=1), axis=0)
    ca, cb = cand[:, 0], cand[:, 1]
    cos_b = _ball_cos(centres[ca], radii[ca], centres[cb], radii[cb])
    meet = cos_b > -1.0
    pos, w_pos = cand[meet], np.exp(GAIN + GAIN * cos_b[meet])
    a = node[np.concatenate([neg[:, 0], pos[:, 0]])]
    b = node[np.concatenate([neg[:, 1], pos[:, 1]])]
    W, deg = _signed_graph(a, b, np.concatenate([w_neg, w_pos]), tets.shape[0] + 1)
    x = _smallest_eigenvector(W, deg, 0)[1:]
    reached = np.zeros(tets.shape[0], dtype=bool)
    if deg[0] > 0:
        from scipy.sparse.csgraph import connected_components

        _, comp = connected_components(W, directed=False)
        reached = comp[1:] == comp[0]
    labels = np.where(reached, np.where(x > 0, 1, -1), 0)
    return tets, labels, x


def _tet_labels(d, n, pole_tets, pole_labels):
    """Stage 2: inside/outside of every tetrahedron.

    All inside poles are merged into one node ``I`` and all outside poles,
    with every tetrahedron that has a box corner, into one node ``O``; the
    other tetrahedra are nodes of their own. Tetrahedra sharing a triangle
    are joined by a positive edge ``exp(G + G cos phi)`` (``phi``: the angle
    at which their circumspheres meet, which is shallow across a surface
    triangle and deep inside the solid or outside it; flat tetrahedra without
    a circumsphere get ``cos phi = 0``); ``I`` and ``O`` are joined by a
    negative edge as heavy as all their positive edges together, which keeps
    their labels apart. The sign of the eigenvector labels the rest.

    Returns
    -------
    inside : (m,) bool
    """
    simplices, neighbors = d["simplices"], d["neighbors"]
    centres, radii, valid = d["centres"], d["radii"], d["valid"]
    m = simplices.shape[0]
    outer = (simplices >= n).any(axis=1)
    node = np.full(m, -1, dtype=np.int64)
    free = np.ones(m, dtype=bool)
    free[outer] = False
    free[pole_tets[pole_labels != 0]] = False
    node[free] = np.arange(2, 2 + np.count_nonzero(free))
    node[outer] = 0
    node[pole_tets[pole_labels < 0]] = 0
    node[pole_tets[pole_labels > 0]] = 1
    t = np.repeat(np.arange(m), 4)
    u = neighbors.reshape(-1)
    keep = (u > t)
    t, u = t[keep], u[keep]
    cos_f = np.where(valid[t] & valid[u],
                     _ball_cos(centres[t], radii[t], centres[u], radii[u]), 0.0)
    w = np.exp(GAIN + GAIN * cos_f)
    a, b = node[t], node[u]
    n_nodes = 2 + np.count_nonzero(free)
    cross = a != b
    strength = np.bincount(np.concatenate([a[cross], b[cross]]),
                           weights=np.concatenate([w[cross], w[cross]]), minlength=n_nodes)
    heavy = max(strength[0] + strength[1], 1.0)
    a = np.concatenate([a, [0]])
    b = np.concatenate([b, [1]])
    W, deg = _signed_graph(a, b, np.concatenate([w, [-heavy]]), n_nodes)
    x = _smallest_eigenvector(W, deg, 0)
    inside_node = x > 0
    inside_node[0] = False
    inside_node[1] = True
    return inside_node[node]


def _keep_one_solid(inside, neighbors, outer):
    """Keep the largest face-connected inside part; fill every outside part
    that does not reach the far box (a cavity) with inside."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    m = inside.shape[0]
    t = np.repeat(np.arange(m), 4)
    u = neighbors.reshape(-1)
    ok = u >= 0
    t, u = t[ok], u[ok]
    same = inside[t] == inside[u]
    g = coo_matrix((np.ones(np.count_nonzero(same)), (t[same], u[same])), shape=(m, m))
    _, comp = connected_components(g, directed=False)
    out = inside.copy()
    if inside.any():
        sizes = np.bincount(comp[inside])
        out[inside & (comp != np.argmax(sizes))] = False
    exterior = np.zeros(comp.max() + 1, dtype=bool)
    exterior[comp[outer]] = True
    out[~inside & ~exterior[comp]] = True
    return out


def _star_flips(elem, tet, node_inside, comp):
    """Tetrahedra to relabel so that the star of every element (vertex or edge)
    has one inside and one outside block.

    ``elem``, ``tet``, ``node_inside``, ``comp`` describe the nodes of the star
    graphs: node ``i`` is tetrahedron ``tet[i]`` in the star of element
    ``elem[i]``; ``comp[i]`` is its block (connected component of equally
    labelled tetrahedra of that star, joined across triangles containing the
    element). Where the inside blocks are several, all but the largest turn
    outside; else, where the outside blocks are several, all but the largest
    turn inside.

    Returns
    -------
    to_out, to_in : int64 arrays of tetrahedra
    bad : (n_elements,) bool
        Elements with more than one inside or outside block.
    """
    size = np.bincount(comp)
    n_elem = int(elem.max()) + 1 if elem.shape[0] else 0
    n_comp = int(comp.max()) + 1 if comp.shape[0] else 1
    uniq = np.unique((elem * n_comp + comp) * 2 + node_inside)
    u_elem, u_inside = uniq // (2 * n_comp), uniq % 2
    n_in = np.bincount(u_elem[u_inside == 1], minlength=n_elem)
    n_out = np.bincount(u_elem[u_inside == 0], minlength=n_elem)
    bad_in = n_in >= 2
    bad_out = (n_in <= 1) & (n_out >= 2)
    result = []
    for side, bad in ((1, bad_in), (0, bad_out)):
        sel = (node_inside == side) & bad[elem]
        e, c = elem[sel], comp[sel]
        # the largest block of each bad element
        order = np.lexsort((-size[c], e))
        e_sorted, c_sorted = e[order], c[order]
        first = np.ones(e_sorted.shape[0], dtype=bool)
        first[1:] = e_sorted[1:] != e_sorted[:-1]
        best = np.full(n_elem, -1, dtype=np.int64)
        best[e_sorted[first]] = c_sorted[first]
        result.append(np.unique(tet[sel][c != best[e]]))
    return result[0], result[1], bad_in | bad_out


def _star_graphs(inside, simplices, neighbors, which):
    """Nodes (tetrahedron, element) of the vertex (``which="vertex"``) or edge
    stars, and their blocks; see :func:`_star_flips`."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    m = simplices.shape[0]
    per = 4 if which == "vertex" else 6
    t = np.repeat(np.arange(m), 4)
    f = np.tile(np.arange(4), m)
    u = neighbors.reshape(-1)
    ok = (u >= 0) & (inside[t] == inside[np.maximum(u, 0)])
    t, f, u = t[ok], f[ok], u[ok]
    if which == "vertex":
        loc = _FACE[f]                                             # (k, 3) local vertices
        glob = simplices[t[:, None], loc]                          # (k, 3) vertex ids
        loc_u = np.argmax(simplices[u][:, None, :] == glob[:, :, None], axis=2)
        a = t[:, None] * per + loc
        b = u[:, None] * per + loc_u
        elem = simplices.reshape(-1)
    else:
        fe = _FACE[f]
        loc = np.stack([_EDGE_OF[fe[:, 0], fe[:, 1]], _EDGE_OF[fe[:, 0], fe[:, 2]],
                        _EDGE_OF[fe[:, 1], fe[:, 2]]], axis=1)     # (k, 3) local edges
        ends = simplices[t[:, None, None], _EDGES[loc]]            # (k, 3, 2) vertex ids
        pos = np.argmax(simplices[u][:, None, None, :] == ends[..., None], axis=3)  # (k, 3, 2)
        a = t[:, None] * per + loc
        b = u[:, None] * per + _EDGE_OF[pos[..., 0], pos[..., 1]]
        ev = np.sort(simplices[:, _EDGES], axis=2).reshape(-1, 2)
        _, elem = np.unique(ev[:, 0] * (int(simplices.max()) + 1) + ev[:, 1], return_inverse=True)
        elem = elem.reshape(-1)
    g = coo_matrix((np.ones(a.size), (a.reshape(-1), b.reshape(-1))), shape=(m * per, m * per))
    _, comp = connected_components(g, directed=False)
    tet = np.repeat(np.arange(m), per)
    return elem, tet, np.repeat(inside, per).astype(np.int64), comp


def _make_manifold(inside, simplices, neighbors, outer):
    """Relabel tetrahedra until the boundary of the inside is one closed 2-manifold.

    Each round: keep one solid (:func:`_keep_one_solid`), then fix the
    tetrahedron stars of the edges, then of the sample vertices, whose inside
    or outside tetrahedra fall into more than one block (a non-manifold edge
    has more than two crust triangles; a non-manifold vertex has a crust
    neighbourhood that is not one disc). When every edge and vertex star has
    at most one inside and one outside block, the boundary is a 2-manifold
    at every point; with a connected inside and a connected outside it is
    also connected. After ``MAX_REPAIR_ROUNDS`` rounds without success the
    remaining bad stars are carved out whole (their inside tetrahedra turn
    outside), which only shrinks the solid.
    """
    inside = inside & ~outer
    for rnd in range(4 * MAX_REPAIR_ROUNDS):
        inside = _keep_one_solid(inside, neighbors, outer) & ~outer
        n_bad = 0
        for which in ("edge", "vertex"):
            elem, tet, node_inside, comp = _star_graphs(inside, simplices, neighbors, which)
            to_out, to_in, bad = _star_flips(elem, tet, node_inside, comp)
            n_bad = int(np.count_nonzero(bad))
            if n_bad:
                if rnd >= MAX_REPAIR_ROUNDS:
                    to_out, to_in = np.unique(tet[bad[elem]]), np.zeros(0, dtype=np.int64)
                inside = inside.copy()
                inside[to_in] = True
                inside[to_out] = False
                inside &= ~outer
                break
        if not n_bad:
            return inside
    warnings.warn("eigen_crust: the crust could not be made manifold everywhere",
                  RuntimeWarning, stacklevel=3)
    return inside


def _crust_faces(inside, simplices, neighbors, allp):
    """Triangles between inside and outside tetrahedra, oriented outward."""
    m = simplices.shape[0]
    t = np.repeat(np.arange(m), 4)
    f = np.tile(np.arange(4), m)
    u = neighbors.reshape(-1)
    on = inside[t] & ~inside[np.maximum(u, 0)] & (u >= 0)
    t, f = t[on], f[on]
    tri = simplices[t[:, None], _FACE[f]]
    apex = simplices[t, f]
    p0, p1, p2 = allp[tri[:, 0]], allp[tri[:, 1]], allp[tri[:, 2]]
    normal = np.cross(p1 - p0, p2 - p0)
    flip = np.einsum("ij,ij->i", normal, p0 - allp[apex]) < 0
    tri[flip, 1], tri[flip, 2] = tri[flip, 2].copy(), tri[flip, 1].copy()
    return tri


def eigen_crust(points, *, box_scale: float = 3.0, manifold: bool = True,
                return_labels: bool = False):
    """Eigencrust surface reconstruction (Kolluri, Shewchuk, O'Brien 2004).

    A spectral partition of the Delaunay tetrahedra of the samples into
    inside and outside; the crust is the set of Delaunay triangles between
    the two. Because every label is decided by one global eigenvector rather
    than by a greedy walk, a few bad samples (noise, outliers) are outvoted
    by their neighbours.

    1. Delaunay tetrahedralisation and poles, as in :func:`poles` (the samples
       plus the 8 corners of a far box; the tetrahedra with a box corner
       stand for "infinity", the outside).
    2. Pole graph: the two poles of a sample repel (negative edge, weight
       ``-exp(4 - 4 cos theta)``, ``theta`` the angle the poles make at the
       sample); poles of Delaunay-neighbouring samples whose polar balls
       intersect attract (positive edge, ``exp(4 + 4 cos phi)``, ``phi`` the
       angle at which the balls meet). With ``W`` these signed weights and
       ``D = diag(sum_j |w_ij|)``, the eigenvector ``x`` of the smallest
       eigenvalue of ``(D - W) x = lambda D x`` minimises
       ``sum w_ij (x_i - x_j)^2`` over positive edges plus
       ``sum |w_ij| (x_i + x_j)^2`` over negative ones relative to
       ``x^T D x``; the sign of ``x_i`` labels pole ``i`` (infinity outside).
    3. Tetrahedron graph: the same eigenproblem on all tetrahedra, with
       positive edges across shared triangles weighted by the angle at which
       the circumspheres meet, the inside and the outside poles of step 2
       each merged into one node, and a heavy negative edge between the two.
    4. Crust: the triangles between inside and outside tetrahedra. Their
       union bounds a union of tetrahedra, so it is closed, but it can touch
       itself at an edge or a vertex, or have several components.
    5. Manifold extraction (``manifold=True``; our repair, in the spirit of
       the paper's): keep the largest face-connected inside part, fill
       cavities, and wherever the inside (or outside) tetrahedra around an
       edge or a sample split into several blocks, relabel all blocks but the
       largest; repeat until every edge and vertex is manifold. The result
       is one closed, oriented 2-manifold whose vertices are samples.

    Samples can be left off the crust (outliers, and noisy samples that end
    up inside or outside the solid); the crust never has other vertices.

    Parameters
    ----------
    points, box_scale
        The samples and the far box, as for :func:`power_crust` (the two
        crusts start from the same Delaunay tetrahedralisation).
    manifold : bool
        Run step 5. Without it the crust is the raw boundary of step 4.
    return_labels : bool
        Also return the poles and their labels.

    Returns
    -------
    mesh : Mesh
        The crust, faces oriented outward. Its vertices are those input rows
        (exactly) that lie on it, in increasing row order.
    poles, labels : (p, 3) float64, (p,) int64
        Only with ``return_labels``: the poles (circumcentres of the pole
        tetrahedra without a box corner) and their final labels, +1 inside,
        -1 outside.

    See Also
    --------
    power_crust : the greedy labelling of the poles and a power-diagram crust.

    References
    ----------
    Kolluri, R., Shewchuk, J. R., O'Brien, J. F. "Spectral surface
    reconstruction from noisy point clouds", *Proceedings of the Symposium on
    Geometry Processing* 2004, 11-21, DOI 10.1145/1057432.1057434.
    """
    from volvis_ref.mesh import Mesh

    pts = _check_points(points)
    box_scale = as_scalar(box_scale, name="box_scale", low=1.0)
    for name, flag in (("manifold", manifold), ("return_labels", return_labels)):
        if not isinstance(flag, (bool, np.bool_)):
            raise TypeError(f"{name} must be a bool, got {type(flag).__name__}")
    n = pts.shape[0]
    d = _polar(pts, box_scale)
    simplices, neighbors = d["simplices"], d["neighbors"]
    outer = (simplices >= n).any(axis=1)
    pole_tets, pole_labels, _ = _pole_labels(d, n)
    inside = _tet_labels(d, n, pole_tets, pole_labels) & ~outer
    if manifold:
        inside = _make_manifold(inside, simplices, neighbors, outer)
    faces = _crust_faces(inside, simplices, neighbors, d["allp"])
    used, local = np.unique(faces, return_inverse=True)
    mesh = Mesh(pts[used], local.reshape(-1, 3).astype(np.int64))
    if return_labels:
        centres = d["centres"][pole_tets] * d["size"] + d["centre"]
        return mesh, centres, np.where(inside[pole_tets], 1, -1).astype(np.int64)
    return mesh
