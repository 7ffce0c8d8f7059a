"""A correct submission of the "marching-cubes" assignment (full marks)."""

import numpy as np

# the classic table: MC_TRIANGLES[case] holds 3 hex digits (VTK edges) per triangle
MC_TRIANGLES = (
    "", "038", "091", "381189", "21a", "803a21", "09229a", "9a39383a2", "2b3", "2b00b8", "b32910",
    "89282b291", "1a33ab", "b81b1a180", "ab0a090b3", "89bb9a", "487", "034437", "109748",
    "379391974", "21a487", "034437a21", "09229a748", "37227aa79974", "4872b3", "02707472b",
    "4872b3091", "49779272b291", "b3aa31487", "01441b4b7b1a", "b3aa39930874", "a79ab7749", "459",
    "380594", "450051", "134145438", "21a459", "21a459038", "04a0a2a45", "23a34a38445a", "4592b3",
    "80bb02594", "105504b32", "12552858482b", "1a33ab459", "ab5b85845901", "4505a0ab0b30",
    "b4ab8445a", "597798", "750703059", "518587810", "753351", "59779821a", "5977933901a2",
    "20a07a08775a", "7a375aa23", "8799752b3", "02992552772b", "75b51b12b308", "5275122b7",
    "75885931bb1a", "0790a701aab7759", "0a307a08775aab3", "75b5ab", "6a5", "0386a5", "0916a5",
    "9188136a5", "216615", "216615803", "205256509", "625285238895", "32b56a", "2b00b856a",
    "6a50912b3", "91881bb12a56", "15b1b3b56", "5616b1b81801", "6b55b05090b3", "85b89556b", "874a56",
    "743340a56", "0916a5487", "13a37a76a549", "561162874", "236376014154", "092296695487",
    "934963956623374", "2b34876a5", "2b00b44b76a5", "0836b74952a1", "6a54979279122b7",
    "31815854876b", "b16b41b74401156", "4876b5b05b30095", "9b495b56bb74", "6a44a9", "94aa46380",
    "46141016a", "6a4a14134384", "629694921", "468628238019", "042462", "634623384", "6a44a932b",
    "6b4b842a0a90", "6a44a00a12b3", "14a1b412bb8446a", "4696396b3319", "1b014b19446bb80",
    "4b046bb30", "4686b8", "98696a687", "76336939096a", "08118616a687", "3613766a1", "216196986876",
    "961936903376621", "286208876", "627237", "87997aa76b32", "70b7a076aa9002b", "2b30818618766a1",
    "71b7616a112b", "6976396b3319987", "6b7019", "0630868766b3", "6b7", "67b", "03867b", "67b091",
    "38118967b", "7b61a2", "03867b21a", "a299207b6", "8979a7a67b23", "672273", "268280867",
    "327726910", "261169968867", "31636761a", "0181681a6678", "7363963099a6", "9689a6678", "48668b",
    "40b4b6b03", "48668b109", "49669363b391", "b688641a2", "64a40a01a23b", "64bb4820aa09",
    "3923693b66499a2", "643632348", "024426", "486682283091", "692649912", "64aa41143348",
    "4164011a6", "3683963099a6648", "64a49a", "945b67", "67b038459", "450051b67", "3811855847b6",
    "45921a67b", "03867b45921a", "20b04b47b65a", "67b23a34a38445a", "672273945", "029269659478",
    "263367041145", "827852845512267", "1a33a77a6594", "4590181681a6678", "a05a70a67730045",
    "8a784a45aa67", "8b58595b6", "65b50b59003b", "51661bb18810", "1b513bb65", "9818b1b21a65",
    "21a65b50b59003b", "5865285a22088b6", "3523b5b655a2", "652258283859", "250265590",
    "850825832265510", "261651", "63a69365998331a", "0690161a6659", "08365a", "65a", "7b55ba",
    "7b55ba038", "a5bb57091", "7858953b1ba1", "57252127b", "7b55b11b2380", "0929525727b2",
    "25b28523889557b", "73a7a5a32", "2a00a70787a5", "57973930912a", "2812582a5578891", "735315",
    "581578801", "705730095", "579789", "ba4b484a5", "40550aa0bb03", "a5bb58854910",
    "4b541b49113bba5", "1525825488b2", "b43b14b21154403", "5295825488b2209", "49523b",
    "2a33a43484a5", "0a402aa54", "0912a3a43a54483", "2412a4a54491", "143154483", "405015",
    "358305095548", "495", "a97a7b794", "ba3a93903847", "0414b147bba1", "4184b147bba1138",
    "4797297b2219", "0384797297b2219", "0720477b2", "4284727b2238", "3272a7a97947",
    "7a470a78002aa94", "a72a07a10047732", "2a1478", "397319947", "170197947780", "043473", "478",
    "8b9ba9", "a0ba9003b", "b18ba1108", "13a3ba", "8298b2219", "b93b29219903", "20b08b", "23b",
    "93a98332a", "0292a9", "8a083a32aa10", "2a1", "318198", "019", "083", "",
)

