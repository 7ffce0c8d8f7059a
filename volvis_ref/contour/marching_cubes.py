"""Marching cubes: isosurfaces of a 3D scalar field sampled on a uniform grid."""

from __future__ import annotations

import numpy as np

from volvis_ref._geometry import resolve
from volvis_ref._validate import as_choice, as_scalar, describe

__all__ = ["marching_cubes", "MarchingCubesMemoryError"]

_METHODS = ("topological", "asymptotic", "lorensen")

#: Slabs are split into this many contiguous chunks of work (a constant, so
#: the output never depends on the number of threads).
_N_CHUNKS = 32


class MarchingCubesMemoryError(MemoryError):
    """The output (or the per-cube work array) does not fit in memory.

    A :class:`MemoryError`, so ``except MemoryError`` catches it; ``.nbytes``
    is the number of bytes that could not be allocated.
    """

    def __init__(self, message: str, nbytes: int):
        super().__init__(message)
        self.nbytes = int(nbytes)


def _allocate(shape, dtype, what: str, total_hint: int | None = None, zero: bool = False):
    try:
        # np.zeros maps zero pages lazily: only the cubes written cost memory
        return np.zeros(shape, dtype=dtype) if zero else np.empty(shape, dtype=dtype)
    except MemoryError:
        nbytes = int(np.prod(shape, dtype=np.float64) * np.dtype(dtype).itemsize)
        need = nbytes if total_hint is None else total_hint
        raise MarchingCubesMemoryError(
            f"marching_cubes needs {need / 2**20:.1f} MiB for {what} "
            f"(array of shape {tuple(int(x) for x in shape)}, {np.dtype(dtype)}) and the "
            f"allocation failed; contour a sub-volume or a coarser grid", need) from None


def _level_in(dtype, level: float):
    """The smallest finite value of ``dtype`` that is ``>= level``: for every
    finite ``x`` of that dtype, ``x >= level`` exactly when ``x >= result``
    (lets the sign scan compare float32 data without converting it)."""
    if dtype == np.float64:
        return np.float64(level)
    big = float(np.finfo(dtype).max)
    if level > big:
        return dtype.type(np.inf)          # no finite x reaches it
    if level < -big:
        return dtype.type(-big)
    t = dtype.type(level)
    if float(t) < level:
        t = np.nextafter(t, dtype.type(np.inf))
    return t


def _as_mask(mask, shape):
    from volvis_ref.contour import _mc_kernels

    if mask is None:
        return _mc_kernels.MASK_NONE, np.ones((1, 1, 1), dtype=np.bool_)
    arr = np.asarray(mask)
    if arr.dtype != np.bool_:
        raise TypeError(f"mask must be an array of bool, got {describe(arr)}")
    cubes = tuple(n - 1 for n in shape)
    if arr.shape == tuple(shape):
        return _mc_kernels.MASK_POINTS, np.ascontiguousarray(arr)
    if arr.shape == cubes:
        return _mc_kernels.MASK_CUBES, np.ascontiguousarray(arr)
    raise ValueError(f"mask must have the shape of volume {tuple(shape)} (one flag per "
                     f"grid point) or {cubes} (one per cube), got {describe(arr)}")


def _trusted_mesh(vertices, faces, normals):
    """A Mesh around freshly made arrays, without Mesh's copies and checks
    (the kernels wrote every element: finite vertices, faces in range)."""
    from volvis_ref.mesh import Mesh

    return Mesh._from_kernel(vertices, faces, normals)


