"""Assignment "marching-cubes" (lesson 04): the case index of every cube, the
vertex on a bipolar edge, the asymptotic decider on an ambiguous face, a
whole marching cubes with the classic table, and one with the asymptotic
decider that must be watertight where the classic table leaves holes.

Unit spacing, origin 0; a grid point is positive when its value is
``>= level``. The eight corners of cube ``(i, j, k)`` are numbered in VTK
order (bottom face counter-clockwise, then the top face), corner ``v`` at
offset ``VTK_CORNERS[v]`` from ``(i, j, k)``:

======  ==========  ======  ==========
corner  offset      corner  offset
======  ==========  ======  ==========
0       (0, 0, 0)   4       (0, 0, 1)
1       (1, 0, 0)   5       (1, 0, 1)
2       (1, 1, 0)   6       (1, 1, 1)
3       (0, 1, 0)   7       (0, 1, 1)
======  ==========  ======  ==========

Bit ``v`` of the case index is set when corner ``v`` is positive.
(``volvis_ref.contour.mc_tables`` numbers corners differently, in C order;
the references below do not use it.) Edge ``e`` joins the corners
``VTK_EDGES[e]``; the lesson gives the classic table ``MC_TRIANGLES`` in that
numbering.

``marching_cubes(volume, level)`` returns ``(vertices, faces)`` on the unit
grid and is compared as a mesh (Hausdorff distance, area, topology) with
``volvis_ref.contour.marching_cubes``; its cases have no ambiguous face and no
interior ambiguity, so any consistent classic table gives the reference's
topology: the visible surfaces (:data:`VISIBLE_MESH_CASES`) are checked by a
test, the hidden ones (:data:`HIDDEN_MESH_CASES`, drawn per student) are
redrawn until the ``"lorensen"``, ``"asymptotic"`` and ``"topological"``
methods agree on them (:func:`unambiguous`). The comparator also checks the
orientation: faces wound so that ``cross(v1 - v0, v2 - v0)`` points towards
lower values, like the reference's (a reversed winding, or a table whose
complemented cases are not flipped, fails).

``marching_cubes_asymptotic(volume, level)`` is the same with the asymptotic
decider on every ambiguous face, compared the same way with the
``"asymptotic"`` method of ``volvis_ref.contour.marching_cubes``. Its cases
are the opposite of the classic task's: smoothed noise, padded with a low
value, drawn until the classic table leaves holes there
(:func:`needs_the_decider`) while the decided surface is closed and the
``"topological"`` method (which also resolves the inside of a cube) gives it
the same topology, so any triangulation that makes the faces' decisions and
adds no tunnel inside a cube gets the reference's topology. One visible and
one hidden case hold grid values exactly at the level (uint8, whole-number
level). The orientation is judged as a whole (:class:`ClosedMeshComparator`).

Inputs are not always float64: cases give uint8 volumes (CT-like data, where
``f1 - f0`` wraps around unless converted), other integer dtypes and float32
(where comparing with the level must be done in float64), and grid values
exactly at the level (inside: ``>= level``), including a peak that only touches
the level at one grid point.
"""

from __future__ import annotations

import numpy as np

from autograder import compare
from autograder.assignments import Assignment, Task, case, hidden_case, random_case

VTK_CORNERS = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                        [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], dtype=np.int64)
VTK_EDGES = np.array([[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4],
                      [0, 4], [1, 5], [2, 6], [3, 7]], dtype=np.int64)


def _mc_case_index(volume, level):
    f = np.asarray(volume, dtype=np.float64)
    ni, nj, nk = f.shape
    out = np.zeros((ni - 1, nj - 1, nk - 1), dtype=np.int64)
    for v, (a, b, c) in enumerate(VTK_CORNERS):
        corner = f[a:ni - 1 + a, b:nj - 1 + b, c:nk - 1 + c]
        out |= (corner >= level).astype(np.int64) << v
    return out


def _mc_edge_vertex(p0, p1, f0, f1, level):
    p0 = np.asarray(p0, dtype=np.float64)
    p1 = np.asarray(p1, dtype=np.float64)
    f0 = np.asarray(f0, dtype=np.float64)
    f1 = np.asarray(f1, dtype=np.float64)
    t = (level - f0) / (f1 - f0)
    return p0 + t[:, None] * (p1 - p0)


