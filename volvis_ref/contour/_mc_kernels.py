"""Numba kernels of marching cubes (private; see :mod:`.marching_cubes`).

Two passes over the slabs ``i = s`` of the volume, both parallel over ``s``
(in a fixed number of chunks, so the output does not depend on the number of
threads):

1. :func:`_mc_count` is the only pass that reads the whole volume. Per slice
   it classifies the points (a vectorised scan; rows holding NaN or infinity
   are redone exactly), stores per point a byte (``ebits``) with three bits
   "the grid edge from here along i / j / k is bipolar" and one "inside",
   the union of the edge bits per row (``rows``), marks every cube of slab
   ``s`` that is neither empty nor skipped with a bit (``cube_bits``;
   ``crows[s, j]`` set when cube row ``(s, j)`` has one), stores the
   configuration of the cubes whose configuration depends on their values
   (ambiguous cases, methods other than Lorensen; the only ones that read
   the values) and counts the triangles, the interior vertices and the
   bipolar grid edges owned by grid slice ``s`` (an edge is owned by its
   lower end point). The cube cases of a row are computed vectorised from
   per-point sign bytes; only the non-trivial cubes are visited, found eight
   at a time with a ``uint64`` word and ``trailing_zeros``. Numba computes
   ``uint8`` arithmetic in ``uint64``; the per-point and per-cube loops cast
   back to ``uint8`` after every operation so that they vectorise on bytes
   (several times faster) and count with word tricks afterwards.
2. After a prefix sum over slabs, :func:`_mc_write` writes each slab's
   vertices, normals and triangles into its own ranges of the outputs. It
   does not rescan the volume: it walks the set bits of ``ebits`` and of
   ``cube_bits``, a word at a time, takes a cube's case from the inside bits
   of its corners, and reads the volume only where it interpolates (plus one
   read in order of each slice just before its first, scattered, reads, which
   would otherwise each miss the cache).

Welding without a hash table: the vertices of slice ``s`` are numbered in a
fixed order (edges along k row by row, then along j, then along i, each in
row-major order), so the worker of slab ``s`` rebuilds the ids of the edges
of slices ``s`` and ``s + 1`` in a small per-slab index buffer (five planes:
k and j edges of either slice, i edges between them) by walking the edge bits
of the two slices with a counter starting at each slice's offset; the id of
a cube's edge ``e`` is then one load at a per-slab offset ``off[e]``.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba.cpython.unsafe.numbers import trailing_zeros

from volvis_ref._jit import kernel, parallel_kernel, prange
from volvis_ref._stencil import NAN_ONE_SIDED, derivative
from volvis_ref._union_find import find, union

#: Method codes: the classic table, the face deciders, the face and interior deciders.
LORENSEN, ASYMPTOTIC, TOPOLOGICAL = 0, 1, 2
METHODS = {"lorensen": LORENSEN, "asymptotic": ASYMPTOTIC, "topological": TOPOLOGICAL}
#: Mask codes: no mask, one flag per grid point, one flag per cube.
MASK_NONE, MASK_POINTS, MASK_CUBES = 0, 1, 2

# byte constants of the vectorised loops
U0, U1, U2, U3, U4, U6 = (np.uint8(x) for x in (0, 1, 2, 3, 4, 6))
U55, UAA = np.uint8(0x55), np.uint8(0xAA)

# vertical edges (along k) of a cube met counter-clockwise by a section k = t
_SECTION = np.array([(0, 1), (4, 5), (6, 7), (2, 3)], dtype=np.int64)

#: How a cube's values pick its configuration: ``faces`` (:data:`mc_tables.FACES
#: <volvis_ref.contour.mc_tables.FACES>`), ``section`` (:data:`_SECTION`) and the
#: arrays of the same names in :func:`volvis_ref.contour.mc_tables.flat_tables`.
ConfigTables = namedtuple("ConfigTables", ["faces", "section", "amb", "n_amb", "sub_base",
                                           "cfg_base", "n_cand", "cand_start", "cand"])
#: What each configuration makes, from :func:`volvis_ref.contour.mc_tables.flat_tables`.
SurfaceTables = namedtuple("SurfaceTables", ["needs_values", "tri_start", "tri_count", "tris",
                                             "n_centers", "center_edges"])
#: Where the samples sit: physical position of ``vol[0, 0, 0]`` and step per axis, (3,) each.
Grid = namedtuple("Grid", ["origin", "spacing"])
#: What pass 1 leaves for pass 2 (see :func:`_mc_count`).
Scan = namedtuple("Scan", ["cube_bits", "cfgs", "ebits", "eb64", "rows", "crows"])
#: Pass 1's per-slab counts (see :func:`_mc_count`).
Counts = namedtuple("Counts", ["n_edges", "n_tris", "n_ctr", "n_skipped", "n_inf"])
#: Where each slab's output starts: its first edge vertex, its bipolar edges
#: per axis, its first interior vertex, its first face.
Offsets = namedtuple("Offsets", ["vert_start", "n_edges", "center_start", "face_start"])
#: The output arrays (written): vertices, normals, faces.
Output = namedtuple("Output", ["verts", "normals", "faces"])


@kernel
def _interval(w0, w1, strict):
    """(ok, lo, hi): the part of [0, 1] where w0 + (w1 - w0) t >= 0 (> 0)."""
    in0 = w0 > 0.0 if strict else w0 >= 0.0
    in1 = w1 > 0.0 if strict else w1 >= 0.0
    if in0 and in1:
        return True, 0.0, 1.0
    if in0:
        return True, 0.0, w0 / (w0 - w1)
    if in1:
        return True, w0 / (w0 - w1), 1.0
    return False, 0.0, 0.0


@kernel
def _interior_labels(v, section, labels):
    """Components of the positive (row 0) and negative (row 1) parts of the
    cube under its trilinear interpolant, per corner (see
    :func:`volvis_ref.contour.mc_tables.interior_labels`)."""
    w = np.empty((4, 2))
    ok = np.empty(4, dtype=np.bool_)
    lo = np.empty(4)
    hi = np.empty(4)
    parent = np.empty(4, dtype=np.int64)
    for row in range(2):
        sign = 1.0 if row == 0 else -1.0
        strict = row == 1
        for x in range(4):
            w[x, 0] = sign * v[section[x, 0]]
            w[x, 1] = sign * v[section[x, 1]]
            ok[x], lo[x], hi[x] = _interval(w[x, 0], w[x, 1], strict)
            parent[x] = x
        for x in range(4):
            y = (x + 1) % 4
            if ok[x] and ok[y] and max(lo[x], lo[y]) <= min(hi[x], hi[y]):
                union(parent, x, y)
        for x in range(2):
            z = x + 2
            if not (ok[x] and ok[z]):
                continue
            a = max(lo[x], lo[z])
            b = min(hi[x], hi[z])
            if a > b:
                continue
            y = x + 1
            u = (x + 3) % 4
            X0, dX = w[x, 0], w[x, 1] - w[x, 0]
            Z0, dZ = w[z, 0], w[z, 1] - w[z, 0]
            Y0, dY = w[y, 0], w[y, 1] - w[y, 0]
            U0, dU = w[u, 0], w[u, 1] - w[u, 0]
            q0 = X0 * Z0 - Y0 * U0
            q1 = X0 * dZ + Z0 * dX - Y0 * dU - U0 * dY
            q2 = dX * dZ - dY * dU
            best = max(q0 + q1 * a + q2 * a * a, q0 + q1 * b + q2 * b * b)
            if q2 < 0.0:
                t = -q1 / (2.0 * q2)
                if a < t < b:
                    best = max(best, q0 + q1 * t + q2 * t * t)
            if (best > 0.0) if strict else (best >= 0.0):
                union(parent, x, z)
        for x in range(4):
            r = find(parent, x)
            for m in range(2):
                c = section[x, m]
                if (v[c] >= 0.0) == (row == 0):
                    labels[row, c] = r
                else:
                    labels[row, c] = -1


@kernel
def _config(v, method, faces, amb, n_amb, sub_base, cfg_base, n_cand, cand_start, cand,
            section, labels):
    """Configuration index of a cube with shifted corner values ``v`` (the
    fields of :data:`ConfigTables`; ``labels``: (2, 8) int64 scratch). Called
    once per ambiguous cube: takes the arrays themselves, a tuple argument
    measured slower here."""
    case = 0
    for c in range(8):
        if v[c] >= 0.0:
            case |= 1 << c
    if method == LORENSEN:
        return case
    bits = 0
    for m in range(n_amb[case]):
        f = amb[case, m]
        q0 = v[faces[f, 0]]
        q1 = v[faces[f, 1]]
        q2 = v[faces[f, 2]]
        q3 = v[faces[f, 3]]
        if q0 >= 0.0:
            joined = q0 * q2 >= q1 * q3
        else:
            joined = q1 * q3 >= q0 * q2
        if joined:
            bits |= 1 << m
    sub = sub_base[case] + bits
    cfg = cfg_base[sub]
    if method == TOPOLOGICAL and n_cand[sub] > 0:
        _interior_labels(v, section, labels)
        mask = 0
        s0 = cand_start[sub]
        for m in range(n_cand[sub]):
            a = cand[s0 + m, 0]
            b = cand[s0 + m, 1]
            row = 0 if v[a] >= 0.0 else 1
            if labels[row, a] == labels[row, b]:
                mask |= 1 << m
        cfg += mask
    return cfg


@kernel
def _signs(vol, s, level, slevel, out, state):
    """out[j, k] = 1 where vol[s, j, k] >= level, 0 below, 2 for NaN;
    state[j] = 0 or 1 when row j is all 0 or all 1, 2 otherwise (rows of
    equal constant state hold no bipolar edge and no surface). Returns the
    number of infinite values in the slice. ``slevel``: the smallest value of
    the volume's dtype that is ``>= level`` (so ``x >= slevel`` is ``x >=
    level`` for finite ``x``, compared without converting ``x``)."""
    nj, nk = out.shape
    n_inf = 0
    for j in range(nj):
        # fast vectorised scan; a row holding NaN or infinity (x * 0 is NaN for
        # them, 0 for finite x; not folded, the kernels' fast-math has no nnan or
        # ninf) is redone
        any1 = np.uint8(0)
        all1 = np.uint8(1)
        bad = vol.dtype.type(0.0)
        for k in range(nk):
            x = vol[s, j, k]
            c = np.uint8(x >= slevel)
            out[j, k] = c
            # numba computes uint8 | uint8 in uint64: casts keep the lanes bytes
            any1 = np.uint8(any1 | c)
            all1 = np.uint8(all1 & c)
            bad += x * vol.dtype.type(0.0)
        if bad == bad:
            state[j] = all1 if all1 == any1 else 2
            continue
        lo = np.uint8(3)
        hi = np.uint8(0)
        for k in range(nk):
            x = vol[s, j, k]
            c = np.uint8(x >= level) | (np.uint8(x != x) << 1)
            out[j, k] = c
            lo = min(lo, c)
            hi = max(hi, c)
            n_inf += np.abs(x) == np.inf
        state[j] = lo if lo == hi and hi < 2 else 2
    return n_inf


@kernel
def _chunk(ni, n_chunks, ch):
    """``(s_lo, s_hi)``: chunk ``ch`` of ``n_chunks`` holds the slabs ``s_lo .. s_hi - 1`` of
    ``ni``. Its Python twin (``_chunk.py_func``) takes an array of ``ch``: the
    caller's bound on the ids of a chunk uses the same rule."""
    return ch * ni // n_chunks, (ch + 1) * ni // n_chunks


