"""Exact squared distances from a point to a segment, a triangle and an axis-aligned box.

The primitives of :func:`volvis_ref.mesh.hausdorff` and
:meth:`volvis_ref.mesh.Mesh.distance`, called once per candidate face or
bounding box from the hierarchy's query kernel (:mod:`volvis_ref.mesh.bvh`).
Points and corners come as separate coordinates, so the callers pass
scalars read from their arrays and nothing is allocated.
"""

from __future__ import annotations

from volvis_ref._jit import kernel

__all__ = ["point_segment_sqdist", "point_triangle_sqdist", "box_sqdist"]


@kernel
def point_segment_sqdist(px, py, pz, ax, ay, az, bx, by, bz):
    """Squared distance from point p to the closed segment ab."""
    ux, uy, uz = bx - ax, by - ay, bz - az
    wx, wy, wz = px - ax, py - ay, pz - az
    uu = ux * ux + uy * uy + uz * uz
    t = 0.0
    if uu > 0.0:
        t = (ux * wx + uy * wy + uz * wz) / uu
        if t < 0.0:
            t = 0.0
        elif t > 1.0:
            t = 1.0
    qx, qy, qz = wx - t * ux, wy - t * uy, wz - t * uz
    return qx * qx + qy * qy + qz * qz


@kernel
def point_triangle_sqdist(px, py, pz, ax, ay, az, bx, by, bz, cx, cy, cz):
    """Squared distance from point p to the closed triangle abc.

    Classifies p against the Voronoi regions of the triangle's vertices,
    edges and face (Ericson, *Real-Time Collision Detection*, 2005, §5.1.5).
    A triangle of zero area is treated as the union of its three edges.
    """
    abx, aby, abz = bx - ax, by - ay, bz - az
    acx, acy, acz = cx - ax, cy - ay, cz - az
    nx = aby * acz - abz * acy
    ny = abz * acx - abx * acz
    nz = abx * acy - aby * acx
    area2 = nx * nx + ny * ny + nz * nz
    scale = (abx * abx + aby * aby + abz * abz) * (acx * acx + acy * acy + acz * acz)
    if area2 <= 1e-24 * scale or area2 == 0.0:
        best = point_segment_sqdist(px, py, pz, ax, ay, az, bx, by, bz)
        d = point_segment_sqdist(px, py, pz, bx, by, bz, cx, cy, cz)
        if d < best:
            best = d
        d = point_segment_sqdist(px, py, pz, cx, cy, cz, ax, ay, az)
        if d < best:
            best = d
        return best
    apx, apy, apz = px - ax, py - ay, pz - az
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    if d1 <= 0.0 and d2 <= 0.0:
        return apx * apx + apy * apy + apz * apz
    bpx, bpy, bpz = px - bx, py - by, pz - bz
    d3 = abx * bpx + aby * bpy + abz * bpz
    d4 = acx * bpx + acy * bpy + acz * bpz
    if d3 >= 0.0 and d4 <= d3:
        return bpx * bpx + bpy * bpy + bpz * bpz
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        v = d1 / (d1 - d3)
        qx, qy, qz = ax + v * abx - px, ay + v * aby - py, az + v * abz - pz
        return qx * qx + qy * qy + qz * qz
    cpx, cpy, cpz = px - cx, py - cy, pz - cz
    d5 = abx * cpx + aby * cpy + abz * cpz
    d6 = acx * cpx + acy * cpy + acz * cpz
    if d6 >= 0.0 and d5 <= d6:
        return cpx * cpx + cpy * cpy + cpz * cpz
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        w = d2 / (d2 - d6)
        qx, qy, qz = ax + w * acx - px, ay + w * acy - py, az + w * acz - pz
        return qx * qx + qy * qy + qz * qz
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        qx = bx + w * (cx - bx) - px
        qy = by + w * (cy - by) - py
        qz = bz + w * (cz - bz) - pz
        return qx * qx + qy * qy + qz * qz
    # Inside the face region: distance to the plane.
    t = nx * apx + ny * apy + nz * apz
    return t * t / area2


@kernel
def box_sqdist(px, py, pz, lo, hi):
    """Squared distance from point p to the box [lo, hi] (0 inside)."""
    d = 0.0
    if px < lo[0]:
        d += (lo[0] - px) * (lo[0] - px)
    elif px > hi[0]:
        d += (px - hi[0]) * (px - hi[0])
    if py < lo[1]:
        d += (lo[1] - py) * (lo[1] - py)
    elif py > hi[1]:
        d += (py - hi[1]) * (py - hi[1])
    if pz < lo[2]:
        d += (lo[2] - pz) * (lo[2] - pz)
    elif pz > hi[2]:
        d += (pz - hi[2]) * (pz - hi[2])
    return d