def _face_saddle_decider(f00, f10, f11, f01, level):
    # shifted values; the positive diagonal is joined when its product wins
    a, b, c, d = (np.asarray(x, dtype=np.float64) - level for x in (f00, f10, f11, f01))
    first_positive = a >= 0
    return np.where(first_positive, a * c >= b * d, b * d >= a * c)


def _ambiguous_faces(rng, n, level=0.0):
    """n random faces whose diagonals alternate in sign around ``level``."""
    mag = rng.uniform(0.05, 2.0, (n, 4))
    sign = np.where(rng.random(n) < 0.5, 1.0, -1.0)[:, None] * np.array([1.0, -1.0, 1.0, -1.0])
    f = level + sign * mag
    return dict(f00=f[:, 0], f10=f[:, 1], f11=f[:, 2], f01=f[:, 3], level=level)


def _edges(rng, n, level=0.0):
    """n random bipolar edges of the unit grid (p1 = p0 + a unit step)."""
    p0 = rng.integers(0, 10, (n, 3)).astype(np.float64)
    p1 = p0 + np.eye(3)[rng.integers(0, 3, n)]
    f0 = level + rng.uniform(0.01, 2.0, n) * np.where(rng.random(n) < 0.5, 1.0, -1.0)
    f1 = level - np.sign(f0 - level) * rng.uniform(0.01, 2.0, n)
    return dict(p0=p0, p1=p1, f0=f0, f1=f1, level=level)


def _marching_cubes(volume, level):
    import volvis_ref as vr

    return vr.contour.marching_cubes(np.asarray(volume, dtype=np.float64), level,
                                     normals=False)


def _grid(shape):
    return np.stack(np.meshgrid(*[np.arange(float(n)) for n in shape], indexing="ij"), -1)


def _ball(shape=(12, 12, 12), center=(5.4, 5.6, 5.3), radius=4.3):
    return radius - np.linalg.norm(_grid(shape) - center, axis=-1)


def _torus(shape=(16, 15, 12), center=(7.3, 7.1, 5.6), big=4.6, small=2.1):
    p = _grid(shape) - center
    return small - np.hypot(np.hypot(p[..., 0], p[..., 1]) - big, p[..., 2])


def topology(mesh) -> tuple:
    """What the mesh comparator checks beyond geometry."""
    return (mesh.euler_characteristic(), mesh.n_components(), len(mesh.boundary_loops()),
            mesh.is_manifold())


def unambiguous(volume, level) -> bool:
    """Whether every marching-cubes method gives the surface the same topology."""
    import volvis_ref as vr

    keys = {topology(vr.contour.marching_cubes(volume, level, method=m, normals=False))
            for m in ("lorensen", "asymptotic", "topological")}
    return len(keys) == 1


def _random_tangle(rng):
    """Tangle cubes (genus 5) with a random centre, scale and offset."""
    n = int(rng.integers(20, 23))
    while True:
        centre = (n - 1) / 2.0 + rng.uniform(-0.5, 0.5, 3)
        p = (_grid((n, n, n)) - centre) / rng.uniform(3.3, 3.6)
        volume = -(np.sum(p ** 4 - 5 * p ** 2, axis=-1) + rng.uniform(11.5, 12.1))
        if unambiguous(volume, 0.0) and topology(_marching_cubes(volume, 0.0)) == (-8, 1, 0, True):
            return dict(volume=volume, level=0.0)


def _random_ellipsoid(rng):
    while True:
        shape = rng.integers(11, 16, 3)
        centre = (shape - 1) / 2.0 + rng.uniform(-1.0, 1.0, 3)
        room = np.minimum(centre, shape - 1 - centre) - 0.7
        radii = rng.uniform(0.55, 1.0, 3) * room
        volume = 1.0 - np.sum(((_grid(tuple(shape)) - centre) / radii) ** 2, axis=-1)
        if unambiguous(volume, 0.0):
            return dict(volume=volume, level=0.0)


def _random_cut_by_the_border(rng):
    """A sphere about a corner of the grid: an open surface cut by three border faces."""
    while True:
        shape = rng.integers(11, 15, 3)
        corner = np.where(rng.random(3) < 0.5, 0.0, shape - 1.0)
        centre = corner + rng.uniform(-0.5, 0.5, 3)
        radius = rng.uniform(5.0, shape.min() - 2.0)
        volume = -np.linalg.norm(_grid(tuple(shape)) - centre, axis=-1)
        if unambiguous(volume, -radius):
            return dict(volume=volume, level=float(-radius))


