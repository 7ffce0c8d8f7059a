"""The helpers of ``benchmarks/bench_scaling.py`` (the benchmark itself is not run here)."""

import math

import numpy as np
import pytest

from benchmarks.bench_scaling import BY_NAME, FASTER, KERNELS, growth_exponent, span, verdict


@pytest.mark.parametrize("p", [0.0, 1.0 / 3.0, 1.0, 1.5, 2.0, -0.5])
def test_exponent_of_an_exact_power_law(p):
    sizes = np.array([1e3, 4e3, 16e3, 1e5])
    assert growth_exponent(sizes, 2.5 * sizes**p) == pytest.approx(p, abs=1e-12)


def test_exponent_is_the_least_squares_slope():
    rng = np.random.default_rng(0)
    sizes = np.array([2e3, 8e3, 32e3])
    values = 1e-6 * sizes**1.3 * np.exp(rng.normal(0.0, 0.05, 3))
    slope = np.polyfit(np.log(sizes), np.log(values), 1)[0]
    assert growth_exponent(sizes, values) == pytest.approx(slope, rel=1e-10)


def test_exponent_of_n_log_n_lies_between_one_and_its_local_slope():
    sizes = np.array([5e4, 2e5, 8e5])
    e = growth_exponent(sizes, sizes * np.log(sizes))
    assert 1.0 < e < 1.0 + 1.0 / np.log(5e4)      # d log(n log n) / d log n = 1 + 1/log n


def test_exponent_does_not_depend_on_units():
    sizes = [64**3, 128**3, 256**3]
    values = [0.01, 0.07, 0.6]
    assert growth_exponent(sizes, values) == pytest.approx(
        growth_exponent(np.array(sizes) * 1e-6, np.array(values) * 1e3), abs=1e-12)


def test_exponent_is_nan_for_failed_or_empty_measurements():
    assert math.isnan(growth_exponent([1, 2, 4], [1.0, math.nan, 3.0]))
    assert math.isnan(growth_exponent([1, 2, 4], [1.0, 0.0, 3.0]))


@pytest.mark.parametrize("sizes, values, match", [
    ([1, 2], [1.0, 2.0, 3.0], "same length"),
    ([[1, 2]], [[1.0, 2.0]], "1-D"),
    ([0, 2, 4], [1.0, 2.0, 3.0], "positive"),
    ([3, 3, 3], [1.0, 2.0, 3.0], "two distinct"),
])
def test_exponent_rejects_bad_sizes(sizes, values, match):
    with pytest.raises(ValueError, match=match):
        growth_exponent(sizes, values)


def test_every_required_kernel_is_measured():
    assert set(BY_NAME) == {"marching_squares", "marching_cubes", "dual_contouring",
                            "trilinear", "raycast", "icp", "fpfh_ransac", "poisson",
                            "power_crust", "eigen_crust"}


@pytest.mark.parametrize("kernel", KERNELS, ids=lambda k: k.name)
def test_sizes_span_at_least_eight_times(kernel):
    for quick in (False, True):
        sizes = kernel.quick if quick else kernel.sizes
        assert len(sizes) == 3 and list(sizes) == sorted(set(sizes))
        assert span(kernel, quick=quick) >= 8.0
    assert len(kernel.repeats) == 3 and min(kernel.repeats) >= 0
    assert kernel.quick[-1] <= kernel.sizes[0] * 8    # --quick stays small


def test_sizes_of_the_brief():
    assert BY_NAME["marching_squares"].sizes == (1024, 2048, 4096)
    assert BY_NAME["marching_cubes"].sizes == (128, 256, 512)
    assert BY_NAME["trilinear"].sizes == (1_000_000, 4_000_000, 16_000_000)
    assert BY_NAME["power_crust"].elements(32_000) == 32_000
    assert span(BY_NAME["marching_cubes"]) == 64.0         # (512 / 128)^3
    assert span(BY_NAME["marching_squares"]) == 16.0       # (4096 / 1024)^2


def test_verdict_names_fast_growth_only():
    k = BY_NAME["poisson"]
    slow = {"time ours": 0.3, "time anchor": 0.25, "memory ours": 0.9, "memory anchor": 1.0}
    assert verdict(k, slow) == ""
    fast = dict(slow, **{"memory ours": 1.0 + 2 * FASTER})
    assert verdict(k, fast).startswith("memory (exponent") and k.why in verdict(k, fast)
    above_anchor = dict(slow, **{"time ours": 0.25 + 2 * FASTER})
    assert "anchor's 0.25" in verdict(k, above_anchor)
    failed = dict(slow, **{"time ours": math.nan})
    assert verdict(k, failed) == ""