VTK_CORNERS = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0),
               (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]


def mc_case_index(volume, level):
    f = np.asarray(volume, dtype=np.float64)
    ni, nj, nk = f.shape
    index = np.zeros((ni - 1, nj - 1, nk - 1), dtype=np.int64)
    for v, (a, b, c) in enumerate(VTK_CORNERS):
        positive = f[a:ni - 1 + a, b:nj - 1 + b, c:nk - 1 + c] >= level
        index += positive.astype(np.int64) << v
    return index


def mc_edge_vertex(p0, p1, f0, f1, level):
    p0 = np.asarray(p0, dtype=np.float64)
    p1 = np.asarray(p1, dtype=np.float64)
    t = (level - np.asarray(f0, dtype=np.float64)) / (np.asarray(f1, dtype=np.float64)
                                                       - np.asarray(f0, dtype=np.float64))
    return p0 + t[:, None] * (p1 - p0)


def face_saddle_decider(f00, f10, f11, f01, level):
    a, b, c, d = (np.asarray(x, dtype=np.float64) - level for x in (f00, f10, f11, f01))
    return np.where(a >= 0, a * c >= b * d, b * d >= a * c)


def marching_cubes(volume, level):
    f = np.asarray(volume, dtype=np.float64)
    ni, nj, nk = f.shape
    offsets = np.array([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0),
                        (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)])
    edges = [(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4),
             (0, 4), (1, 5), (2, 6), (3, 7)]
    inside = f >= level
    # one vertex per bipolar grid edge: edge_id[a][p] is the vertex on the edge p -> p + e_a
    edge_id, vertices, n = [], [], 0
    for a in range(3):
        lo = tuple(slice(0, s - 1) if b == a else slice(None) for b, s in enumerate(f.shape))
        hi = tuple(slice(1, s) if b == a else slice(None) for b, s in enumerate(f.shape))
        bipolar = inside[lo] != inside[hi]
        ids = np.full(bipolar.shape, -1, dtype=np.int64)
        ids[bipolar] = n + np.arange(np.count_nonzero(bipolar))
        n += np.count_nonzero(bipolar)
        p0 = np.argwhere(bipolar).astype(np.float64)
        f0, f1 = f[lo][bipolar], f[hi][bipolar]
        p0[:, a] += (level - f0) / (f1 - f0)
        edge_id.append(ids)
        vertices.append(p0)
    vertices = np.concatenate(vertices) if n else np.empty((0, 3))
    # case index of every cube (VTK corner order)
    case = np.zeros((ni - 1, nj - 1, nk - 1), dtype=np.int64)
    for v, (a, b, c) in enumerate(offsets):
        case |= inside[a:ni - 1 + a, b:nj - 1 + b, c:nk - 1 + c].astype(np.int64) << v
    cubes = np.argwhere((case > 0) & (case < 255))
    # the vertex of each of the 12 edges of those cubes
    cube_vertex = np.empty((len(cubes), 12), dtype=np.int64)
    for e, (c0, c1) in enumerate(edges):
        lower = cubes + np.minimum(offsets[c0], offsets[c1])
        axis = int(np.argmax(np.abs(offsets[c1] - offsets[c0])))
        cube_vertex[:, e] = edge_id[axis][lower[:, 0], lower[:, 1], lower[:, 2]]
    # the table as an array (256, 5, 3) of edges, -1 padded
    table = np.full((256, 5, 3), -1, dtype=np.int64)
    for c, entry in enumerate(MC_TRIANGLES):
        digits = [int(ch, 16) for ch in entry]
        table[c, :len(digits) // 3] = np.reshape(digits, (-1, 3))
    tris = table[case[cubes[:, 0], cubes[:, 1], cubes[:, 2]]]          # (m, 5, 3)
    which, slot = np.nonzero(tris[:, :, 0] >= 0)
    faces = np.take_along_axis(cube_vertex[which], tris[which, slot], axis=1)
    return vertices, faces.astype(np.int64)


def marching_cubes_asymptotic(volume, level):
    """Marching cubes with the asymptotic decider on every ambiguous face: watertight.

    Returns ``(vertices, faces)`` like ``marching_cubes``: one vertex per
    bipolar grid edge (then one centroid per polygon triangulated around
    it), triangles wound so that ``cross(v1 - v0, v2 - v0)`` points towards
    lower values.
    """
    f = np.asarray(volume, dtype=np.float64)
    ni, nj, nk = f.shape
    offsets = np.array([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0),
                        (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)])
    edges = [(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4),
             (0, 4), (1, 5), (2, 6), (3, 7)]
    edge_of = {frozenset(e): n for n, e in enumerate(edges)}
    # the six faces, corners counter-clockwise seen from outside the cube
    faces6 = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (3, 7, 6, 2), (0, 4, 7, 3), (1, 2, 6, 5)]
    inside = f >= level
    edge_id, vertices, n = [], [], 0
    for a in range(3):
        lo = tuple(slice(0, s - 1) if b == a else slice(None) for b, s in enumerate(f.shape))
        hi = tuple(slice(1, s) if b == a else slice(None) for b, s in enumerate(f.shape))
        bipolar = inside[lo] != inside[hi]
        ids = np.full(bipolar.shape, -1, dtype=np.int64)
        ids[bipolar] = n + np.arange(np.count_nonzero(bipolar))
        n += np.count_nonzero(bipolar)
        p0 = np.argwhere(bipolar).astype(np.float64)
        f0, f1 = f[lo][bipolar], f[hi][bipolar]
        p0[:, a] += (level - f0) / (f1 - f0)
        edge_id.append(ids)
        vertices.append(p0)
    vertices = np.concatenate(vertices) if n else np.empty((0, 3))
    case = np.zeros((ni - 1, nj - 1, nk - 1), dtype=np.int64)
    for v, (a, b, c) in enumerate(offsets):
        case |= inside[a:ni - 1 + a, b:nj - 1 + b, c:nk - 1 + c].astype(np.int64) << v
    cubes = np.argwhere((case > 0) & (case < 255))
    cube_vertex = np.empty((len(cubes), 12), dtype=np.int64)
    for e, (c0, c1) in enumerate(edges):
        lower = cubes + np.minimum(offsets[c0], offsets[c1])
        axis = int(np.argmax(np.abs(offsets[c1] - offsets[c0])))
        cube_vertex[:, e] = edge_id[axis][lower[:, 0], lower[:, 1], lower[:, 2]]
    triangles, centres = [], []
    for q, cube in enumerate(cubes):
        g = f[tuple((cube + offsets).T)] - level          # the 8 corner values, shifted
        pos = g >= 0
        following = {}                                     # leaving edge -> entering edge
        ambiguous = False
        for face in faces6:
            e = [edge_of[frozenset((face[k], face[(k + 1) % 4]))] for k in range(4)]
            s = [pos[c] for c in face]
            leaving = [k for k in range(4) if s[k] and not s[(k + 1) % 4]]
            entering = [k for k in range(4) if not s[k] and s[(k + 1) % 4]]
            if len(leaving) == 1:
                following[e[leaving[0]]] = e[entering[0]]
            elif len(leaving) == 2:                        # an ambiguous face
                ambiguous = True
                a, b, c, d = (g[x] for x in face)
                joined = a * c >= b * d if s[0] else b * d >= a * c
                for k in leaving:                          # joined: cut off the outside corner
                    following[e[k]] = e[(k + 1) % 4] if joined else e[(k - 1) % 4]
        while following:                                   # each cycle is one polygon
            start = next(iter(following))
            ring = [start]
            while following[ring[-1]] != start:
                ring.append(following.pop(ring[-1]))
            following.pop(ring[-1])
            ids = cube_vertex[q, ring]
            if len(ids) <= 5 or not ambiguous:
                triangles += [(ids[0], ids[t + 1], ids[t]) for t in range(1, len(ids) - 1)]
            else:   # may cross an ambiguous face twice: a diagonal could lie in that face
                centre = n + len(centres)
                centres.append(vertices[ids].mean(axis=0))
                triangles += [(centre, ids[(t + 1) % len(ids)], ids[t]) for t in range(len(ids))]
    vertices = np.concatenate([vertices, np.reshape(centres, (-1, 3))])
    faces = np.array(triangles, dtype=np.int64).reshape(-1, 3)
    return vertices, faces