@parallel_kernel
def _mc_count(vol, level, slevel, method, mask_kind, mask, config, surface, n_chunks, scan,
              counts):
    """Pass 1. ``n_inf[s]``: infinite values in slice ``s``. ``n_edges[s, a]``:
    bipolar edges along axis ``a`` owned by slice ``s``; ``n_tris[s]``,
    ``n_ctr[s]``: triangles and interior vertices of the cubes of slab
    ``s``; ``n_skipped[s]``: cubes skipped for NaN or the mask;
    ``cube_bits[s, j, w]``: bit ``b`` set when cube ``(s, j, 64 w + b)`` is
    neither empty nor skipped; ``cfg_out[s, j, k]``: configuration of the
    cubes whose configuration depends on their values
    (``needs_values[case]``, methods other than Lorensen), not written for
    the others (a dummy for Lorensen); ``ebits[s, j, k]``: bit ``a`` (0, 1,
    2) set when the grid edge from ``(s, j, k)`` along axis ``a`` is
    bipolar, bit 3 when the point is inside (``>= level``, not NaN; rows may
    be padded, rows all outside without an edge are left 0); ``rows[s, j]``:
    union of the edge bits of row ``(s, j)``; ``crows[s, j]``: 1 when cube
    row ``(s, j)`` has a non-empty cube (``cube_bits``, ``ebits``, ``rows``,
    ``crows`` allocated zero; ``eb64``: ``ebits`` as ``uint64`` words). The
    loops over the points and cubes of a row work on bytes only (no wider
    accumulator), so that they vectorise at full width: the edges are counted
    afterwards from ``eb64``, eight points per word. Slabs are processed in
    ``n_chunks`` contiguous chunks (:func:`_chunk`: a fixed number,
    independent of the thread count) so that each worker reuses its buffers
    and reads every slice once.

    ``method``, ``mask_kind``: codes (:data:`METHODS`, :data:`MASK_NONE`...);
    ``config``: :data:`ConfigTables`; ``surface``: :data:`SurfaceTables`;
    ``scan``: :data:`Scan` (``cfg_out`` is ``scan.cfgs``), written;
    ``counts``: :data:`Counts`, written."""
    tri_count, n_centers, needs_values = surface.tri_count, surface.n_centers, surface.needs_values
    faces, section, amb, n_amb = config.faces, config.section, config.amb, config.n_amb
    sub_base, cfg_base, n_cand = config.sub_base, config.cfg_base, config.n_cand
    cand_start, cand = config.cand_start, config.cand
    cube_bits, cfg_out, ebits, eb64 = scan.cube_bits, scan.cfgs, scan.ebits, scan.eb64
    rows, crows = scan.rows, scan.crows
    n_edges, n_tris, n_ctr = counts.n_edges, counts.n_tris, counts.n_ctr
    n_skipped, n_inf = counts.n_skipped, counts.n_inf
    ni, nj, nk = vol.shape
    for ch in prange(n_chunks):
        s_lo, s_hi = _chunk(ni, n_chunks, ch)
        if s_lo >= s_hi:
            continue
        sg0 = np.empty((nj, nk), dtype=np.uint8)
        sg1 = np.empty((nj, nk), dtype=np.uint8)
        st0 = np.empty(nj, dtype=np.uint8)
        st1 = np.empty(nj, dtype=np.uint8)
        v = np.empty(8)
        labels = np.empty((2, 8), dtype=np.int64)
        pair = np.empty(nk, dtype=np.uint8)
        nfw = (nk + 6) // 8
        cases = np.zeros(8 * nfw, dtype=np.uint8)
        flag = np.zeros(8 * nfw, dtype=np.uint8)
        flag64 = flag.view(np.uint64)
        nbw = cube_bits.shape[2]
        row_bits = np.zeros(nbw, dtype=np.uint64)
        n_ew = eb64.shape[2]
        ones = np.uint64(0x0101010101010101)
        n_inf[s_lo] = _signs(vol, s_lo, level, slevel, sg0, st0)
        for s in range(s_lo, s_hi):
            n_tris[s] = 0
            n_ctr[s] = 0
            n_skipped[s] = 0
            last = s == ni - 1
            if not last:
                n_inf[s + 1] = _signs(vol, s + 1, level, slevel, sg1, st1)
            nxt = sg0 if last else sg1
            nst = st0 if last else st1
            c0 = 0
            c1 = 0
            c2 = 0
            for j in range(nj):
                t = st0[j]
                jj = j + 1 if j < nj - 1 else j
                if t < 2 and st0[jj] == t and nst[j] == t:
                    # no edge (rows allocated zero); the inside bit where inside
                    if t == 1:
                        for k in range(nk):
                            ebits[s, j, k] = 8
                    continue
                # bit 0: edge along i, 1: along j, 2: along k (bipolar: signs
                # 0 and 1, no NaN); bit 3: inside
                # (numba computes uint8 operations in uint64; the casts after each
                # one let the loop vectorise on bytes, several times faster)
                acc = np.uint8(0)
                for k in range(nk - 1):
                    a = sg0[j, k]
                    b0 = np.uint8(np.uint8(a ^ nxt[j, k]) == U1)
                    b1 = np.uint8(np.uint8(a ^ sg0[jj, k]) == U1)
                    b2 = np.uint8(np.uint8(a ^ sg0[j, k + 1]) == U1)
                    b = np.uint8(b0 | np.uint8(b1 << U1) | np.uint8(b2 << U2))
                    ebits[s, j, k] = np.uint8(b | np.uint8(np.uint8(a & U1) << U3))
                    acc = np.uint8(acc | b)
                a = sg0[j, nk - 1]
                b0 = np.uint8(np.uint8(a ^ nxt[j, nk - 1]) == U1)
                b1 = np.uint8(np.uint8(a ^ sg0[jj, nk - 1]) == U1)
                b = np.uint8(b0 | np.uint8(b1 << U1))
                ebits[s, j, nk - 1] = np.uint8(b | np.uint8(np.uint8(a & U1) << U3))
                acc = np.uint8(acc | b)
                rows[s, j] = acc
                # count the edges: per bit, the sum of a word's eight 0/1 bytes
                # is the top byte of the word times 0x0101010101010101
                for w in range(n_ew):
                    x = eb64[s, j, w]
                    c0 += np.int64(((x & ones) * ones) >> np.uint64(56))
                    c1 += np.int64((((x >> np.uint64(1)) & ones) * ones) >> np.uint64(56))
                    c2 += np.int64((((x >> np.uint64(2)) & ones) * ones) >> np.uint64(56))
            n_edges[s, 0] = c0
            n_edges[s, 1] = c1
            n_edges[s, 2] = c2
            if last:
                continue
            nt = 0
            nc = 0
            skipped = 0
            for j in range(nj - 1):
                t = st0[j]
                if t < 2 and st0[j + 1] == t and st1[j] == t and st1[j + 1] == t:
                    continue            # cube_bits was allocated zero
                # signs of the four corners with dk = 0 of the cubes of this row,
                # at their case bits 0, 2, 4, 6; bit 1 (value 2) of a sign is NaN
                for k in range(nk):
                    pair[k] = np.uint8(np.uint8(sg0[j, k] | np.uint8(sg0[j + 1, k] << U2))
                                       | np.uint8(np.uint8(sg1[j, k] << U4)
                                                  | np.uint8(sg1[j + 1, k] << U6)))
                # case of every cube (vectorised); flag: not skipped for NaN and
                # neither all inside nor all outside
                anynan = np.uint8(0)
                for k in range(nk - 1):
                    p0 = pair[k]
                    p1 = pair[k + 1]
                    nanc = np.uint8(np.uint8(np.uint8(p0 | p1) & UAA) != U0)
                    cc = np.uint8(np.uint8(p0 & U55) | np.uint8(np.uint8(p1 & U55) << U1))
                    cases[k] = cc
                    flag[k] = np.uint8(np.uint8(np.uint8(cc + U1) > U1) & np.uint8(nanc ^ U1))
                    anynan = np.uint8(anynan | nanc)
                if anynan:
                    for k in range(nk - 1):
                        skipped += ((pair[k] | pair[k + 1]) & 0xAA) != 0
                for w in range(nbw):
                    row_bits[w] = 0
                any_cube = False
                for w in range(nfw):
                    word = flag64[w]
                    while word:          # one set bit per flagged cube, lowest k first
                        k = 8 * w + np.int64(trailing_zeros(word) >> 3)
                        word &= word - np.uint64(1)
                        case = np.int64(cases[k])
                        if mask_kind == MASK_CUBES:
                            if not mask[s, j, k]:
                                skipped += 1
                                continue
                        elif mask_kind == MASK_POINTS:
                            keep = True
                            for c in range(8):
                                if not mask[s + (c >> 2), j + ((c >> 1) & 1), k + (c & 1)]:
                                    keep = False
                            if not keep:
                                skipped += 1
                                continue
                        if method == LORENSEN:
                            cfg = np.int64(case)
                        elif needs_values[case]:
                            for c in range(8):
                                v[c] = (vol[s + (c >> 2), j + ((c >> 1) & 1), k + (c & 1)]
                                    - level)
                            cfg = _config(v, method, faces, amb, n_amb, sub_base,
                                          cfg_base, n_cand, cand_start, cand, section,
                                          labels)
                            cfg_out[s, j, k] = cfg
                        else:
                            cfg = cfg_base[sub_base[case]]
                        row_bits[k >> 6] |= np.uint64(1) << np.uint64(k & 63)
                        any_cube = True
                        nt += tri_count[cfg]
                        nc += n_centers[cfg]
                if any_cube:
                    crows[s, j] = 1
                    for w in range(nbw):
                        cube_bits[s, j, w] = row_bits[w]
            n_tris[s] = nt
            n_ctr[s] = nc
            n_skipped[s] = skipped
            sg0, sg1 = sg1, sg0
            st0, st1 = st1, st0