def _integer_ball(shape=(11, 11, 11), centre=(5, 5, 5), radius2=17):
    """Whole numbers ``radius2 - |p - centre|^2``: 48 grid points exactly at the level 0."""
    return radius2 - np.sum((_grid(shape) - centre) ** 2, axis=-1)


def _ct_ball(shape=(12, 13, 11), centre=(5.6, 6.3, 5.2)):
    """A uint8 "CT scan" of a ball: 230 at the centre, falling off by 35 per unit."""
    d = np.linalg.norm(_grid(shape) - centre, axis=-1)
    return np.clip(np.round(230 - 35 * d), 0, 255).astype(np.uint8)


def _peak_at_the_level(shape=(12, 11, 10), centre=(3.4, 5.2, 4.6), radius=3.1, top=(8, 5, 5)):
    """A ball and, apart from it, a peak whose top grid point is exactly at the level:
    the top is inside (``>= level``), a closed surface of zero area around one point."""
    g = _grid(shape)
    ball = radius - np.linalg.norm(g - centre, axis=-1)
    return np.maximum(ball, -0.7 * np.sum(np.abs(g - top), axis=-1))


def _random_peaks(rng):
    """A random ellipsoid and one to three peaks touching the level at a grid point."""
    while True:
        shape = rng.integers(12, 16, 3)
        centre = rng.uniform(3.5, 4.5, 3)
        radii = rng.uniform(2.0, 3.0, 3)
        g = _grid(tuple(shape))
        volume = 1.0 - np.sum(((g - centre) / radii) ** 2, axis=-1)
        for _ in range(int(rng.integers(1, 4))):
            top = rng.integers(1, shape - 1)
            volume = np.maximum(volume, -rng.uniform(0.3, 2.0) * np.sum(np.abs(g - top), axis=-1))
        level = 0.0
        if (np.count_nonzero(volume == level) >= 1 and unambiguous(volume, level)
                and _marching_cubes(volume, level).n_components() >= 2):
            return dict(volume=volume, level=level)


def _float32_torus():
    return _torus().astype(np.float32)


def _random_at_the_level(rng):
    """Whole-number values ``r2 - |p - c|^2`` (integer centre): many grid points
    exactly at the level, in a random integer dtype or float64."""
    dtype = rng.choice(["float64", "int64", "int32", "int16"])
    while True:
        shape = rng.integers(9, 14, 3)
        centre = rng.integers(3, shape - 3)
        room = int(np.min(np.minimum(centre, shape - 1 - centre)))
        radius2 = int(rng.integers(5, room * room))
        volume = radius2 - np.sum((_grid(tuple(shape)) - centre) ** 2, axis=-1)
        level = float(rng.integers(-2, 1))
        if np.count_nonzero(volume == level) >= 6 and unambiguous(volume, level):
            return dict(volume=volume.astype(dtype), level=level)


def _random_uint8(rng):
    """A uint8 ellipsoid, high inside, at a level between two whole numbers: the
    values fall along half of the edges (f1 - f0 wraps around in uint8)."""
    while True:
        shape = rng.integers(10, 15, 3)
        centre = (shape - 1) / 2.0 + rng.uniform(-1.0, 1.0, 3)
        radii = rng.uniform(0.6, 1.0, 3) * (np.minimum(centre, shape - 1 - centre) - 0.7)
        r = np.sqrt(np.sum(((_grid(tuple(shape)) - centre) / radii) ** 2, axis=-1))
        volume = np.clip(np.round(rng.uniform(200, 255) * (1.0 - 0.6 * r)), 0, 255)
        level = float(rng.integers(60, 110)) + 0.5
        if unambiguous(volume, level):
            return dict(volume=volume.astype(np.uint8), level=level)


def _random_float32(rng):
    case = _random_ellipsoid(rng)
    volume = case["volume"].astype(np.float32)
    while not unambiguous(volume.astype(np.float64), 0.0):
        case = _random_ellipsoid(rng)
        volume = case["volume"].astype(np.float32)
    return dict(volume=volume, level=0.0)