def marching_cubes(volume, level, *, spacing=None, origin=None, method="topological",
                   normals=True, mask=None, grid=None):
    """Isosurface of a 3D scalar field by marching cubes.

    Parameters
    ----------
    volume : (ni, nj, nk) array_like of float, or Field
        Samples at grid points, indexed ``[i, j, k]``, at least 2 along each
        axis. float32 and float64 are read as they are (not copied, in C or
        Fortran order); integers and booleans are converted to float64. NaN
        marks missing samples (see Notes); infinity is rejected. A
        :class:`~volvis_ref.field.Field` brings its own spacing and origin.
    level : float
        The isovalue; finite.
    spacing : float or (3,) array_like of float, optional
        Grid spacing along ``i, j, k``, positive (a scalar is used for all
        three). Default: the Field's, or 1.
    origin : float or (3,) array_like of float, optional
        Physical position of ``volume[0, 0, 0]``. Default: the Field's, or 0.
        With a Field, an explicit spacing or origin must agree with the
        field's (else ``ValueError`` naming both).
    method : {"topological", "asymptotic", "lorensen"}
        How ambiguous cubes are triangulated, see Notes.
    normals : bool
        Compute per-vertex normals.
    mask : (ni, nj, nk) or (ni - 1, nj - 1, nk - 1) array_like of bool, optional
        Where contouring is allowed. With one flag per grid point, a cube is
        skipped when any of its eight corners is False; with one flag per
        cube (cube ``(i, j, k)`` has corners ``(i..i+1, j..j+1, k..k+1)``), a
        cube is skipped when its flag is False. Cubes are never skipped
        otherwise.
    grid : volvis_ref.grids.UniformGrid, optional
        Where the samples sit, instead of ``spacing``/``origin``.

    Returns
    -------
    volvis_ref.mesh.Mesh
        ``vertices`` (n, 3) float64 in physical ``[i, j, k]`` coordinates,
        ``faces`` (m, 3) int64, ``normals`` (n, 3) float64 unit vectors (or
        None when ``normals`` is false).

    Raises
    ------
    ValueError, TypeError
        Bad input: not 3D, an axis shorter than 2, infinite values, a level
        that is NaN or infinite, spacing or origin of the wrong length, a
        mask of the wrong shape or dtype.
    MarchingCubesMemoryError
        (a ``MemoryError``) when the output does not fit in memory; its
        message and ``.nbytes`` give the size needed.

    Notes
    -----
    *Signs.* A grid point is inside (positive) when its value is
    ``>= level``, as everywhere in volvis.

    *Vertices.* One vertex per bipolar grid edge, shared by the cubes around
    it, at ``p0 + t (p1 - p0)`` with ``t = (level - f0) / (f1 - f0)`` from the
    lower-index end ``p0``; configurations that need one also get an interior
    vertex at the centroid of some of the cube's edge vertices (see
    :mod:`volvis_ref.contour.mc_tables`). A vertex lies exactly on a grid
    point whose value equals the level, so several vertices may coincide and
    some triangles have zero area there; the surface is still closed (no
    holes, no duplicate faces): triangles are only ever glued along the
    segments on the cube faces, which both neighbours share.

    *Orientation and normals.* Faces are oriented so that
    ``cross(v1 - v0, v2 - v0)`` points outwards, from the inside
    (``>= level``) to the outside, i.e. towards lower values. The vertex
    normals point the same way: ``-grad f / |grad f|``, with the gradient
    taken in physical space (central differences divided by the spacing of
    each axis, one-sided at the border, as ``numpy.gradient(volume,
    *spacing)``) and interpolated along the edge, so they are right for
    anisotropic spacing.

    *Methods.*

    - ``"lorensen"``: the classic 256-case table of Lorensen and Cline [1]_
      (15 base configurations, rotated and complemented). Cubes that share
      an ambiguous face may disagree, which leaves holes: kept on purpose,
      for teaching. Same vertices and triangle count as
      ``skimage.measure.marching_cubes(method="lorensen")``.
    - ``"asymptotic"``: each ambiguous face is resolved by the asymptotic
      decider [2]_ (its positive corners are joined when the bilinear saddle
      on that face is ``>= level``), the same in both cubes that share it,
      so the surface has no holes.
    - ``"topological"`` (default): also resolves the interior ambiguities,
      so that in every cube the surface has the topology of the trilinear
      interpolant (tunnels included): Chernyaev's 33 configurations [3]_,
      [4]_, derived by the rule of Nielson [5]_ (see
      :func:`volvis_ref.contour.mc_tables.interior_labels`).

    *Missing data.* Cubes with a NaN corner are skipped (like masked
    cubes): the surface has a boundary there. Vertices used by no face are
    removed.

    The output depends only on the input, not on the number of threads.

    *Memory layout.* A Fortran-ordered volume (what nibabel returns) is not
    copied: it is contoured as its transpose, a C-ordered view, with the axes
    reversed, and the vertices, normals and face winding are turned back to
    the caller's axis order. The crossing points on the grid edges and the
    topology are the same as for the C-ordered copy, except in cubes where a
    saddle of the interpolant lies exactly at the level (a tie, not rare with
    integer data), which the topological method may resolve the other way; a
    cube whose surface polygon can be split into triangles in several ways
    may be split differently, so areas agree to a fraction of a percent, not
    bit for bit. On the MNI head at level 80: 4 of 152,540 vertices differ,
    the area by 1e-6.

    References
    ----------
    .. [1] W. E. Lorensen and H. E. Cline, "Marching cubes: a high
       resolution 3D surface construction algorithm", SIGGRAPH 1987.
       :DOI:`10.1145/37402.37422`
    .. [2] G. M. Nielson and B. Hamann, "The asymptotic decider: resolving
       the ambiguity in marching cubes", IEEE Visualization 1991.
       :DOI:`10.1109/VISUAL.1991.175782`
    .. [3] E. V. Chernyaev, "Marching cubes 33: construction of
       topologically correct isosurfaces", CERN CN/95-17, 1995.
    .. [4] T. Lewiner, H. Lopes, A. W. Vieira and G. Tavares, "Efficient
       implementation of marching cubes' cases with topological
       guarantees", Journal of Graphics Tools 8(2), 2003.
       :DOI:`10.1080/10867651.2003.10487582`
    .. [5] G. M. Nielson, "On marching cubes", IEEE TVCG 9(3), 2003.
       :DOI:`10.1109/TVCG.2003.1207437`
    """
    from volvis_ref.contour import _mc_kernels, mc_tables

    # infinity is rejected by the first kernel (one pass over the data instead of two);
    # a Fortran-ordered volume is contoured as its transpose (a view), axes reversed
    samples = resolve(volume, ndim=3, name="volume", spacing=spacing, origin=origin, grid=grid,
                      fortran=True, func="marching_cubes")
    vol, sp, org = samples.values, samples.spacing, samples.origin
    level = as_scalar(level, name="level")
    method = as_choice(method, _METHODS, name="method")
    if not isinstance(normals, (bool, np.bool_)):
        raise TypeError(f"normals must be a bool, got {describe(normals)}")
    mask_kind, mask_arr = _as_mask(mask, vol.shape[::-1] if samples.transposed else vol.shape)
    if samples.transposed and mask is not None:
        mask_arr = np.ascontiguousarray(mask_arr.T)
    flat = mc_tables.flat_tables()
    config = _mc_kernels.ConfigTables(
        mc_tables.FACES, _mc_kernels._SECTION, flat["amb"], flat["n_amb"], flat["sub_base"],
        flat["cfg_base"], flat["n_cand"], flat["cand_start"], flat["cand"])
    surface = _mc_kernels.SurfaceTables(
        flat["needs_values"], flat["tri_start"], flat["tri_count"], flat["tris"],
        flat["n_centers"], flat["center_edges"])
    ni, nj, nk = vol.shape
    # pass 1 leaves: one bit per non-empty cube; per point its bipolar-edge bits
    # and inside bit, rows padded to whole uint64 words so pass 2 can skip
    # empty runs a word at a time; the configurations that depend on the values
    # (ambiguous cases of the methods other than Lorensen), written and read
    # only there: not initialised, so its pages are touched only where there
    # are such cubes
    nbw = -(-(nk - 1) // 64)
    new = -(-nk // 8)
    cube_bits = _allocate((ni - 1, nj - 1, nbw), np.uint64, "the per-cube flags", zero=True)
    cfgs = (np.zeros((1, 1, 1), dtype=np.uint16) if method == "lorensen" else
            _allocate((ni - 1, nj - 1, nk - 1), np.uint16, "the per-cube configurations"))
    ebits = _allocate((ni, nj, 8 * new), np.uint8, "the per-point edge flags", zero=True)
    rows = np.zeros((ni, nj), dtype=np.uint8)
    crows = np.zeros((ni - 1, nj - 1), dtype=np.uint8)
    scan = _mc_kernels.Scan(cube_bits, cfgs, ebits, ebits.view(np.uint64), rows, crows)
    n_edges = np.empty((ni, 3), dtype=np.int64)
    n_tris = np.empty(ni, dtype=np.int64)
    n_ctr = np.empty(ni, dtype=np.int64)
    n_skipped = np.empty(ni, dtype=np.int64)
    n_inf = np.zeros(ni, dtype=np.int64)
    counts = _mc_kernels.Counts(n_edges, n_tris, n_ctr, n_skipped, n_inf)
    n_chunks = min(ni, _N_CHUNKS)
    method_code = _mc_kernels.METHODS[method]
    _mc_kernels._mc_count(vol, level, _level_in(vol.dtype, level), method_code, mask_kind,
                          mask_arr, config, surface, n_chunks, scan, counts)
    if n_inf.any():
        first = tuple(int(x) for x in np.argwhere(np.isinf(vol))[0])
        first = first[::-1] if samples.transposed else first
        raise ValueError(f"volume contains infinite values (first at index {first})")
    per_slice = n_edges.sum(axis=1)
    vert_start = np.zeros(ni + 1, dtype=np.int64)
    np.cumsum(per_slice, out=vert_start[1:])
    n_edge_vertices = int(vert_start[-1])
    # pass 2 keeps each chunk's edge ids as int32 offsets from the chunk's first vertex; a
    # chunk's slabs s_lo..s_hi - 1 number the edges of slices s_lo..s_hi
    chunk_lo, chunk_hi = _mc_kernels._chunk.py_func(ni, n_chunks, np.arange(n_chunks))
    if int((vert_start[np.minimum(chunk_hi + 1, ni)] - vert_start[chunk_lo]).max()) >= 2**31:
        raise MarchingCubesMemoryError(
            f"marching_cubes: more than 2**31 vertices in one group of "
            f"{-(-ni // n_chunks)} slices; contour the volume in parts", 0)
    center_start = np.empty(ni, dtype=np.int64)
    center_start[0] = n_edge_vertices
    np.cumsum(n_ctr[:-1], out=center_start[1:])
    center_start[1:] += n_edge_vertices
    face_start = np.zeros(ni, dtype=np.int64)
    np.cumsum(n_tris[:-1], out=face_start[1:])
    nv = n_edge_vertices + int(n_ctr.sum())
    nf = int(n_tris.sum())
    total = nv * 3 * 8 * (2 if normals else 1) + nf * 3 * 8
    verts = _allocate((nv, 3), np.float64, "the vertices", total)
    nrms = _allocate((nv, 3) if normals else (0, 3), np.float64, "the normals", total)
    faces = _allocate((nf, 3), np.int64, "the faces", total)
    # a Fortran-ordered volume runs on its transpose: the kernel then writes through
    # reversed-column views, so vertices and normals land in the caller's axis order and
    # every face's corners in reverse (reversing the axes mirrors space, reversing the
    # winding turns the faces back outwards), with no pass over the output afterwards
    if samples.transposed:
        out_v, out_n, out_f = verts[:, ::-1], nrms[:, ::-1], faces[:, ::-1]
    else:
        out_v, out_n, out_f = verts, nrms, faces
    offsets = _mc_kernels.Offsets(vert_start, n_edges, center_start, face_start)
    _mc_kernels._mc_write(vol, level, method_code, _mc_kernels.Grid(org, sp), bool(normals),
                          scan, offsets, config, surface, n_chunks,
                          _mc_kernels.Output(out_v, out_n, out_f))
    del cube_bits, cfgs, ebits, scan
    if n_skipped.any() and nf:
        used = np.zeros(nv, dtype=bool)
        used[faces.reshape(-1)] = True
        if not used.all():
            new_id = np.cumsum(used) - 1
            faces = new_id[faces]
            verts = verts[used]
            if normals:
                nrms = nrms[used]
    elif nf == 0:
        verts = np.empty((0, 3))
        nrms = np.empty((0, 3))
    return _trusted_mesh(np.ascontiguousarray(verts), np.ascontiguousarray(faces),
                         np.ascontiguousarray(nrms) if normals else None)