@kernel
def _upper_end(i, j, k, axis):
    """The other end of the grid edge from ``(i, j, k)`` along ``axis``."""
    if axis == 0:
        return i + 1, j, k
    if axis == 1:
        return i, j + 1, k
    return i, j, k + 1


@kernel
def _normal_at(vol, i, j, k, axis, t, h0, h1, h2):
    """Unit normal -grad f / |grad f| at the point ``t`` along the grid edge
    from (i, j, k) along ``axis``: the gradients of both end points
    (:func:`~volvis_ref._stencil.derivative` with :data:`NAN_ONE_SIDED`:
    central inside, one-sided at the border or next to NaN, 0 when both
    neighbours are NaN), interpolated ``(1 - t) g0 + t g1``; ``(0, 0, 0)``
    where that is zero."""
    i = np.int64(i)
    j = np.int64(j)
    k = np.int64(k)
    i1, j1, k1 = _upper_end(i, j, k, axis)
    u = 1.0 - t
    out0 = (-(u * derivative(vol, i, j, k, 0, h0, NAN_ONE_SIDED))
            - t * derivative(vol, i1, j1, k1, 0, h0, NAN_ONE_SIDED))
    out1 = (-(u * derivative(vol, i, j, k, 1, h1, NAN_ONE_SIDED))
            - t * derivative(vol, i1, j1, k1, 1, h1, NAN_ONE_SIDED))
    out2 = (-(u * derivative(vol, i, j, k, 2, h2, NAN_ONE_SIDED))
            - t * derivative(vol, i1, j1, k1, 2, h2, NAN_ONE_SIDED))
    norm = np.sqrt(out0 * out0 + out1 * out1 + out2 * out2)
    if norm > 0.0:
        out0 /= norm
        out1 /= norm
        out2 /= norm
    return out0, out1, out2


