"""The marching-cubes tables are derived in code: check what they must be."""

import itertools

import numpy as np
import pytest

from volvis_ref.contour import marching_cubes
from volvis_ref.contour import mc_tables as T


def test_cube_geometry():
    assert T.CORNERS.tolist()[:3] == [[0, 0, 0], [0, 0, 1], [0, 1, 0]]
    for e, (a, b) in enumerate(T.EDGES):
        d = T.CORNERS[b] - T.CORNERS[a]
        assert d.tolist() == np.eye(3, dtype=int)[T.EDGE_AXIS[e]].tolist()
    # every face ring is counter-clockwise seen from outside
    for f, ring in enumerate(T.FACES):
        p = T.CORNERS[ring].astype(float)
        normal = np.cross(p[1] - p[0], p[2] - p[1])
        outward = np.zeros(3)
        outward[f // 2] = 1 if f % 2 else -1
        assert np.allclose(normal, outward)
    # each edge is on exactly two faces
    counts = np.bincount(T.FACE_EDGES.reshape(-1), minlength=12)
    assert counts.tolist() == [2] * 12


def test_48_symmetries_form_a_group():
    perms = {tuple(g) for g in T.SYMMETRIES}
    assert len(perms) == 48
    for g, h in itertools.product(T.SYMMETRIES[:8], T.SYMMETRIES):
        assert tuple(np.asarray(g)[h]) in perms
    rotations = {tuple(g) for g in T.SYMMETRIES[:24]}
    for g, h in itertools.product(T.SYMMETRIES[:24], T.SYMMETRIES[:24]):
        assert tuple(np.asarray(g)[h]) in rotations
    # symmetries preserve cube edges
    edges = {frozenset(map(int, e)) for e in T.EDGES}
    for g in T.SYMMETRIES:
        assert {frozenset((int(g[a]), int(g[b]))) for a, b in T.EDGES} == edges


def test_fifteen_classes_of_lorensen():
    sizes = np.bincount(T.CLASS_OF_CASE, minlength=15)
    assert sizes.tolist() == [2, 16, 24, 24, 8, 48, 48, 16, 6, 8, 6, 12, 24, 2, 12]
    counts = [len(T.LORENSEN_TRIANGLES[c]) for c in T.BASE_CASES]
    assert counts == [0, 1, 2, 2, 2, 3, 3, 3, 2, 4, 4, 4, 4, 4, 4]
    ambiguous = sorted({int(T.CLASS_OF_CASE[c]) for c in range(256) if T.AMBIGUOUS_FACES[c].any()})
    assert ambiguous == [3, 6, 7, 10, 12, 13]


@pytest.mark.parametrize("case", range(256))
def test_triangles_use_exactly_the_bipolar_edges(case):
    pos = T.case_signs(case)
    bipolar = {e for e, (a, b) in enumerate(T.EDGES) if pos[a] != pos[b]}
    assert {e for t in T.LORENSEN_TRIANGLES[case] for e in t} == bipolar
    for joined in [(), tuple(T.ambiguous_faces(case))]:
        tris = T.surface(case, joined)
        assert {e for t in tris for e in t if e < 12} == bipolar
        # the boundary of the cube's patch is the set of face segments, each once
        half = {}
        for t in tris:
            for m in range(3):
                a, b = t[m], t[(m + 1) % 3]
                half[(a, b)] = half.get((a, b), 0) + 1
        assert all(n == 1 for n in half.values())   # consistently oriented in the cube
        boundary = {h for h in half if (h[1], h[0]) not in half}
        segments = set()
        for f in range(6):
            for a, b in T._face_segments(case, f, f in joined):
                segments.add((b, a))            # triangles are reversed (outwards)
        assert boundary == segments


def _embedded(case, values=None):
    """The case's signs in the middle cube of a 4x4x4 grid that is -1 outside."""
    grid = -np.ones((4, 4, 4))
    for c in range(8):
        di, dj, dk = T.CORNERS[c]
        v = values[c] if values is not None else (1.0 if (case >> c) & 1 else -1.0)
        grid[1 + di, 1 + dj, 1 + dk] = v
    return grid


@pytest.mark.parametrize("method", ["asymptotic", "topological"])
def test_every_case_embedded_closes_into_a_manifold(method):
    for case in range(1, 256):
        mesh = marching_cubes(_embedded(case), 0.0, method=method, normals=False)
        assert mesh.is_watertight() and mesh.is_manifold() and mesh.is_oriented(), case
        assert mesh.volume() > 0, case


def test_every_flat_configuration_is_closed_when_embedded():
    """Each entry of the flat table (every face decision, every interior
    connection, impossible ones included) glues into the neighbours."""

    flat = T.flat_tables()
    for case in range(256):
        faces = T.ambiguous_faces(case)
        for bits in range(1 << len(faces)):
            joined = [f for m, f in enumerate(faces) if (bits >> m) & 1]
            pairs = T._candidates(case, set(joined))
            for mask in range(1 << len(pairs)):
                merges = [p for m, p in enumerate(pairs) if (mask >> m) & 1]
                got = T.surface(case, joined, merges)
                if got is None:
                    continue
                half = {}
                for t in got:
                    for m in range(3):
                        h = (t[m], t[(m + 1) % 3])
                        assert h not in half
                        half[h] = 1
                boundary = {h for h in half if (h[1], h[0]) not in half}
                segments = {(b, a) for f in range(6)
                            for a, b in T._face_segments(case, f, f in joined)}
                assert boundary == segments, (case, joined, merges)
                # no edge between two vertices of one face except its segments
                for a, b in half:
                    if a < 12 and b < 12 and T._share_face(a, b):
                        assert (a, b) in segments or (b, a) in segments
    assert flat["tri_count"].shape[0] < 2 ** 16


def test_lorensen_complements_of_four_corners_separate_the_negatives():
    # class 10: two opposite edges; its complement is in the same class
    for case in range(256):
        if T.CLASS_OF_CASE[case] != 10:
            continue
        s, comp = T._TRANSPORT[case]
        tri = T.LORENSEN_TRIANGLES[case]
        sep = T.surface(case)
        same = sorted(map(sorted, tri)) == sorted(map(sorted, sep))
        assert same == (not comp) or not comp


def test_interior_labels_body_diagonal():
    # corners 0 and 7 positive: connected through the centre iff the trilinear
    # value at the centre (mean of the corners) is positive
    for neg, joined in ((-0.1, True), (-1.0, False)):
        v = [neg] * 8
        v[0] = v[7] = 1.0
        pos, _ = T.interior_labels(v)
        assert (pos[0] == pos[7]) == joined


def test_face_joined_is_the_asymptotic_decider():
    rng = np.random.default_rng(3)
    for _ in range(200):
        a, c = rng.uniform(0.01, 1, 2)
        b, d = -rng.uniform(0.01, 1, 2)
        values = np.zeros(8)
        values[T.FACES[0]] = [a, b, c, d]
        saddle = (a * c - b * d) / (a + c - b - d)
        assert T.face_joined(values, 0) == (saddle >= 0)
