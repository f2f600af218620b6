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