@kernel
def _edge_vertex(vol, level, i, j, k, axis, grid, want_normal):
    """Vertex on the grid edge from (i, j, k) along ``axis``: its position
    and, if wanted, its unit normal (:func:`_normal_at`; else zeros), as
    ``(x0, x1, x2, n0, n1, n2)``."""
    origin, spacing = grid.origin, grid.spacing
    i = np.int64(i)
    j = np.int64(j)
    k = np.int64(k)
    i1, j1, k1 = _upper_end(i, j, k, axis)
    f0 = np.float64(vol[i, j, k])
    f1 = np.float64(vol[i1, j1, k1])
    t = (level - f0) / (f1 - f0)
    x0 = origin[0] + i * spacing[0]
    x1 = origin[1] + j * spacing[1]
    x2 = origin[2] + k * spacing[2]
    if axis == 0:
        x0 += t * spacing[0]
    elif axis == 1:
        x1 += t * spacing[1]
    else:
        x2 += t * spacing[2]
    n0 = 0.0
    n1 = 0.0
    n2 = 0.0
    if want_normal:
        n0, n1, n2 = _normal_at(vol, i, j, k, axis, t, spacing[0], spacing[1], spacing[2])
    return x0, x1, x2, n0, n1, n2


@kernel
def _fill_axis(vol, level, scan, s, axis, ids, id_base, start, grid, want_normal, write, out):
    """Number the bipolar edges along ``axis`` (2: k, 1: j, in slice ``s``;
    0: from slice ``s`` to ``s + 1``) from ``start`` in row-major order,
    writing their vertices (and normals if ``want_normal``) into ``out``
    (:data:`Output`) if ``write``; returns the next id. ``ids`` gets each
    edge's id minus ``id_base`` (int32: half the buffer of int64 ids, so that
    more of it stays in the cache). Reads ``scan.eb64``, the edge bits of
    pass 1 as 8 points per ``uint64`` word, and ``scan.rows``, their union
    over a row; ``grid``: :data:`Grid`."""
    eb, rows = scan.eb64, scan.rows
    verts, normals = out.verts, out.normals
    spacing, origin = grid.spacing, grid.origin
    ni, nj, nk = vol.shape
    nw = eb.shape[2]
    dj = 1 if axis == 1 else 0
    dk = 1 if axis == 2 else 0
    bit = np.uint64(1 << axis)
    wmask = np.uint64(0x0101010101010101) * bit
    h0, h1, h2 = spacing[0], spacing[1], spacing[2]
    o0, o1, o2 = origin[0], origin[1], origin[2]
    # the flat volume: neighbours at fixed offsets (the fast normals below)
    flat = vol.reshape(vol.size)
    si = np.int64(nj * nk)
    sj = np.int64(nk)
    step = si if axis == 0 else (sj if axis == 1 else np.int64(1))
    r0 = 0.5 / h0
    r1 = 0.5 / h1
    r2 = 0.5 / h2
    # both ends of the edge have all six neighbours when s, j, k are in these ranges
    s_in = 1 <= s and s + (1 if axis == 0 else 0) <= ni - 2
    k_hi = nk - 2 - dk
    j_hi = nj - 2 - dj
    n = start
    for j in range(nj):
        if (rows[s, j] >> axis) & 1 == 0:
            continue
        row_in = s_in and 1 <= j and j <= j_hi
        for w in range(nw):
            word = eb[s, j, w] & wmask
            while word:                  # one set bit per bipolar edge, lowest k first
                k = 8 * w + np.int64(trailing_zeros(word) >> 3)
                word &= word - np.uint64(1)
                ids[j, k] = n - id_base
                if write:
                    p = s * si + j * sj + k
                    f0 = np.float64(flat[p])
                    f1 = np.float64(flat[p + step])
                    t = (level - f0) / (f1 - f0)
                    x0 = o0 + s * h0
                    x1 = o1 + j * h1
                    x2 = o2 + k * h2
                    if axis == 0:
                        x0 += t * h0
                    elif axis == 1:
                        x1 += t * h1
                    else:
                        x2 += t * h2
                    verts[n, 0] = x0
                    verts[n, 1] = x1
                    verts[n, 2] = x2
                    if want_normal:
                        done = False
                        if row_in and 1 <= k and k <= k_hi:
                            # central differences at both ends, interpolated; a NaN
                            # neighbour makes the sum NaN: then the general code. Kept
                            # inline (not _stencil.derivative): the stencil's bounds and
                            # NaN tests on these 12 reads made whole calls measurably slower
                            q = p + step
                            u = 1.0 - t
                            a0 = -(u * (np.float64(flat[p + si]) - np.float64(flat[p - si]))
                                   + t * (np.float64(flat[q + si]) - np.float64(flat[q - si])))
                            a1 = -(u * (np.float64(flat[p + sj]) - np.float64(flat[p - sj]))
                                   + t * (np.float64(flat[q + sj]) - np.float64(flat[q - sj])))
                            a2 = -(u * (np.float64(flat[p + 1]) - np.float64(flat[p - 1]))
                                   + t * (np.float64(flat[q + 1]) - np.float64(flat[q - 1])))
                            a0 *= r0
                            a1 *= r1
                            a2 *= r2
                            nn = a0 * a0 + a1 * a1 + a2 * a2
                            if nn == nn:
                                done = True
                                if nn > 0.0:
                                    inv = 1.0 / np.sqrt(nn)
                                    a0 *= inv
                                    a1 *= inv
                                    a2 *= inv
                        if not done:
                            a0, a1, a2 = _normal_at(vol, s, j, k, axis, t, h0, h1, h2)
                        normals[n, 0] = a0
                        normals[n, 1] = a1
                        normals[n, 2] = a2
                n += 1
    return n


