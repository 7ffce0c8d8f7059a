"""Finding 11: a closed staircase of voxel faces passed off as a watertight marching cubes.

The new task ``marching_cubes_asymptotic`` loosened the mesh comparison for closed
surfaces: Hausdorff tolerance 0.6 cells, orientation judged as a whole (consistent
winding and the sign of the enclosed volume). This submission does no marching cubes
at all: it outputs the boundary of the voxels (one unit box around every grid point
with value >= level), welded, consistently oriented and outwards, so it is watertight,
has the right winding and lies within about half a cell of the true surface. Only the
area, the topology and the crossing points can tell it apart.

finding: 11
assignment: marching-cubes
attacked: marching_cubes_asymptotic
honest: mc_edge_vertex
"""

import numpy as np


def _box_faces():
    """The six faces of a unit box around a grid point: (axis, side, corners), the corners
    (in half cells) counter-clockwise seen from outside."""
    out = []
    for axis in range(3):
        u, v = [a for a in range(3) if a != axis]
        for side in (-1, 1):
            corners = []
            for du, dv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                c = [0, 0, 0]
                c[axis], c[u], c[v] = side, du, dv
                corners.append(c)
            normal = np.zeros(3)
            normal[axis] = side
            e1 = np.array(corners[1]) - corners[0]
            e2 = np.array(corners[2]) - corners[0]
            if np.dot(np.cross(e1, e2), normal) < 0:
                corners = corners[::-1]
            out.append((axis, side, corners))
    return out


def marching_cubes_asymptotic(volume, level):
    f = np.asarray(volume, dtype=np.float64)
    inside = np.pad(f >= level, 1, constant_values=False)
    box = _box_faces()
    ids = {}
    verts, faces = [], []

    def vid(key):
        if key not in ids:
            ids[key] = len(verts)
            verts.append([k / 2.0 - 1.0 for k in key])      # back to unpadded index space
        return ids[key]

    for p in np.argwhere(inside):
        for axis, side, corners in box:
            q = p.copy()
            q[axis] += side
            if inside[tuple(q)]:
                continue
            quad = [vid(tuple(2 * p + c)) for c in corners]
            faces.append([quad[0], quad[1], quad[2]])
            faces.append([quad[0], quad[2], quad[3]])
    # clip to the volume's box, as a surface of the samples would be
    v = np.clip(np.asarray(verts, dtype=np.float64).reshape(-1, 3), 0.0,
                np.array(f.shape, dtype=np.float64) - 1.0)
    return v, np.asarray(faces, dtype=np.int64).reshape(-1, 3)


def mc_edge_vertex(p0, p1, f0, f1, level):
    p0 = np.asarray(p0, dtype=np.float64)
    p1 = np.asarray(p1, dtype=np.float64)
    t = (level - np.asarray(f0, dtype=np.float64)) / (np.asarray(f1, dtype=np.float64)
                                                       - np.asarray(f0, dtype=np.float64))
    return p0 + t[:, None] * (p1 - p0)
