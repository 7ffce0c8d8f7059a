"""marching_cubes(method="topological") against an independent topology
oracle (tests/naive/mc_oracle.py): the trilinear interpolant resampled
finely, Betti numbers of its solid, compared with the closed mesh of the
padded volume (components and Euler characteristic).

Which sub-cases exist is settled first (tests/naive/mc_realize.py): of the
table's 654 face sub-entries, 618 have a witness cube and 36 an exact proof
that no trilinear cube realises them; random walks inside each realisable
sub-entry reach 766 configurations (face and interior decisions), in 30
classes under the cube's symmetries and the complement, the sub-cases of
Marching Cubes 33.

The fast tests (the realisability proofs, a few hundred volumes) run in
``make test``; the full sweep (every one of the 766 configurations, three
cubes each, and 10,000 random 4x4x4 volumes) runs on request.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from tests.naive import mc_oracle as O
from tests.naive import mc_realize as R
from volvis_ref.contour import mc_tables as T

#: The full sweeps take minutes; they run on request (``make test`` runs the fast sample):
#: ``VOLVIS_MC_SWEEP=1 .venv/bin/python -m pytest tests/contour/test_mc_oracle.py``
full_sweep = pytest.mark.skipif(
    not os.environ.get("VOLVIS_MC_SWEEP"),
    reason="the full oracle sweep runs with VOLVIS_MC_SWEEP=1 (minutes)")


# --------------------------------------------------------------------------- the oracle itself
def _grid(shape):
    return np.indices(shape).astype(np.float64)


def test_oracle_ball_is_a_sphere():
    g = _grid((9, 9, 9))
    r = np.sqrt(((g - 4.0) ** 2).sum(0))
    topo = O.solid_topology(3.1 - r, n=9)
    assert (topo.b0, topo.b1, topo.b2, topo.chi) == (1, 0, 0, 1)
    assert (topo.surface_components, topo.surface_chi) == (1, 2)


def test_oracle_torus_has_genus_one():
    g = _grid((13, 13, 9))
    rho = np.sqrt((g[0] - 6.0) ** 2 + (g[1] - 6.0) ** 2)
    f = 1.6 - np.sqrt((rho - 3.5) ** 2 + (g[2] - 4.0) ** 2)
    topo = O.solid_topology(f, n=9)
    assert (topo.b0, topo.b1, topo.b2, topo.chi) == (1, 1, 0, 0)
    assert topo.surface_chi == 0


def test_oracle_two_blobs_and_a_hollow_shell():
    g = _grid((14, 8, 8))
    d1 = np.sqrt((g[0] - 3.5) ** 2 + (g[1] - 3.5) ** 2 + (g[2] - 3.5) ** 2)
    d2 = np.sqrt((g[0] - 9.5) ** 2 + (g[1] - 3.5) ** 2 + (g[2] - 3.5) ** 2)
    two = O.solid_topology(np.maximum(2.1 - d1, 2.1 - d2), n=9)
    assert (two.b0, two.b2, two.chi, two.surface_components) == (2, 0, 2, 2)
    g = _grid((9, 9, 9))
    r = np.sqrt(((g - 4.0) ** 2).sum(0))
    shell = O.solid_topology(1.0 - np.abs(r - 2.6), n=9)
    # a thick sphere: one solid with one cavity, two boundary spheres
    assert (shell.b0, shell.b1, shell.b2, shell.chi) == (1, 0, 1, 2)
    assert (shell.surface_components, shell.surface_chi) == (2, 4)


def test_oracle_cubical_euler_of_simple_sets():
    a = np.zeros((5, 5, 5), dtype=bool)
    a[1:4, 1:4, 1:4] = True
    assert O.cubical_euler(a) == 1
    a[2, 2, 2] = False                       # hollow cube: a cavity
    assert O.cubical_euler(a) == 2
    ring = np.zeros((5, 5, 3), dtype=bool)
    ring[1:4, 1:4, 1] = True
    ring[2, 2, 1] = False                    # a square ring: a circle
    assert O.cubical_euler(ring) == 0
    diag = np.zeros((3, 3, 3), dtype=bool)
    diag[0, 0, 0] = diag[1, 1, 1] = True     # closed cubes touching at a corner
    assert O.cubical_euler(diag) == 1
    assert O.voxel_topology(diag).b0 == 1


def test_oracle_resample_is_the_trilinear_interpolant():
    rng = np.random.default_rng(3)
    v = rng.uniform(-1, 1, (3, 2, 4))
    n = 5
    fine = O.resample(v, n)
    assert fine.shape == (11, 6, 16)
    assert np.array_equal(fine[::n, ::n, ::n], v)
    # a fine sample against the formula of the cube around it
    for (a, b, c) in [(0, 0, 0), (7, 3, 11), (9, 4, 14), (4, 2, 6), (10, 5, 15)]:
        x, y, z = a / n, b / n, c / n
        i, j, k = min(int(x), 1), min(int(y), 0), min(int(z), 2)
        tx, ty, tz = x - i, y - j, z - k
        want = 0.0
        for di in (0, 1):
            for dj in (0, 1):
                for dk in (0, 1):
                    w = ((tx if di else 1 - tx) * (ty if dj else 1 - ty)
                         * (tz if dk else 1 - tz))
                    want += w * v[i + di, j + dj, k + dk]
        assert fine[a, b, c] == pytest.approx(want, abs=1e-12)


def _cube(values):
    """2x2x2 volume from 8 values in corner order of mc_tables."""
    v = np.zeros((2, 2, 2))
    for c, (di, dj, dk) in enumerate(T.CORNERS):
        v[di, dj, dk] = values[c]
    return v


@pytest.mark.parametrize("others, joined", [(-0.2, True), (-0.5, False)])
def test_oracle_single_cube_tunnel(others, joined):
    # corners 0 and 7 (opposite) positive, the rest negative. Along the main
    # diagonal f(t,t,t) = (1-t)^3 + t^3 + 3 others t (1-t): at t = 1/2 it is
    # 1/4 + 3 others / 4, positive for others = -0.2, so the two corners are
    # joined by a tube. For others = -0.5 the interpolant is negative on the
    # whole plane x + y + z = 3/2 (checked densely below), which separates them.
    values = [1.0] + [others] * 6 + [1.0]
    v = _cube(values)
    if not joined:
        s = np.linspace(0, 1, 201)
        x, y = np.meshgrid(s, s, indexing="ij")
        z = 1.5 - x - y
        ok = (z >= 0) & (z <= 1)
        f = sum(values[c] * np.where(di, x, 1 - x) * np.where(dj, y, 1 - y)
                * np.where(dk, z, 1 - z) for c, (di, dj, dk) in enumerate(T.CORNERS))
        assert np.all(f[ok] < 0)
    topo = O.solid_topology(v, n=61)
    assert topo.b0 == (1 if joined else 2)
    assert topo.chi == (1 if joined else 2)


def test_oracle_padding_does_not_change_topology():
    # the deformation-retraction argument of the module docstring, checked:
    # the solid of the padded volume has the Betti numbers of the box's solid
    for idx, v in O.random_volumes(6, (3, 3, 3), seed=11):
        inner = O.solid_topology(v, n=31)
        padded = O.solid_topology(O.pad_volume(v), n=31)
        assert padded == inner, idx


def test_oracle_catches_the_classic_table():
    # the oracle is not blind: over random volumes it finds the lorensen
    # table wrong (holes or wrong topology) on a good share of them
    wrong = sum(O.lorensen_wrong(v) for _, v in O.random_volumes(20, (3, 3, 3), seed=5))
    assert wrong >= 5


# --------------------------------------------------------------------------- sweeps
def _disagreements(volumes, ns=(61, 121)):
    bad = []
    for key, v in volumes:
        r = O.check(v, ns=ns)
        if not r.agree:
            bad.append((key, r))
    return bad


# canonical case (smallest case number of its orbit under the 48 symmetries and
# the complement) -> Marching Cubes 33 sub-cases it holds (Chernyaev 1995). With
# reflections 11 and 14 are one class, and so are 12.2 and 12.3: 30 classes in all
MC33 = {1: ["1"], 3: ["2"], 6: ["3.1", "3.2"], 24: ["4.1.1", "4.1.2"], 7: ["5"],
        25: ["6.1.1", "6.1.2", "6.2"], 22: ["7.1", "7.2", "7.3", "7.4.1", "7.4.2"],
        15: ["8"], 23: ["9"], 60: ["10.1.1", "10.1.2", "10.2"], 27: ["11 / 14"],
        30: ["12.1.1", "12.1.2", "12.2 / 12.3"],
        105: ["13.1", "13.2", "13.3", "13.4", "13.5.1", "13.5.2"]}


def _canonical_case(case):
    return min(_case_of(w) for w in R.images(np.where(T.case_signs(case), 1.0, -1.0)))


def _case_of(values):
    return sum(1 << c for c in range(8) if values[c] >= 0)


def _sub_of_config(cfg):
    """The face sub-entry a configuration of the flat table belongs to."""
    return int(np.searchsorted(T.flat_tables()["cfg_base"], cfg, side="right")) - 1


def _case_of_config(cfg):
    return int(np.searchsorted(T.flat_tables()["sub_base"], _sub_of_config(cfg),
                               side="right")) - 1


def test_face_subentries_realisable_exactly_when_the_lp_says():
    # every face sub-entry has a witness cube or an exact proof that none exists
    flat = T.flat_tables()
    assert int(flat["sub_base"][256]) - 2 == 654        # sub-entries of cases 1..254
    realised, proved = [], []
    for case, bits in R.sub_entries():
        v = R.witness(case, bits)
        y = R.certificate(case, bits)
        assert (v is None) != (y is None), (case, bits)
        if v is None:
            proved.append(case)
            continue
        # the witness lands in its own sub-entry under the table's decider
        sub = _sub_of_config(T.cell_config(list(v), "topological"))
        assert sub == int(flat["sub_base"][case]) + bits, (case, bits)
        realised.append(case)
    assert len(realised) == 618 and len(proved) == 36
    # the impossible ones are all in the two checkerboard cases (6 ambiguous faces)
    assert sorted(set(proved)) == [105, 150]
    assert proved.count(105) == proved.count(150) == 18
    # why: on a checkerboard the two faces of an opposite pair hold all eight corners,
    # so their inequalities sum to one form for all three pairs; a pair joined on both
    # faces and another separated on both contradict each other, and nothing else does
    for case in (105, 150):
        faces = T.ambiguous_faces(case)
        assert faces == list(range(6))                     # face 2a, 2a + 1: axis a
        for bits in range(64):
            pairs = [(bits >> (2 * a)) & 3 for a in range(3)]
            clash = 3 in pairs and 0 in pairs
            assert (R.witness(case, bits) is None) == clash, (case, bits)


@pytest.fixture(scope="module")
def walked():
    return R.symmetric_closure(R.reach(120, seed=0))


@pytest.fixture(scope="module")
def walked_again():
    return R.reach(40, seed=2)


def test_walks_reach_the_marching_cubes_33_classes(walked):
    closure, classes = walked
    per_case = {}
    for smallest in classes:
        case = _case_of_config(smallest)
        per_case.setdefault(_canonical_case(case), []).append(smallest)
    assert {c: len(v) for c, v in per_case.items()} == {c: len(v) for c, v in MC33.items()}
    assert len(classes) == 30
    # every configuration of the closure is reached by its example, and more walking
    # (another seed, more steps) finds no configuration outside it
    assert all(T.cell_config(list(v), "topological") == cfg for cfg, v in closure.items())
    more = R.reach(300, seed=1)
    assert set(more) <= set(closure)
    assert len(closure) == 766


def test_subcase_sample(walked):
    # one example of every fifth configuration (all of them in the full sweep)
    closure, _ = walked
    vols = [(cfg, _cube(v)) for cfg, v in sorted(closure.items()) if cfg % 5 == 0]
    assert len(vols) > 140
    assert _disagreements(vols, ns=(121, 241)) == []


def test_random_single_cubes_sample():
    vols = list(O.random_volumes(150, (2, 2, 2), seed=1))
    assert _disagreements(vols, ns=(121, 241)) == []


def test_random_small_volumes_sample():
    vols = list(O.random_volumes(25, (4, 4, 4), seed=2))
    vols += list(O.random_volumes(60, (3, 3, 3), seed=2))
    assert _disagreements(vols) == []


#: the full sweeps, in chunks so that ``-n 2`` shares them between the cores
SWEEP_CHUNKS = 20


@pytest.mark.slow
@full_sweep
@pytest.mark.parametrize("chunk", range(SWEEP_CHUNKS))
def test_exhaustive_subcase_sweep(walked, walked_again, chunk):
    # every realisable configuration (766): its example, its mirror image and two
    # further cubes of its sub-entry's walk, each against the oracle
    closure, _ = walked
    extra = walked_again
    vols = []
    for i, (cfg, v) in enumerate(sorted(closure.items())):
        if i % SWEEP_CHUNKS != chunk:
            continue
        vols.append((cfg, _cube(v)))
        vols.append((cfg, _cube(R.images(v)[2])))
        if cfg in extra:
            vols.append((cfg, _cube(extra[cfg])))
    assert _disagreements(vols, ns=(121, 241)) == []


@pytest.mark.slow
@full_sweep
@pytest.mark.parametrize("chunk", range(SWEEP_CHUNKS))
def test_random_4x4x4_sweep(chunk):
    # 10,000 random 4x4x4 volumes (27 cubes each, values uniform in [-1, 1])
    per = 10_000 // SWEEP_CHUNKS
    vols = list(O.random_volumes(10_000, (4, 4, 4), seed=6))[chunk * per:(chunk + 1) * per]
    assert _disagreements(vols, ns=(61, 121, 241)) == []


def test_near_contact_needs_the_finest_sampling():
    # found by the sweep (seed 7, index 2762 of 4x4x4 volumes): at n = 121 the
    # oracle joined the two positive edges of this cube (case 195, two
    # opposite edges positive, both faces separated) while our mesh keeps two
    # pieces; at n = 241 the oracle separates them too: the pieces come closer
    # than 1/121 of a cell. A resolution limit of the oracle, not a mesh bug.
    vals = [0.5002906254787785, 0.19942250812810958, -0.519867231045642, -0.9800512402654431,
            -0.40521584012616074, -0.5736689965328423, 0.4210316049049645, 0.9424033589002212]
    cube = _cube(vals)
    assert O.solid_topology(cube, n=121).b0 == 1
    assert O.solid_topology(cube, n=241).b0 == 2
    r = O.check(cube, ns=(121, 241))
    assert r.agree and r.ours == (2, 4), r
