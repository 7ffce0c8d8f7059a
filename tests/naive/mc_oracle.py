"""Independent topology oracle for marching cubes.

Truth without any marching-cubes table: the trilinear interpolant ``f`` of a
small volume is resampled finely, and the topology of the solid

    S = {x in box : f(x) >= level}

is read off the fine voxel set. Nothing here imports
:mod:`volvis_ref.contour` (the tests do, to compare).

Oracle
------
*Resampling.* Each cube of the grid is cut into ``n`` steps per axis
(``n >= 30``, odd) and the interpolant is sampled at the positions ``m / n``,
box corners, edges and faces included (so a corner's small blob always holds
its corner sample); odd ``n`` keeps samples off the cube centres and face
centres, where symmetric saddles sit. Trilinear interpolation is separable,
so the fine array is the volume multiplied by a linear-interpolation matrix
along each axis. A sample is *inside* when ``f >= level``; were any sample
exactly at the level the offset is perturbed (``level`` is moved by a
generic amount far below the sampling's resolution).

*Topology of the voxel set.* The inside samples are read as closed unit
cubes; their union is a cubical complex whose Euler characteristic is
``V - E + F - C`` (distinct vertices, edges, squares, cubes of the complex).
Its connected components are the 26-connected components of the inside
samples; the complement of the union is the 6-connected set of outside
samples, and its bounded components (those not touching the border of the
sample array) are the cavities. So the complex gives ``b0`` (26-components),
``b2`` (cavities) and ``b1 = b0 + b2 - chi``: the Betti numbers of S.

Comparison with a mesh
----------------------
Our mesh of the volume is not closed: it ends on the box. Instead of
clipping, the volume is padded by one layer of a value below the level and
contoured: the mesh is then closed, and it is the boundary of the solid
``W = {g >= level}`` of the padded field ``g``. In the padding, ``g`` at a
point is ``w f(p) + (1 - w) c`` where ``p`` is the nearest point of the box,
``c < level`` the padding value and ``w`` a product of ``(1 - d_a)`` over the
outward offsets ``d_a``, which increases as the point is moved towards ``p``;
so moving every padding point towards the box keeps it inside W, and W
deformation retracts onto S: they have the same Betti numbers. W is a compact
domain of R^3, so its boundary surface has

- ``chi(dW) = 2 chi(W) = 2 chi(S)`` (a closed 3-manifold with boundary), and
- ``b0(dW) = b0(S) + b2(S)`` (Alexander duality: the bounded components of
  the complement of W are its cavities, each bounded by one surface).

A correct closed mesh of the padded volume has exactly these two numbers as
its number of components and Euler characteristic (``Mesh.n_components``,
``Mesh.euler_characteristic``); a torus instead of a sphere changes chi by 2,
a split or merged piece changes the component count. Per-surface genera are
not compared (only their sum, ``b1``).

*Resolution.* A feature of the interpolant thinner than a fine voxel (a
tunnel through a saddle just above the level) can be missed by the
sampling; a disagreement is therefore re-checked at finer ``n`` (61, 121) and
only a disagreement that persists at the finest sampling counts. (The
converse risk, a coarse sampling that misses a feature and so happens to
agree with a wrong mesh, needs the mesh to be wrong in exactly the way the
sampling is; magnitudes in the tests keep features several samples wide.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage


@dataclass(frozen=True)
class SolidTopology:
    """Betti numbers of a solid and what its boundary surface must have."""
    b0: int
    b1: int
    b2: int
    chi: int

    @property
    def surface_components(self) -> int:
        """Components of the boundary surface of the (padded) solid."""
        return self.b0 + self.b2

    @property
    def surface_chi(self) -> int:
        """Euler characteristic of the boundary surface."""
        return 2 * self.chi


def _interp_matrix(n_nodes: int, n: int) -> np.ndarray:
    """(n * (n_nodes - 1) + 1, n_nodes) linear-interpolation weights at the
    fine positions m / n."""
    m = n * (n_nodes - 1) + 1
    x = np.arange(m) / n
    c = np.minimum(np.floor(x).astype(np.int64), n_nodes - 2)
    t = x - c
    a = np.zeros((m, n_nodes))
    a[np.arange(m), c] = 1.0 - t
    a[np.arange(m), c + 1] = t
    return a


def resample(volume, n: int) -> np.ndarray:
    """Trilinear interpolant of ``volume`` at the points ``index / n``:
    shape ``(n * (ni - 1) + 1, n * (nj - 1) + 1, n * (nk - 1) + 1)``."""
    v = np.asarray(volume, dtype=np.float64)
    if v.ndim != 3 or min(v.shape) < 2:
        raise ValueError("volume must be 3D with at least 2 samples per axis")
    a, b, c = (_interp_matrix(s, n) for s in v.shape)
    out = np.tensordot(a, v, axes=(1, 0))            # (I, nj, nk)
    out = np.tensordot(out, b, axes=(1, 1))          # (I, nk, J)
    out = np.tensordot(out, c, axes=(1, 1))          # (I, J, K)
    return out


def cubical_euler(inside: np.ndarray) -> int:
    """Euler characteristic ``V - E + F - C`` of the union of closed unit
    cubes, one per True voxel."""
    p = np.pad(np.asarray(inside, dtype=bool), 1)
    # cells of the complex at half-integer offsets: an element is present
    # when any voxel around it is; along each axis "around" means the two
    # voxels (axis where the element has extent 0) or just one (extent 1)
    def any_around(dims):
        out = p
        for ax in dims:
            sl0 = [slice(None)] * 3
            sl1 = [slice(None)] * 3
            sl0[ax] = slice(0, -1)
            sl1[ax] = slice(1, None)
            out = out[tuple(sl0)] | out[tuple(sl1)]
        return int(np.count_nonzero(out))
    n_c = int(np.count_nonzero(p))
    n_f = sum(any_around([a]) for a in range(3))
    n_e = sum(any_around([a, b]) for a, b in ((0, 1), (0, 2), (1, 2)))
    n_v = any_around([0, 1, 2])
    return n_v - n_e + n_f - n_c


def voxel_topology(inside: np.ndarray) -> SolidTopology:
    """Betti numbers of the union of closed cubes of the True voxels."""
    inside = np.asarray(inside, dtype=bool)
    chi = cubical_euler(inside)
    _, b0 = ndimage.label(inside, structure=np.ones((3, 3, 3), dtype=bool))
    out_lab, n_out = ndimage.label(np.pad(~inside, 1, constant_values=True),
                                   structure=ndimage.generate_binary_structure(3, 1))
    # the padded border is one outside component, the unbounded one
    b2 = n_out - 1 if n_out else 0
    b1 = b0 + b2 - chi
    return SolidTopology(int(b0), int(b1), int(b2), int(chi))


def solid_topology(volume, level: float = 0.0, *, n: int = 31) -> SolidTopology:
    """Topology of ``{f >= level}`` within the box of ``volume`` for the
    trilinear interpolant ``f``, from ``n`` samples per cube and axis."""
    if n < 3 or n % 2 == 0:
        raise ValueError("n must be odd and at least 3")
    fine = resample(volume, n) - float(level)
    if np.any(fine == 0.0):
        # a sample exactly at the level: move the level by a generic amount
        scale = float(np.max(np.abs(fine))) or 1.0
        fine = fine - scale * 1.234567e-9
    return voxel_topology(fine >= 0.0)


def pad_volume(volume, level: float = 0.0) -> np.ndarray:
    """``volume`` with one layer of a value below ``level`` around it."""
    v = np.asarray(volume, dtype=np.float64)
    low = min(float(np.min(v)), float(level)) - 1.0
    return np.pad(v, 1, constant_values=low)


def mesh_topology(volume, level: float = 0.0, *, method: str = "topological"):
    """(components, chi, watertight) of our marching cubes mesh of the padded
    volume."""
    from volvis_ref.contour import marching_cubes
    m = marching_cubes(pad_volume(volume, level), level, method=method, normals=False)
    if m.n_faces == 0:
        return 0, 0, True
    return m.n_components(), m.euler_characteristic(), bool(m.is_watertight())


@dataclass(frozen=True)
class Verdict:
    """Outcome of :func:`check`."""
    agree: bool
    ours: tuple           # (components, chi) of our mesh
    oracle: tuple         # (components, chi) the oracle predicts
    n: int                # finest sampling used
    watertight: bool


def check(volume, level: float = 0.0, *, method: str = "topological",
          ns=(31, 61, 121)) -> Verdict:
    """Compare our mesh's topology with the oracle's, refining the oracle's
    sampling while they disagree.

    Only finer samplings can overrule a disagreement, so ``ns`` must start
    fine enough to be trusted: a coarse sampling can join two pieces that
    nearly touch or cut a thin neck, and then agree with a wrong mesh. The
    tests start at 61 samples per cube edge for volumes, 121 for single cubes.
    """
    comps, chi, tight = mesh_topology(volume, level, method=method)
    ours = (comps, chi)
    topo = None
    for n in ns:
        topo = solid_topology(volume, level, n=n)
        pred = (topo.surface_components, topo.surface_chi)
        if pred == ours and tight:
            return Verdict(True, ours, pred, n, tight)
    return Verdict(False, ours, pred, ns[-1], tight)


def random_volumes(count: int, shape=(4, 4, 4), seed: int = 0):
    """``count`` volumes of values uniform in [-1, 1] (level 0), one
    generator per volume so any volume is reproduced by ``(seed, index)``."""
    for idx in range(count):
        rng = np.random.default_rng([seed, idx])
        yield idx, rng.uniform(-1.0, 1.0, shape)


def lorensen_wrong(volume, level: float = 0.0, *, n: int = 31) -> bool:
    """True when the classic table's mesh (padded, as in :func:`check`) does
    not have the oracle's topology or is not closed."""
    comps, chi, tight = mesh_topology(volume, level, method="lorensen")
    topo = solid_topology(volume, level, n=n)
    return not (tight and (comps, chi) == (topo.surface_components, topo.surface_chi))