#: The visible surfaces: name -> (volume maker, level).
VISIBLE_MESH_CASES = {
    "ball": (_ball, 0.0),
    "torus": (_torus, 0.0),
    "grid values exactly at the level": (_integer_ball, 0.0),
    "a peak touching the level (inside)": (_peak_at_the_level, 0.0),
    "uint8 volume (convert to float64 first)": (_ct_ball, 99.5),
    "float32 volume": (_float32_torus, 0.0),
}
#: The hidden surfaces: name -> make(rng) returning ``dict(volume=..., level=...)``.
HIDDEN_MESH_CASES = {
    "tangle (genus 5)": _random_tangle,
    "ellipsoid": _random_ellipsoid,
    "cut by the border": _random_cut_by_the_border,
    "values exactly at the level, integer dtypes": _random_at_the_level,
    "peaks touching the level": _random_peaks,
    "uint8 ellipsoid": _random_uint8,
    "float32 ellipsoid": _random_float32,
}


def _single_cube_corner7(rng):
    """One cube whose only positive corner is corner 7, at offset (0, 1, 1)."""
    level = float(rng.uniform(-1.0, 1.0))
    volume = level - rng.uniform(0.01, 1.0, (2, 2, 2))
    volume[0, 1, 1] = level + rng.uniform(0.0, 1.0)
    return dict(volume=volume, level=level)


def _random_ball(rng):
    """Squared distances from a random centre: low inside, the level between."""
    shape = rng.integers(5, 9, 3)
    centre = (shape - 1) / 2.0 + rng.uniform(-0.5, 0.5, 3)
    return dict(volume=np.sum((_grid(tuple(shape)) - centre) ** 2, axis=-1),
                level=float(rng.uniform(1.0, 4.0)))


def _f0_at_the_level(rng):
    n = int(rng.integers(2, 10))
    edges = _edges(rng, n, level=float(rng.uniform(-2.0, 2.0)))
    edges["f0"] = np.full(n, edges["level"])
    edges["f1"] = edges["level"] + rng.uniform(0.5, 3.0, n) * rng.choice([-1.0, 1.0], n)
    return edges


def _faces_saddle_at_the_level(rng):
    """Ambiguous faces whose diagonal products are equal: joined (binary fractions, exact).

    With shifted values ``a, b, c, d = f - level`` and ``a c = b d`` the saddle
    value is exactly the level.
    """
    n = int(rng.integers(3, 12))
    level = rng.integers(-16, 17) / 8.0
    p, q = rng.integers(1, 17, (2, n)) / 8.0
    scale = 2.0 ** rng.integers(-2, 3, n)
    plus = np.stack([p, q])                      # the positive diagonal
    minus = -np.stack([q * scale, p / scale])    # its product is p q as well
    first = rng.random(n) < 0.5  # positives on (0,0)-(1,1), else on (1,0)-(0,1)
    a, c = np.where(first, plus, minus)
    b, d = np.where(first, minus, plus)
    return dict(f00=level + a, f10=level + b, f11=level + c, f01=level + d, level=float(level))


def _faces_corner_at_the_level(rng):
    """Ambiguous faces with a positive corner exactly at the level: separated."""
    n = int(rng.integers(3, 12))
    level = float(rng.uniform(-1.0, 1.0))
    above = rng.uniform(0.0, 1.0, n) * (rng.random(n) < 0.5)  # the other positive corner
    below = -rng.uniform(0.05, 1.0, (2, n))
    swap = rng.random(n) < 0.5  # which corner of the positive diagonal is at the level
    positive = np.stack([np.where(swap, above, 0.0), np.where(swap, 0.0, above)])
    first = rng.random(n) < 0.5
    a, c = np.where(first, positive, below)
    b, d = np.where(first, below, positive)
    return dict(f00=level + a, f10=level + b, f11=level + c, f01=level + d, level=level)


def _float32_near_the_level(rng):
    """float32 values within a few float32 steps of a level that float32 cannot hold:
    the comparison must be made in float64 (``float32(level)`` is not the level)."""
    while True:  # a level that rounds down to float32: float32(level) < level
        level = float(rng.uniform(-2.0, 2.0))
        if np.float64(np.float32(level)) < level:
            break
    below = np.float32(level)  # the float32 next below the level: negative
    shape = tuple(rng.integers(3, 7, 3))
    steps = rng.integers(-2, 3, shape).astype(np.float32)
    volume = below + steps * np.abs(np.spacing(below))
    volume.flat[rng.integers(0, volume.size, 3)] = below
    return dict(volume=volume.astype(np.float32), level=level)


