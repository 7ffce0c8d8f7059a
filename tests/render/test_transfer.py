"""volvis_ref.render.transfer: 1D and 2D transfer functions, presets, histograms."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import volvis_ref as vr
from tests.naive.render_extras import naive_histogram, naive_tf_1d
from volvis_ref.render.transfer import (
    PRESETS,
    RectangleWidget,
    TransferFunction1D,
    TransferFunction2D,
    TriangleWidget,
    correct_opacity,
    histogram,
    joint_histogram,
)

SETTINGS = settings(max_examples=40, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])
POINTS = [-1.0, 0.0, 2.0, 2.5]
COLORS = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.2, 0.4, 1.0], [1.0, 1.0, 1.0]]
ALPHAS = [0.0, 0.5, 0.25, 1.0]


def _tf(**kw):
    return TransferFunction1D(POINTS, COLORS, ALPHAS, **kw)


# ----------------------------------------------------------------- 1D evaluation

def test_exact_at_control_points():
    tf = _tf()
    out = tf(POINTS)
    np.testing.assert_array_equal(out[:, :3], COLORS)
    np.testing.assert_array_equal(out[:, 3], ALPHAS)


def test_linear_between_and_clamped_outside():
    tf = _tf()
    out = tf([-0.5, 1.0, 2.25, -5.0, 7.0])
    np.testing.assert_allclose(out[0], [0.5, 0.0, 0.0, 0.25])
    np.testing.assert_allclose(out[1], [0.6, 0.2, 0.5, 0.375])
    np.testing.assert_allclose(out[2], [0.6, 0.7, 1.0, 0.625])
    np.testing.assert_array_equal(out[3], COLORS[0] + [ALPHAS[0]])
    np.testing.assert_array_equal(out[4], COLORS[-1] + [ALPHAS[-1]])


@pytest.mark.parametrize("seed", range(5))
def test_matches_naive_twin(seed):
    rng = np.random.default_rng(seed)
    m = int(rng.integers(2, 9))
    values = np.sort(rng.uniform(-10, 10, m)) + np.arange(m) * 1e-3
    colors, alphas = rng.random((m, 3)), rng.random(m)
    x = rng.uniform(-12, 12, (7, 11))
    tf = TransferFunction1D(values, colors, alphas)
    got = tf(x)
    assert got.shape == (7, 11, 4)
    np.testing.assert_allclose(got, naive_tf_1d(values, colors, alphas, x), atol=1e-12)


@SETTINGS
@given(st.lists(st.floats(-1e3, 1e3), min_size=2, max_size=8, unique=True),
       st.lists(st.floats(-2e3, 2e3), min_size=1, max_size=20), st.integers(0, 2**31))
def test_matches_naive_twin_hypothesis(points, x, seed):
    values = np.sort(np.asarray(points))
    if np.any(np.diff(values) <= 0):
        return
    rng = np.random.default_rng(seed)
    colors, alphas = rng.random((len(values), 3)), rng.random(len(values))
    tf = TransferFunction1D(values, colors, alphas)
    np.testing.assert_allclose(tf(x), naive_tf_1d(values, colors, alphas, x), atol=1e-9)


def test_scalar_empty_and_nan_queries():
    tf = _tf()
    assert tf(0.0).shape == (4,)
    assert tf(np.zeros(0)).shape == (0, 4)
    out = tf([np.nan, 0.0])
    assert np.all(np.isnan(out[0])) and np.all(np.isfinite(out[1]))


@pytest.mark.parametrize("n", [2, 17, 256])
def test_lut_matches_call(n):
    tf = _tf()
    lut, lo, hi = tf.to_lut(n)
    assert lut.shape == (n, 4) and (lo, hi) == (-1.0, 2.5)
    np.testing.assert_allclose(lut, tf(np.linspace(lo, hi, n)), atol=0, rtol=0)


def test_lut_interpolated_approaches_call():
    tf = _tf()
    lut, lo, hi = tf.to_lut(4096)
    x = np.random.default_rng(3).uniform(lo, hi, 500)
    pos = (x - lo) / (hi - lo) * (len(lut) - 1)
    approx = np.stack([np.interp(pos, np.arange(len(lut)), lut[:, c]) for c in range(4)], -1)
    np.testing.assert_allclose(approx, tf(x), atol=2e-3)


def test_attributes_and_reference_step():
    tf = _tf(reference_step=0.5)
    assert tf.ndim == 1 and tf.reference_step == 0.5
    assert tf.with_reference_step(2.0).reference_step == 2.0
    with pytest.raises(ValueError):
        tf.values[0] = 3.0
    assert "4 control points" in repr(tf)


# ----------------------------------------------------------------- presets and colormaps

@pytest.mark.parametrize("name", sorted(PRESETS))
def test_presets_valid(name):
    tf = TransferFunction1D.preset(name, -1000, 1000)
    lut, lo, hi = tf.to_lut(256)
    assert (lo, hi) == (-1000.0, 1000.0)
    assert np.all((lut >= 0) & (lut <= 1))
    assert lut[:, 3].max() > 0.5 or name == "ct-soft-tissue"
    assert lut[0, 3] == 0.0                      # air is transparent


def test_ct_presets_tuned_for_the_phantom():
    m = vr.datasets.PHANTOM_MATERIALS
    bone = TransferFunction1D.preset("ct-bone")
    hu = {k: v for k, (_, v) in m.items()}
    assert bone([hu["bone"]])[0, 3] > 0.9
    for k in ("air", "soft_tissue", "fluid", "vessel"):
        assert bone([hu[k]])[0, 3] == 0.0
    soft = TransferFunction1D.preset("ct-soft-tissue")
    a = {k: soft([v])[0, 3] for k, v in hu.items()}
    assert a["air"] == 0 and 0 < a["soft_tissue"] < 0.1
    assert a["vessel"] > 0.3 and a["bone"] > 0.5
    assert soft([hu["vessel"]])[0, 0] > 2 * soft([hu["vessel"]])[0, 1]   # red vessels


def test_preset_stretched():
    tf = TransferFunction1D.preset("grey", 2.0, 4.0)
    np.testing.assert_allclose(tf([3.0]), [[0.5, 0.5, 0.5, 0.5]])


def test_from_colormap():
    import matplotlib

    tf = TransferFunction1D.from_colormap("viridis", 0.0, 10.0, n_points=11)
    np.testing.assert_allclose(tf(np.arange(11.0))[:, :3],
                               matplotlib.colormaps["viridis"](np.linspace(0, 1, 11))[:, :3])
    np.testing.assert_allclose(tf([0.0, 5.0, 10.0])[:, 3], [0.0, 0.5, 1.0])
    const = TransferFunction1D.from_colormap("bone", 0.0, 1.0, opacity=0.3)
    np.testing.assert_allclose(const(np.linspace(0, 1, 9))[:, 3], 0.3)
    arr = TransferFunction1D.from_colormap("hot", 0.0, 1.0, opacity=[0.0, 1.0, 0.0])
    np.testing.assert_allclose(arr([0.0, 0.5, 1.0])[:, 3], [0.0, 1.0, 0.0])


@pytest.mark.parametrize("kwargs, exc, word", [
    (dict(cmap="no-such-map", lo=0, hi=1), ValueError, "cmap"),
    (dict(cmap=3, lo=0, hi=1), TypeError, "cmap"),
    (dict(cmap="viridis", lo=1, hi=1), ValueError, "hi"),
    (dict(cmap="viridis", lo=0, hi=1, opacity=1.5), ValueError, "opacity"),
    (dict(cmap="viridis", lo=0, hi=1, opacity="flat"), ValueError, "opacity"),
    (dict(cmap="viridis", lo=0, hi=1, n_points=1), ValueError, "n_points"),
])
def test_from_colormap_bad_input(kwargs, exc, word):
    with pytest.raises(exc, match=word):
        TransferFunction1D.from_colormap(**kwargs)


def test_preset_bad_input():
    with pytest.raises(ValueError, match="name"):
        TransferFunction1D.preset("rainbow")
    with pytest.raises(ValueError, match="hi"):
        TransferFunction1D.preset("grey", 1.0, 0.0)


# ----------------------------------------------------------------- 1D bad input

@pytest.mark.parametrize("values, colors, alphas, exc, word", [
    ([0.0, 2.0, 1.0], COLORS[:3], ALPHAS[:3], ValueError, "values.*unsorted"),
    ([0.0, 1.0, 1.0], COLORS[:3], ALPHAS[:3], ValueError, "values.*duplicate"),
    ([0.0], COLORS[:1], ALPHAS[:1], ValueError, "values"),
    ([0.0, np.nan], COLORS[:2], ALPHAS[:2], ValueError, "values"),
    ([0.0, np.inf], COLORS[:2], ALPHAS[:2], ValueError, "values"),
    ([[0.0, 1.0]], COLORS[:2], ALPHAS[:2], ValueError, "values"),
    ([0.0, 1.0], [[0, 0, 0], [1.2, 0, 0]], ALPHAS[:2], ValueError, "colors"),
    ([0.0, 1.0], [[0, 0, 0], [-0.1, 0, 0]], ALPHAS[:2], ValueError, "colors"),
    ([0.0, 1.0], [[0, 0], [1, 0]], ALPHAS[:2], ValueError, "colors"),
    ([0.0, 1.0], COLORS[:3], ALPHAS[:2], ValueError, "colors"),
    ([0.0, 1.0], [[0, 0, 0], [np.nan, 0, 0]], ALPHAS[:2], ValueError, "colors"),
    ([0.0, 1.0], COLORS[:2], ALPHAS[:3], ValueError, "opacities"),
    ([0.0, 1.0], COLORS[:2], [0.0, 1.5], ValueError, "opacities"),
    ([0.0, 1.0], COLORS[:2], [0.0, np.nan], ValueError, "opacities"),
    (["a", "b"], COLORS[:2], ALPHAS[:2], TypeError, "values"),
])
def test_bad_control_points(values, colors, alphas, exc, word):
    with pytest.raises(exc, match=word):
        TransferFunction1D(values, colors, alphas)


def test_bad_reference_step_and_query():
    with pytest.raises(ValueError, match="reference_step"):
        _tf(reference_step=0.0)
    with pytest.raises(ValueError, match="x"):
        _tf()([np.inf])
    with pytest.raises(TypeError, match="x"):
        _tf()(["a"])
    with pytest.raises(ValueError, match="n"):
        _tf().to_lut(1)


def test_inputs_not_modified():
    values = np.array(POINTS)
    colors = np.array(COLORS)
    alphas = np.array(ALPHAS)
    copies = [values.copy(), colors.copy(), alphas.copy()]
    tf = TransferFunction1D(values, colors, alphas)
    values[0] = -50.0                      # the TF keeps its own copy
    assert tf.values[0] == -1.0
    x = np.linspace(-2, 3, 20)
    xc = x.copy()
    tf(x)
    np.testing.assert_array_equal(x, xc)
    np.testing.assert_array_equal(colors, copies[1])
    np.testing.assert_array_equal(alphas, copies[2])


# ----------------------------------------------------------------- opacity correction

def test_correct_opacity():
    a = np.array([0.0, 0.3, 1.0])
    np.testing.assert_allclose(correct_opacity(a, step=1.0), a)
    np.testing.assert_allclose(correct_opacity(a, step=2.0), 1 - (1 - a) ** 2)
    # Two half steps compose to one full step.
    half = correct_opacity(a, step=0.5, reference_step=1.0)
    np.testing.assert_allclose(1 - (1 - half) ** 2, a)
    with pytest.raises(ValueError, match="alpha"):
        correct_opacity([1.5], step=1.0)
    with pytest.raises(ValueError, match="step"):
        correct_opacity([0.5], step=0.0)


# ----------------------------------------------------------------- 2D

def _tf2():
    return TransferFunction2D(
        [RectangleWidget((0.0, 1.0), (0.0, 2.0), (1.0, 0.0, 0.0), 0.4),
         TriangleWidget(0.5, 0.2, (1.0, 4.0), (0.0, 0.0, 1.0), 0.8)],
        value_range=(0.0, 1.0), gradient_range=(0.0, 4.0))


def test_rectangle_widget():
    w = RectangleWidget((0.0, 1.0), (0.0, 2.0), (1.0, 0.0, 0.0), 0.4)
    v = np.array([0.0, 0.5, 1.0, 1.01, 0.5, 0.5])
    g = np.array([0.0, 2.0, 1.0, 1.0, 2.01, -0.0])
    np.testing.assert_array_equal(w.weight(v, g), [0.4, 0.4, 0.4, 0.0, 0.0, 0.4])


def test_triangle_widget_widens_with_gradient():
    w = TriangleWidget(0.5, 0.2, (1.0, 4.0), (0.0, 0.0, 1.0), 0.8)
    # At g = 4 the half width is 0.2, at g = 2 it is 0.1.
    np.testing.assert_allclose(w.weight(np.array([0.5, 0.6, 0.7, 0.6, 0.55]),
                                        np.array([4.0, 4.0, 4.0, 2.0, 2.0])),
                               [0.8, 0.4, 0.0, 0.0, 0.4], atol=1e-12)
    assert w.weight(np.array([0.5]), np.array([0.5]))[0] == 0.0   # below gradient_range
    assert w.weight(np.array([0.5]), np.array([4.5]))[0] == 0.0   # above


def test_tf2d_sum_of_widgets():
    tf = _tf2()
    out = tf([0.5, 0.5, 0.9, 1.5], [3.0, 1.5, 3.0, 3.0])
    # (0.5, 3): triangle only (0.8, blue) -- rectangle ends at g = 2.
    np.testing.assert_allclose(out[0], [0.0, 0.0, 1.0, 0.8])
    # (0.5, 1.5): rectangle 0.4 red + triangle 0.8 * (1 - 0 / 0.075) blue.
    np.testing.assert_allclose(out[1], [0.4 / 1.2, 0.0, 0.8 / 1.2, 1.0])
    np.testing.assert_allclose(out[2], [0.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(out[3], [0.0, 0.0, 0.0, 0.0])
    assert tf.ndim == 2 and tf.reference_step == 1.0
    assert np.all(np.isnan(tf([np.nan], [1.0])))


def test_tf2d_lut_matches_call():
    tf = _tf2()
    lut, lo, hi, glo, ghi = tf.to_lut(n_value=33, n_gradient=9)
    assert lut.shape == (33, 9, 4) and (lo, hi, glo, ghi) == (0.0, 1.0, 0.0, 4.0)
    v, g = np.meshgrid(np.linspace(0, 1, 33), np.linspace(0, 4, 9), indexing="ij")
    np.testing.assert_array_equal(lut, tf(v, g))
    assert np.all((lut >= 0) & (lut <= 1))


def test_tf2d_bad_input():
    w = RectangleWidget((0.0, 1.0), (0.0, 2.0), (1.0, 0.0, 0.0), 0.4)
    with pytest.raises(ValueError, match="widgets"):
        TransferFunction2D([], value_range=(0, 1), gradient_range=(0, 1))
    with pytest.raises(TypeError, match=r"widgets\[1\]"):
        TransferFunction2D([w, "box"], value_range=(0, 1), gradient_range=(0, 1))
    with pytest.raises(ValueError, match="value_range"):
        TransferFunction2D([w], value_range=(1, 0), gradient_range=(0, 1))
    with pytest.raises(ValueError, match="gradient_range"):
        TransferFunction2D([w], value_range=(0, 1), gradient_range=(-1, 1))
    with pytest.raises(ValueError, match="color"):
        RectangleWidget((0, 1), (0, 1), (1.5, 0, 0), 0.5)
    with pytest.raises(ValueError, match="opacity"):
        TriangleWidget(0.5, 0.1, (0, 1), (1, 0, 0), -0.5)
    with pytest.raises(ValueError, match="half_width"):
        TriangleWidget(0.5, 0.0, (0, 1), (1, 0, 0), 0.5)
    with pytest.raises(ValueError, match="value_range"):
        RectangleWidget((1, 1), (0, 1), (1, 0, 0), 0.5)
    with pytest.raises(ValueError, match="gradient_magnitudes"):
        _tf2()([0.5, 0.5], [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="gradient_magnitudes"):
        _tf2()([0.5], [-1.0])


# ----------------------------------------------------------------- histograms

@pytest.mark.parametrize("bins", [1, 7, 64])
def test_histogram_matches_numpy_and_naive(bins):
    v = np.random.default_rng(bins).normal(size=(6, 7, 8)).astype(np.float32)
    counts, edges = histogram(v, bins)
    ref, ref_edges = np.histogram(v.astype(np.float64), bins=bins)
    np.testing.assert_array_equal(counts, ref)
    np.testing.assert_allclose(edges, ref_edges)
    np.testing.assert_array_equal(counts, naive_histogram(v, bins, edges[0], edges[-1]))
    assert counts.sum() == v.size


def test_histogram_range_log_and_nan():
    v = np.array([0.0, 0.5, 1.0, 2.0, np.nan, 5.0])
    counts, edges = histogram(v, 4, value_range=(0.0, 2.0))
    np.testing.assert_array_equal(counts, [1, 1, 1, 1])
    logc, _ = histogram(v, 4, value_range=(0.0, 2.0), log=True)
    np.testing.assert_allclose(logc, np.log10(2.0))
    np.testing.assert_array_equal(histogram(np.ones(5), 3)[0], [0, 5, 0])


def test_joint_histogram_matches_numpy():
    field = vr.datasets.sphere(shape=(12, 13, 14), dtype=np.float64)
    spacing = field.spacing
    counts, ve, ge = joint_histogram(field.values, spacing=spacing, bins=(10, 6))
    g = np.stack(np.gradient(field.values, *spacing), -1)
    gm = np.linalg.norm(g, axis=-1).ravel()
    ref, rve, rge = np.histogram2d(field.values.ravel(), gm, bins=(10, 6))
    np.testing.assert_array_equal(counts, ref.astype(np.int64))
    np.testing.assert_allclose(ve, rve)
    np.testing.assert_allclose(ge, rge)
    logc, _, _ = joint_histogram(field.values, spacing=spacing, bins=(10, 6), log=True)
    np.testing.assert_allclose(logc, np.log10(1 + ref))


def test_joint_histogram_phantom_boundaries_have_large_gradient():
    f = vr.datasets.phantom(shape=(32, 32, 32), dtype=np.float64)
    counts, ve, ge = joint_histogram(f.values, spacing=f.spacing, bins=(40, 20),
                                     value_range=(-1000, 1000))
    # Homogeneous regions (g = 0) hold most samples; some samples have large gradients.
    assert counts[:, 0].sum() > 0.5 * counts.sum()
    assert counts[:, 10:].sum() > 0


def test_histogram_bad_input():
    with pytest.raises(ValueError, match="bins"):
        histogram(np.ones(4), 0)
    with pytest.raises(TypeError, match="bins"):
        histogram(np.ones(4), 2.5)
    with pytest.raises(ValueError, match="volume"):
        histogram(np.ones(4) * np.inf, 3)
    with pytest.raises(ValueError, match="value_range"):
        histogram(np.full(4, np.nan), 3)
    with pytest.raises(ValueError, match="value_range"):
        histogram(np.ones(4), 3, value_range=(1, 0))
    with pytest.raises(TypeError, match="log"):
        histogram(np.ones(4), 3, log="yes")
    with pytest.raises(ValueError, match="volume"):
        joint_histogram(np.ones((4, 4)))
    with pytest.raises(ValueError, match="bins"):
        joint_histogram(np.ones((3, 3, 3)), bins=(2, 2, 2))
    with pytest.raises(ValueError, match="volume"):
        joint_histogram(np.full((3, 3, 3), np.nan))


def test_histograms_do_not_modify_input():
    v = np.random.default_rng(9).random((5, 5, 5))
    c = v.copy()
    histogram(v, 8)
    joint_histogram(v, spacing=(1, 2, 3))
    np.testing.assert_array_equal(v, c)
