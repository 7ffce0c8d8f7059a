"""Cell validity kernels against numpy.linalg.det twins."""

import numpy as np
import pytest
from grid_cases import MESHES, warped_lattice
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.naive.grids import naive_cell_orientation, naive_structured_cells
from volvis_ref.grids._checks import cell_orientation, lattice_orientation

SIMPLEX = {"triangle": True, "tetra": True, "quad": False, "hexahedron": False}


def jittered(points, scale, seed):
    return points + np.random.default_rng(seed).normal(scale=scale, size=points.shape)


@pytest.mark.parametrize("cell_type", list(MESHES))
@pytest.mark.parametrize("noise", [0.0, 0.05, 0.3])
def test_cell_orientation_matches_naive(cell_type, noise):
    points, cells = MESHES[cell_type](seed=1)
    points = jittered(points, noise, seed=2)  # large noise folds and twists cells
    got = cell_orientation(points, cells, simplex=SIMPLEX[cell_type])
    want = naive_cell_orientation(points, cells, cell_type)
    np.testing.assert_array_equal(got, want)
    if noise == 0.0:
        assert (got != 0).all()
    if noise == 0.3 and not SIMPLEX[cell_type]:
        assert (got == 0).any()


@pytest.mark.parametrize("shape", [(4, 5), (3, 4, 3)])
@pytest.mark.parametrize("noise", [0.0, 0.1, 0.4])
def test_lattice_orientation_matches_naive(shape, noise):
    lattice = jittered(warped_lattice(shape, seed=3), noise / max(shape), seed=4)
    points = lattice.reshape(-1, len(shape))
    got = lattice_orientation(points, shape)
    kind = "quad" if len(shape) == 2 else "hexahedron"
    np.testing.assert_array_equal(got, naive_cell_orientation(points, naive_structured_cells(shape),
                                                              kind))


def test_orientation_signs():
    tri = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    assert cell_orientation(tri, np.array([[0, 1, 2], [0, 2, 1], [0, 1, 1]]),
                            simplex=True).tolist() == [1, -1, 0]
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert cell_orientation(square, np.array([[0, 1, 2, 3], [0, 3, 2, 1], [0, 2, 1, 3]]),
                            simplex=False).tolist() == [1, -1, 0]


@settings(max_examples=40, deadline=None)
@given(coords=st.lists(st.floats(-2, 2), min_size=24, max_size=24),
       cell_type=st.sampled_from(list(MESHES)))
def test_orientation_hypothesis(coords, cell_type):
    d = 2 if cell_type in ("triangle", "quad") else 3
    points = np.array(coords[: (24 // d) * d]).reshape(-1, d)
    width = {"triangle": 3, "quad": 4, "tetra": 4, "hexahedron": 8}[cell_type]
    cells = np.arange(len(points) // width * width).reshape(-1, width)
    got = cell_orientation(points, cells, simplex=SIMPLEX[cell_type])
    want = naive_cell_orientation(points, cells, cell_type)
    np.testing.assert_array_equal(got, want)