def _integer_volume(rng):
    """Whole numbers in an integer dtype, a whole-number level: many ties."""
    dtype = rng.choice(["uint8", "int32", "int64"])
    shape = tuple(rng.integers(3, 7, 3))
    volume = rng.integers(0, 6, shape)
    return dict(volume=volume.astype(dtype), level=float(rng.integers(1, 5)))


def _uint8_edges(rng, n):
    """Bipolar grid edges with uint8 values, half of them falling from p0 to p1
    (``f1 - f0`` wraps around unless the values are converted first)."""
    p0 = rng.integers(0, 10, (n, 3))
    p1 = p0 + np.eye(3, dtype=np.int64)[rng.integers(0, 3, n)]
    level = float(rng.integers(50, 200)) + 0.5
    high = rng.integers(int(level) + 1, 256, n)
    low = rng.integers(0, int(level) + 1, n)
    up = rng.random(n) < 0.5
    f0, f1 = np.where(up, low, high), np.where(up, high, low)
    return dict(p0=p0, p1=p1, f0=f0.astype(np.uint8), f1=f1.astype(np.uint8), level=level)


def _float32_edges(rng, n):
    e = _edges(rng, n, level=float(rng.uniform(-1.0, 1.0)))
    return {k: (v.astype(np.float32) if isinstance(v, np.ndarray) else v) for k, v in e.items()}


def _f1_at_the_level(rng):
    edges = _f0_at_the_level(rng)
    edges["f0"], edges["f1"] = edges["f1"], edges["f0"]
    return edges


def _uint8_faces(rng, n):
    """Ambiguous faces of uint8 values about a level between two whole numbers: the
    products of the saddle formula overflow in uint8."""
    level = float(rng.integers(60, 190)) + 0.5
    above = rng.integers(int(level) + 1, 256, (n, 2))
    below = rng.integers(0, int(level) + 1, (n, 2))
    first = rng.random(n) < 0.5
    f00 = np.where(first, above[:, 0], below[:, 0])
    f11 = np.where(first, above[:, 1], below[:, 1])
    f10 = np.where(first, below[:, 0], above[:, 0])
    f01 = np.where(first, below[:, 1], above[:, 1])
    return dict(f00=f00.astype(np.uint8), f10=f10.astype(np.uint8), f11=f11.astype(np.uint8),
                f01=f01.astype(np.uint8), level=level)


def _float32_faces_off_the_level(rng):
    """float32 faces whose saddle is exactly ``level0`` (binary fractions), graded at
    ``level0 + 2**-30``: separated in float64, a tie if the level is rounded to float32."""
    case = _faces_saddle_at_the_level(rng)
    level0 = case["level"]
    level = level0 + 2.0 ** -30 * (1.0 if rng.random() < 0.5 else 3.0)
    out = {k: np.asarray(v, dtype=np.float32) for k, v in case.items() if k != "level"}
    return dict(out, level=float(level))


def needs_the_decider(volume, level) -> bool:
    """Whether the classic table leaves holes that the asymptotic decider closes.

    True when ``"lorensen"`` has boundary loops, ``"asymptotic"`` is closed
    and manifold, and ``"topological"`` gives the same topology as
    ``"asymptotic"`` (no interior ambiguity that changes it).
    """
    import volvis_ref as vr

    mesh = {m: vr.contour.marching_cubes(volume, level, method=m, normals=False)
            for m in ("lorensen", "asymptotic", "topological")}
    decided = topology(mesh["asymptotic"])
    return (len(mesh["lorensen"].boundary_loops()) > 0 and decided[2:] == (0, True)
            and topology(mesh["topological"]) == decided)


def _signed_volume(mesh) -> float:
    tri = mesh.vertices[mesh.faces]
    return float(np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum()) / 6.0