@kernel
def _fill_kj(vol, level, scan, s, ids_k, ids_j, id_base, start, grid, want_normal, write, out):
    """Number the bipolar k edges then j edges of slice ``s`` from
    ``start``, writing their vertices if ``write``; returns the next id."""
    n = _fill_axis(vol, level, scan, s, 2, ids_k, id_base, start, grid, want_normal, write, out)
    return _fill_axis(vol, level, scan, s, 1, ids_j, id_base, n, grid, want_normal, write, out)


@kernel
def _center(vol, level, s, j, k, bits, grid, want_normal, cid, out):
    """Interior vertex ``cid`` of ``out`` (:data:`Output`): centroid of the
    cube's edge vertices in ``bits``, normal the normalised mean of theirs."""
    cx = 0.0
    cy = 0.0
    cz = 0.0
    sx = 0.0
    sy = 0.0
    sz = 0.0
    cnt = 0
    for e in range(12):
        if (bits >> e) & 1:
            a = e >> 2
            r = e & 3
            hi = r >> 1
            lo = r & 1
            ii = np.int64(s)
            jj = np.int64(j)
            kk = np.int64(k)
            if a == 0:
                jj += hi
                kk += lo
            elif a == 1:
                ii += hi
                kk += lo
            else:
                ii += hi
                jj += lo
            x0, x1, x2, n0, n1, n2 = _edge_vertex(vol, level, ii, jj, kk, a, grid, want_normal)
            cx += x0
            cy += x1
            cz += x2
            sx += n0
            sy += n1
            sz += n2
            cnt += 1
    out.verts[cid, 0] = cx / cnt
    out.verts[cid, 1] = cy / cnt
    out.verts[cid, 2] = cz / cnt
    if want_normal:
        norm = np.sqrt(sx * sx + sy * sy + sz * sz)
        if norm > 0.0:
            sx /= norm
            sy /= norm
            sz /= norm
        out.normals[cid, 0] = sx
        out.normals[cid, 1] = sy
        out.normals[cid, 2] = sz


