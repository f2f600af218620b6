"""Accuracy knobs: samples per cell converge to the reference; linear versus exact
parameter mapping inside stitch cells."""

import numpy as np
from test_render_cases import dual_box, ramp_tf

import amrstitch

import amr_cases


def setup():
    h = amr_cases.case("lshape_r3", field=amr_cases.smooth_field)
    mesh = amrstitch.Mesh(h)
    lo, hi = dual_box(h)
    c = (lo + hi) / 2
    cam = amrstitch.Camera.look_at(c + (lo - hi) * (1.1, 1.4, 1.9), c, (0, 0, 1), 30, 32, 32)
    v0, v1 = h.value_range
    rgba = np.array([[1.0, 0.1, 0.0, 2.0], [0.2, 1.0, 0.1, 6.0], [0.0, 0.2, 1.0, 12.0]]) / [
        1,
        1,
        1,
        40,
    ]
    return mesh, cam, amrstitch.TransferFunction(rgba, v0, v1, unit=0.1)


def rmse(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)))


def test_error_falls_with_samples_per_cell():
    mesh, cam, tf = setup()
    ref = amrstitch.render_image(mesh, cam, tf, quality="reference", check_watertight=True)
    assert ref.stats["unchained_pixels"] == 0
    errors = []
    for n in (1, 2, 4, 8, 16):
        img = amrstitch.render_image(mesh, cam, tf, samples_per_cell=n, mapping="exact").image
        errors.append(rmse(img, ref.image))
    assert all(b < a for a, b in zip(errors, errors[1:], strict=False)), errors
    assert errors[-1] < errors[0] / 20, errors
    # Midpoint sums: second order, so doubling the samples cuts the error about 4x.
    assert errors[2] / errors[3] > 2.5, errors


def test_linear_and_exact_mapping_differ_only_in_stitch_cells():
    mesh, cam, tf = setup()
    lin = amrstitch.render_image(mesh, cam, tf, samples_per_cell=32, mapping="linear").image
    ex = amrstitch.render_image(mesh, cam, tf, samples_per_cell=32, mapping="exact").image
    d = np.abs(lin - ex).max()
    assert 0 < d < 0.05
    # A one-level hierarchy has no stitch cells: both mappings give the same image.
    h = amrstitch.Hierarchy.from_arrays(
        (0, 0, 0), 1.0, [], [(0, (0, 0, 0), (7, 7, 7), np.random.default_rng(0).random((8, 8, 8)))]
    )
    m1 = amrstitch.Mesh(h)
    cam1 = amrstitch.Camera.look_at((-5, -7, -9), (4, 4, 4), (0, 0, 1), 40, 16, 16)
    a = amrstitch.render_image(m1, cam1, ramp_tf(), mapping="linear").image
    b = amrstitch.render_image(m1, cam1, ramp_tf(), mapping="exact").image
    np.testing.assert_array_equal(a, b)