class ClosedMeshComparator(compare.MeshComparator):
    """The mesh comparator with the winding judged as a whole, for closed surfaces.

    Two triangulations of the same skew polygon of a cube (the decided
    cases have hexagons and larger polygons that cross a face twice) lie up
    to about half a cell apart, and a few of one's triangles face against the
    other's nearby. So the Hausdorff tolerance is larger, and the orientation
    criterion is: consistently oriented (every edge of two faces traversed
    once in each direction) and the enclosed volume ``sum det(v0, v1, v2) / 6``
    of the same sign as the reference's (normals towards lower values: outwards
    around the high regions). A reversed winding, or cases left unflipped,
    fails it.
    """

    __slots__ = ()

    def describe(self) -> str:
        return super().describe().replace(
            "the faces' normals cross(v1 - v0, v2 - v0) on the same side as the reference's "
            "nearby", "enclosing the high values with normals cross(v1 - v0, v2 - v0) "
            "pointing outwards, like the reference's")

    @staticmethod
    def _orientation(mesh, reference) -> tuple[bool, str]:
        bad_edges = compare._misoriented_edges(mesh)
        same_sign = _signed_volume(mesh) * _signed_volume(reference) > 0
        if same_sign and not bad_edges:
            return True, "orientation: consistent, normals outwards like the reference's: ok"
        problems = []
        if bad_edges:
            problems.append(f"not consistently oriented: {bad_edges} edge(s) are traversed in "
                            f"the same direction by both of their faces")
        if not same_sign:
            problems.append("the faces are wound inside out: cross(v1 - v0, v2 - v0) must point "
                            "towards lower values")
        return False, "orientation: " + "; ".join(problems)


def _marching_cubes_asymptotic(volume, level):
    import volvis_ref as vr

    return vr.contour.marching_cubes(np.asarray(volume, dtype=np.float64), level,
                                     method="asymptotic", normals=False)


def _smoothed_noise(rng, size, sigma, level, dtype="float64"):
    """Gaussian-smoothed noise, padded with a value below ``level``: many ambiguous faces."""
    from scipy.ndimage import gaussian_filter

    while True:
        shape = tuple(int(n) for n in rng.integers(size, size + 4, 3))
        noise = gaussian_filter(rng.normal(size=shape), sigma)
        noise /= noise.std()
        if dtype == "uint8":
            volume = np.clip(np.round(128 + 60 * noise), 0, 255)
            volume = np.pad(volume, 1, constant_values=0.0)
            lvl = float(np.round(128 + 60 * level)) + 0.5
        else:
            volume = np.pad(noise, 1, constant_values=-10.0)
            lvl = level
        volume = volume.astype(dtype)
        if needs_the_decider(volume.astype(np.float64), lvl):
            return dict(volume=volume, level=lvl)


def _noise_with_ties(rng):
    """uint8 smoothed noise in a narrow range and a whole-number level: dozens of grid
    points exactly at the level (inside, ``>= level``)."""
    from scipy.ndimage import gaussian_filter

    while True:
        shape = tuple(int(n) for n in rng.integers(10, 14, 3))
        noise = gaussian_filter(rng.normal(size=shape), 1.0)
        noise /= noise.std()
        volume = np.pad(np.clip(np.round(128 + 12 * noise), 0, 255), 1, constant_values=0.0)
        level = float(np.round(128 + 12 * rng.uniform(-0.3, 0.3)))
        if np.count_nonzero(volume == level) >= 10 and needs_the_decider(volume, level):
            return dict(volume=volume.astype(np.uint8), level=level)


_SINGLE = np.zeros((2, 2, 2))
_SINGLE[1, 0, 0] = 1.0                      # corner 1 only: case 2
_TOP = np.zeros((2, 2, 2))
_TOP[:, :, 1] = 1.0                         # corners 4..7: case 240
_TIES = np.array([[[0.5, 0.0, 1.0], [0.5, 0.5, 0.0]], [[0.0, 0.5, 0.2], [1.0, 0.5, 0.5]],
                  [[0.5, 0.49, 0.5], [0.0, 0.51, 0.5]]])  # many corners exactly at 0.5