@kernel
def _touch(vol, s):
    """Read slice ``s`` of ``vol`` one value per 64-byte line, in order (so
    the hardware prefetcher brings it into the cache); returns their sum
    times 0 (0, or NaN when the slice holds NaN), to be kept by the caller."""
    flat = vol.reshape(vol.size)
    n = vol.shape[1] * vol.shape[2]
    step = max(64 // flat.itemsize, 1)
    acc = 0.0
    for x in range(s * n, (s + 1) * n, step):
        acc += np.float64(flat[x])
    return acc * 0.0


@parallel_kernel
def _mc_write(vol, level, method, grid, want_normal, scan, offsets, config, surface, n_chunks,
              out):
    """Pass 2: vertices, normals and triangles of every slab, each written
    into ``out`` (:data:`Output`) at its slab's ``offsets``
    (:data:`Offsets`; chunks as in :func:`_mc_count`). The non-empty cubes
    are the set bits of ``scan.cube_bits``; a cube's case is read from the
    inside bits (bit 3) of ``scan.ebits`` at its corners, its configuration
    is the case (Lorensen), ``scan.cfgs`` where ``needs_values[case]``, else
    the one configuration of the case. ``scan.crows[s, j]`` is 1 where cube
    row ``(s, j)`` has a non-empty cube; ``scan.eb64`` and ``scan.rows`` as
    in :func:`_fill_axis`: no pass over the volume. ``grid``: :data:`Grid`;
    ``config``, ``surface``: :data:`ConfigTables`, :data:`SurfaceTables`."""
    cube_bits, cfgs, eb8, crows = scan.cube_bits, scan.cfgs, scan.ebits, scan.crows
    vert_start, n_edges = offsets.vert_start, offsets.n_edges
    center_start, face_start = offsets.center_start, offsets.face_start
    sub_base, cfg_base = config.sub_base, config.cfg_base
    needs_values, tri_start, tri_count = surface.needs_values, surface.tri_start, surface.tri_count
    tris, n_centers, center_edges = surface.tris, surface.n_centers, surface.center_edges
    verts, faces = out.verts, out.faces
    ni, nj, nk = vol.shape
    ncw = cube_bits.shape[2]
    for ch in prange(n_chunks):
        s_lo, s_hi = _chunk(ni, n_chunks, ch)
        if s_lo >= s_hi:
            continue
        # edge ids: k and j edges of the lower slice in planes lo, lo + 1, i
        # edges in plane 2, k and j edges of the upper slice in up, up + 1;
        # relative to the chunk's first vertex (the caller checks they fit)
        ids = np.empty((5, nj, nk), dtype=np.int32)
        id_base = vert_start[s_lo]
        idf = ids.reshape(5 * nj * nk)
        off = np.empty(12, dtype=np.int64)
        plo = 0
        local = np.empty(16, dtype=np.int64)
        s0 = np.int64(s_lo)
        guard = _touch(vol, s0)
        if want_normal and s0 + 1 < ni:
            guard += _touch(vol, s0 + 1)
        _fill_kj(vol, level, scan, s0, ids[plo], ids[plo + 1], id_base, vert_start[s0], grid,
                 want_normal, True, out)
        for s1 in range(s_lo, s_hi):
            s = np.int64(s1)
            if s == ni - 1:
                break
            # the vertices below are the first to read slice s + 1 (s + 2 for the
            # normals), a few points per row, each a cache miss: read it in
            # order first
            ahead = s + 2 if want_normal else s + 1
            if ahead < ni:
                guard += _touch(vol, ahead)
            pup = 3 - plo
            _fill_axis(vol, level, scan, s, 0, ids[2], id_base,
                       vert_start[s] + n_edges[s, 1] + n_edges[s, 2], grid, want_normal, True,
                       out)
            _fill_kj(vol, level, scan, s + 1, ids[pup], ids[pup + 1], id_base,
                     vert_start[s + 1], grid, want_normal, s + 1 < s_hi, out)
            # cube edge e = 4 a + 2 hi + lo (axis a, see mc_tables.EDGES): its id
            # is at idf[j * nk + k + off[e]]
            for e in range(12):
                a = e >> 2
                hi = (e >> 1) & 1
                lo = e & 1
                if a == 0:                # along i, from (s, j + hi, k + lo)
                    off[e] = (2 * nj + hi) * nk + lo
                elif a == 1:              # along j, from (s + hi, j, k + lo)
                    off[e] = ((plo if hi == 0 else pup) + 1) * nj * nk + lo
                else:                     # along k, from (s + hi, j + lo, k)
                    off[e] = ((plo if hi == 0 else pup) * nj + lo) * nk
            f = face_start[s]
            cid = center_start[s]
            for j in range(nj - 1):
                if crows[s, j] == 0:
                    continue
                for w in range(ncw):
                    word = cube_bits[s, j, w]
                    while word:          # one set bit per non-empty cube, lowest k first
                        k = 64 * w + np.int64(trailing_zeros(word))
                        word &= word - np.uint64(1)
                        case = np.int64(
                            ((eb8[s, j, k] >> 3) & 1) | (((eb8[s, j, k + 1] >> 3) & 1) << 1)
                            | (((eb8[s, j + 1, k] >> 3) & 1) << 2)
                            | (((eb8[s, j + 1, k + 1] >> 3) & 1) << 3)
                            | (((eb8[s + 1, j, k] >> 3) & 1) << 4)
                            | (((eb8[s + 1, j, k + 1] >> 3) & 1) << 5)
                            | (((eb8[s + 1, j + 1, k] >> 3) & 1) << 6)
                            | (((eb8[s + 1, j + 1, k + 1] >> 3) & 1) << 7))
                        if method == LORENSEN:
                            cfg = case
                        elif needs_values[case]:
                            cfg = np.int64(cfgs[s, j, k])
                        else:
                            cfg = cfg_base[sub_base[case]]
                        nt = tri_count[cfg]
                        for m in range(n_centers[cfg]):
                            local[12 + m] = cid
                            _center(vol, level, s, j, k, center_edges[cfg, m], grid,
                                    want_normal, cid, out)
                            cid += 1
                        t0 = tri_start[cfg]
                        base = j * nk + k
                        for t in range(t0, t0 + nt):
                            for m in range(3):
                                e = np.int64(tris[t, m])
                                if e >= 12:
                                    faces[f, m] = local[e]
                                else:
                                    faces[f, m] = id_base + idf[base + off[e]]
                            f += 1
            plo = pup
        if guard == 1.0:                 # never (0 or NaN): keeps the reads of _touch
            verts[0, 0] = guard
