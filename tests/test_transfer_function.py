"""Transfer function: interpolation, clamping, log scale, level weights."""

import colorsys

import numpy as np
import pytest

import amrstitch

RGBA = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.5], [0.0, 0.0, 1.0, 1.0]])


def test_linear_interpolation_and_clamping():
    tf = amrstitch.TransferFunction(RGBA, 2.0, 4.0)
    out = tf(np.array([2.0, 3.0, 4.0, 2.5, 3.75, -1e30, 1e30]))  # 3.75: 1/4 + 3/4
    np.testing.assert_allclose(out[0], RGBA[0])
    np.testing.assert_allclose(out[1], RGBA[1])
    np.testing.assert_allclose(out[2], RGBA[2])
    np.testing.assert_allclose(out[3], 0.5 * RGBA[0] + 0.5 * RGBA[1])
    np.testing.assert_allclose(out[4], 0.25 * RGBA[1] + 0.75 * RGBA[2])
    np.testing.assert_allclose(out[5], RGBA[0])
    np.testing.assert_allclose(out[6], RGBA[2])
    assert out.shape == (7, 4)


def test_log_scale_over_sixty_decades():
    tf = amrstitch.TransferFunction(RGBA, 1e-30, 1e30, scale="log")
    out = tf(np.array([1e-30, 1.0, 1e30, 1e15, 0.0, -5.0, 1e-300, 1e300]))
    np.testing.assert_allclose(out[0], RGBA[0])
    np.testing.assert_allclose(out[1], RGBA[1], atol=1e-12)
    np.testing.assert_allclose(out[2], RGBA[2])
    np.testing.assert_allclose(out[3], 0.5 * RGBA[1] + 0.5 * RGBA[2], atol=1e-12)
    np.testing.assert_allclose(out[4:7], [RGBA[0]] * 3)  # <= 0 and tiny clamp low
    np.testing.assert_allclose(out[7], RGBA[2])
    assert tf.scale == "log"


def test_nan_is_transparent():
    tf = amrstitch.TransferFunction(RGBA, 0.0, 1.0)
    assert (tf(np.array([np.nan])) == 0).all()


def test_weights_of_one_are_exact_and_opacity_clamps():
    tf = amrstitch.TransferFunction(RGBA, 0.0, 1.0)
    v = np.linspace(-0.1, 1.1, 101)
    base = tf(v)
    assert np.array_equal(tf(v, opacity=1.0, saturation=1.0), base)
    doubled = tf(v, opacity=2.0)
    np.testing.assert_array_equal(doubled[..., 3], np.minimum(1.0, 2.0 * base[..., 3]))
    np.testing.assert_array_equal(doubled[..., :3], base[..., :3])
    assert (tf(v, opacity=0.0)[..., 3] == 0).all()


def test_saturation_scales_hsv_saturation():
    rgba = np.array([[0.8, 0.4, 0.2, 0.5], [0.1, 0.6, 0.3, 0.5]])
    tf = amrstitch.TransferFunction(rgba, 0.0, 1.0)
    for s in (0.0, 0.3, 1.7, 10.0):
        out = tf(np.array([0.0, 1.0, 0.4]), saturation=s)
        for i, v in enumerate([0.0, 1.0, 0.4]):
            c = tf(np.array([v]))[0, :3]
            h, sat, val = colorsys.rgb_to_hsv(*c)
            expect = colorsys.hsv_to_rgb(h, min(1.0, sat * s), val)
            np.testing.assert_allclose(out[i, :3], expect, atol=1e-12)
    grey = tf(np.array([0.5]), saturation=0.0)[0]
    assert grey[0] == grey[1] == grey[2]


def test_bad_tables_raise():
    with pytest.raises(ValueError):
        amrstitch.TransferFunction(np.zeros((0, 4)), 0, 1)
    with pytest.raises(ValueError):
        amrstitch.TransferFunction(np.ones((2, 3)), 0, 1)
    with pytest.raises(ValueError):
        amrstitch.TransferFunction(np.array([[1, 1, 1, 1.5]]), 0, 1)
    with pytest.raises(ValueError):
        amrstitch.TransferFunction(RGBA, 1, 1)
    with pytest.raises(ValueError):
        amrstitch.TransferFunction(RGBA, 0, 1, scale="log")
    with pytest.raises(ValueError):
        amrstitch.TransferFunction(RGBA, 0, 1, scale="sqrt")


@pytest.mark.parametrize("vmin, vmax", [(0.0, 1e-310), (-1.7e308, 1.7e308), (1e-320, 3e-320)])
def test_spans_that_under_or_overflow_still_map_onto_the_table(vmin, vmax):
    # These used to map every value to entry 0 (the table's scale was 0 or inf).
    tf = amrstitch.TransferFunction(RGBA, vmin, vmax)
    mid = vmin / 2 + vmax / 2
    out = tf(np.array([vmin, mid, vmax, vmin / 4 + 3 * (vmax / 4)]))
    np.testing.assert_allclose(out[0], RGBA[0], atol=1e-12)
    np.testing.assert_allclose(out[1], RGBA[1], atol=1e-6)
    np.testing.assert_allclose(out[2], RGBA[2], atol=1e-12)
    np.testing.assert_allclose(out[3], 0.5 * RGBA[1] + 0.5 * RGBA[2], atol=1e-6)


def test_colours_beyond_float32_are_refused():
    big = np.array([[1e39, 0.0, 0.0, 0.5], [1.0, 1.0, 1.0, 0.5]])
    with pytest.raises(ValueError, match=r"colour of entry 0 is above 1e38"):
        amrstitch.TransferFunction(big, 0.0, 1.0)
    ok = amrstitch.TransferFunction(np.array([[1e38, 0.0, 0.0, 1.0]] * 2), 0.0, 1.0)
    assert ok(np.array([0.5]))[0, 0] == 1e38


@pytest.mark.parametrize("s", [2.0, 3.0, 7.5, 1e6])
def test_full_saturation_never_goes_negative(s):
    rng = np.random.default_rng(4)
    rgba = np.column_stack([rng.random((64, 3)), np.full(64, 0.5)])
    tf = amrstitch.TransferFunction(rgba, 0.0, 1.0)
    values = np.linspace(0, 1, 4001)
    out = tf(values, saturation=s)
    assert out[:, :3].min() >= 0.0
    # Where the saturation reaches 1 the smallest channel is 0 (up to rounding).
    plain = tf(values)[:, :3]
    sat = 1 - plain.min(axis=1) / plain.max(axis=1)
    full = sat * s >= 1
    assert full.sum() > 100
    assert (out[full, :3].min(axis=1) < 1e-12).all()