ASSIGNMENT = Assignment(
    "marching-cubes", lesson="04",
    title="Marching cubes: case indices, edge vertices, the asymptotic decider, watertight "
          "surfaces", tasks=[
        Task("mc_case_index(volume, level)", reference=_mc_case_index, compare=compare.EXACT,
             cases=[
            case("corner 1 only", volume=_SINGLE, level=0.5),
            case("top face", volume=_TOP, level=0.5),
            case("values at the level are positive", volume=_TIES, level=0.5),
            random_case("random", seed=40, make=lambda rng: dict(
                volume=rng.random((4, 5, 3)), level=0.5)),
            random_case("uint8 volume, whole-number level", seed=41, make=lambda rng: dict(
                volume=rng.integers(0, 4, (4, 3, 5)).astype(np.uint8), level=2.0)),
            random_case("float32 volume just below the level", seed=43,
                        make=_float32_near_the_level),
            hidden_case("corner 7 only", make=_single_cube_corner7),
            hidden_case("values equal to the level are positive", make=lambda rng: (
                lambda level: dict(volume=np.full(tuple(rng.integers(2, 6, 3)), level),
                                   level=level))(float(rng.uniform(-2.0, 2.0)))),
            hidden_case("a ball (inside is low: level below)", make=_random_ball),
            hidden_case("random, larger", make=lambda rng: dict(
                volume=rng.normal(size=tuple(rng.integers(4, 9, 3))),
                level=float(rng.uniform(-0.5, 0.5)))),
            hidden_case("integer volume, ties", make=_integer_volume),
            hidden_case("float32 volume near the level", make=_float32_near_the_level),
        ], hint="compare in float64 (np.asarray(volume, dtype=np.float64)): float32 and "
                "integer volumes too; bit v is set when the corner at offset VTK_CORNERS[v] "
                "is >= level: (0,0,0),(1,0,0),(1,1,0),(0,1,0),(0,0,1),(1,0,1),(1,1,1),"
                "(0,1,1); int64 of shape (ni-1, nj-1, nk-1)"),
        Task("mc_edge_vertex(p0, p1, f0, f1, level)", reference=_mc_edge_vertex,
             compare=compare.arrays(rtol=0.0, atol=1e-12), cases=[
            case("midpoint", p0=[[0.0, 0.0, 0.0]], p1=[[1.0, 0.0, 0.0]], f0=[-1.0],
                 f1=[1.0], level=0.0),
            case("a quarter along k", p0=[[2.0, 3.0, 4.0]], p1=[[2.0, 3.0, 5.0]],
                 f0=[1.0], f1=[5.0], level=2.0),
            random_case("random edges", seed=42, make=lambda rng: _edges(rng, 30)),
            random_case("f0 at the level: the vertex is p0", seed=44,
                        make=_f0_at_the_level),
            random_case("f1 at the level: the vertex is p1", seed=46,
                        make=_f1_at_the_level),
            random_case("uint8 values, integer points", seed=47,
                        make=lambda rng: _uint8_edges(rng, 20)),
            random_case("float32 inputs", seed=48, make=lambda rng: _float32_edges(rng, 20)),
            hidden_case("f0 equals the level: the vertex is p0", make=_f0_at_the_level),
            hidden_case("f1 equals the level: the vertex is p1", make=_f1_at_the_level),
            hidden_case("uint8 values falling along the edge", make=lambda rng: _uint8_edges(
                rng, int(rng.integers(10, 40)))),
            hidden_case("float32 inputs, another level", make=lambda rng: _float32_edges(
                rng, int(rng.integers(10, 40)))),
            hidden_case("random edges, another level", make=lambda rng: _edges(
                rng, 50, level=float(rng.uniform(-1.0, 1.0)))),
            hidden_case("decreasing along the edge", make=lambda rng: (lambda level: dict(
                p0=rng.normal(size=(20, 3)), p1=rng.normal(size=(20, 3)),
                f0=level + rng.uniform(1, 2, 20), f1=level - rng.uniform(1, 2, 20),
                level=level))(float(rng.uniform(-1.0, 1.0)))),
        ], hint="convert everything to float64 first (uint8 values wrap around in f1 - f0; "
                "float32 stays float32); t = (level - f0) / (f1 - f0) is measured from p0: "
                "p0 + t (p1 - p0), shape (n, 3)"),
        Task("face_saddle_decider(f00, f10, f11, f01, level)", reference=_face_saddle_decider,
             compare=compare.EXACT, cases=[
            case("strong positive diagonal: joined", f00=[3.0], f10=[-1.0], f11=[3.0],
                 f01=[-1.0], level=0.0),
            case("weak positive diagonal: separated", f00=[0.5], f10=[-2.0], f11=[0.5],
                 f01=[-2.0], level=0.0),
            random_case("random ambiguous faces", seed=45,
                        make=lambda rng: _ambiguous_faces(rng, 40)),
            case("a corner at the level counts as inside: separated", f00=[0.5, 2.0],
                 f10=[-1.0, -0.25], f11=[2.0, 0.5], f01=[0.0, -1.0], level=0.5),
            case("three saddles exactly at the level: joined", f00=[1.5, -0.5, 0.375],
                 f10=[-0.25, 1.0, 0.0], f11=[0.75, -1.0, 0.75], f01=[-1.0, 1.5, 0.0],
                 level=0.25),
            random_case("uint8 values (products overflow)", seed=49,
                        make=lambda rng: _uint8_faces(rng, 30)),
            random_case("float32 values, level off the float32 grid", seed=50,
                        make=_float32_faces_off_the_level),
            hidden_case("saddle exactly at the level: joined",
                        make=_faces_saddle_at_the_level),
            hidden_case("a corner at the level is positive",
                        make=_faces_corner_at_the_level),
            hidden_case("random ambiguous faces, another level", make=lambda rng:
                        _ambiguous_faces(rng, 60, level=float(rng.uniform(-1.0, 1.0)))),
            hidden_case("uint8 values", make=lambda rng: _uint8_faces(
                rng, int(rng.integers(20, 50)))),
            hidden_case("float32 values near a tie", make=_float32_faces_off_the_level),
        ], hint="convert to float64 first (uint8 products overflow, float32 rounds the "
                "level); the saddle of the bilinear interpolant is (f00 f11 - f10 f01) / "
                "(f00 + f11 - f10 - f01); return saddle >= level (bool), or compare the "
                "products of the diagonals of the shifted values f - level"),
        Task("marching_cubes(volume, level)", reference=_marching_cubes,
             compare=compare.meshes(hausdorff_tol=0.25, area_rtol=0.02, topology=True),
             points=2.0, dtype=False, time_limit=30.0, cases=[
            *(case(name, volume=make(), level=level)
              for name, (make, level) in VISIBLE_MESH_CASES.items()),
            *(hidden_case(name, make=make) for name, make in HIDDEN_MESH_CASES.items()),
        ], hint="convert the volume to float64 first (uint8 values wrap around in f1 - f0); "
                "faces wound so that cross(v1 - v0, v2 - v0) points towards lower values "
                "(the table's order; its complements are flipped); "
                "one vertex per bipolar grid edge, shared by the cubes around it (number "
                "them once per axis), then the triangles of MC_TRIANGLES[case] of each cube, "
                "as indices into the shared vertices"),
        Task("marching_cubes_asymptotic(volume, level)", reference=_marching_cubes_asymptotic,
             compare=ClosedMeshComparator(hausdorff_tol=0.6, area_rtol=0.02, topology=True),
             points=2.0, dtype=False, time_limit=30.0, cases=[
            random_case("smoothed noise: the classic table leaves holes", seed=51,
                        make=lambda rng: _smoothed_noise(rng, 10, 1.0, 0.0)),
            random_case("finer noise, another level", seed=52,
                        make=lambda rng: _smoothed_noise(rng, 12, 0.8, 0.3)),
            random_case("uint8 noise (convert to float64 first)", seed=53,
                        make=lambda rng: _smoothed_noise(rng, 10, 0.9, 0.2, "uint8")),
            random_case("float32 noise", seed=54,
                        make=lambda rng: _smoothed_noise(rng, 9, 1.0, -0.2, "float32")),
            random_case("grid values exactly at the level (inside)", seed=55,
                        make=_noise_with_ties),
            hidden_case("smoothed noise", make=lambda rng: _smoothed_noise(
                rng, 11, float(rng.uniform(0.8, 1.2)), float(rng.uniform(-0.3, 0.3)))),
            hidden_case("many ambiguous faces", make=lambda rng: _smoothed_noise(
                rng, 13, 0.7, float(rng.uniform(-0.2, 0.2)))),
            hidden_case("uint8 noise, another level", make=lambda rng: _smoothed_noise(
                rng, 10, 1.0, float(rng.uniform(-0.3, 0.3)), "uint8")),
            hidden_case("float32 noise, another level", make=lambda rng: _smoothed_noise(
                rng, 10, 0.9, float(rng.uniform(-0.3, 0.3)), "float32")),
            hidden_case("values exactly at the level", make=_noise_with_ties),
        ], hint="on every face with four bipolar edges decide with face_saddle_decider: "
                "joined, the segments cut off the two outside corners; separated, the two "
                "inside corners. Chain each cube's face segments into closed polygons (a "
                "polygon of six or more vertices crossing an ambiguous face: triangulate it "
                "around its centroid) and wind them as marching_cubes does"),
    ],
)
