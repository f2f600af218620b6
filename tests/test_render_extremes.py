"""Stability at the extremes: opacity 0 and 1, huge and tiny cells, huge value ranges,
NaN data, camera inside the volume, grazing rays, analytic slabs."""

import numpy as np
import pytest
from test_render_cases import constant_tf, dual_box, ramp_tf, two_level

import amrstitch


def view(h, size=24, inside=False):
    lo, hi = dual_box(h)
    c = (lo + hi) / 2
    ext = float(np.max(hi - lo))
    eye = c + np.array([0.1, 0.05, 0.02] if inside else [-1.2, -1.5, -1.9]) * ext
    target = c + np.array([1, 0.3, 0.2]) * ext if inside else c
    return amrstitch.Camera.look_at(eye, target, (0, 0, 1), 60 if inside else 30, size, size)


def check_image(img):
    assert np.isfinite(img).all()
    assert img.min() >= 0 and img[..., 3].max() <= 1
    assert (img[..., :3] <= img[..., 3:] * (1 + 1e-6) + 1e-7).all()


def test_uniform_slab_matches_exp_tau_l():
    # One box, values 1, alpha a per unit: every axis-aligned ray through the dual box
    # (length 7) has transparency (1 - a)^7 = exp(-tau * 7).
    h = amrstitch.Hierarchy.from_arrays(
        (0, 0, 0), 1.0, [], [(0, (0, 0, 0), (7, 7, 7), np.ones((8, 8, 8)))]
    )
    mesh = amrstitch.Mesh(h)
    for a in (0.01, 0.5, 0.99):
        cam = amrstitch.Camera.orthographic((4, 4, 30), (4, 4, 0), (0, 1, 0), 6.0, 12, 12)
        img = amrstitch.render_image(mesh, cam, constant_tf(a)).image
        tau = -np.log(1 - a)
        np.testing.assert_allclose(img[..., 3], 1 - np.exp(-tau * 7), rtol=1e-6)


def test_opacity_zero_and_one():
    h = two_level()
    mesh = amrstitch.Mesh(h)
    cam = view(h)
    zero = amrstitch.render_image(mesh, cam, constant_tf(0.0)).image
    assert (zero == 0).all()
    full = amrstitch.render_image(mesh, cam, constant_tf(1.0)).image
    check_image(full)
    hit = full[..., 3] > 0
    assert hit.sum() > 50
    np.testing.assert_array_equal(full[..., 3][hit], 1.0)
    np.testing.assert_allclose(full[..., 0][hit], 1.0)
    # Level weights that push alpha to 1 only in some levels.
    w = amrstitch.render_image(mesh, cam, constant_tf(0.5), level_opacity=[1, 100]).image
    check_image(w)


@pytest.mark.parametrize("scale", [1e-8, 1e8])
def test_cell_size_invariance(scale):
    # Scaling the domain by s and the opacity unit (TransferFunction(unit=...)) with it
    # gives the same image.
    rgba = np.array([[1.0, 0.2, 0.0, 0.3], [0.0, 0.5, 1.0, 0.15]])
    ref_h = two_level()
    big_h = two_level(origin=(3 * scale, -2 * scale, scale), dx0=scale)
    imgs = []
    for h, unit in ((ref_h, 1.0), (big_h, scale)):
        lo, hi = dual_box(h)
        c = (lo + hi) / 2
        ext = float(np.max(hi - lo))
        eye = c + np.array([-1.2, -1.5, -1.9]) * ext
        cam = amrstitch.Camera.look_at(eye, c, (0, 0, 1), 30, 24, 24)
        tf = amrstitch.TransferFunction(rgba, 0.0, 1.0, unit=unit)
        out = amrstitch.render_image(amrstitch.Mesh(h), cam, tf, check_watertight=True)
        assert out.stats["unchained_pixels"] == 0
        imgs.append(out.image)
    assert imgs[0][..., 3].max() > 0.5
    np.testing.assert_allclose(imgs[1], imgs[0], atol=1e-5)


def test_huge_value_range_log_scale():
    rng = np.random.default_rng(5)
    exps = rng.uniform(-30, 30, (8, 8, 8))
    boxes = [
        (0, (0, 0, 0), (7, 7, 7), 10.0**exps),
        (1, (4, 4, 4), (9, 9, 9), 10.0 ** rng.uniform(-30, 30, (6, 6, 6))),
    ]
    h = amrstitch.Hierarchy.from_arrays((0, 0, 0), 1.0, [2], boxes)
    tf = ramp_tf(1e-30, 1e30, scale="log")
    out = amrstitch.render_image(amrstitch.Mesh(h), view(h), tf, check_watertight=True)
    check_image(out.image)
    assert out.image[..., 3].max() > 0.1 and out.stats["unchained_pixels"] == 0


def test_nan_data_is_transparent():
    rng = np.random.default_rng(6)
    d0 = rng.random((8, 8, 8))
    d0[2:4, 1:6, 3] = np.nan
    d1 = rng.random((6, 6, 6))
    d1[0, :, :] = np.nan
    h = amrstitch.Hierarchy.from_arrays(
        (0, 0, 0), 1.0, [2], [(0, (0, 0, 0), (7, 7, 7), d0), (1, (4, 4, 4), (9, 9, 9), d1)]
    )
    mesh = amrstitch.Mesh(h)
    out = amrstitch.render_image(mesh, view(h), ramp_tf())
    check_image(out.image)
    clean = amrstitch.render_image(amrstitch.Mesh(two_level()), view(h), ramp_tf()).image
    assert out.image[..., 3].sum() < clean[..., 3].sum() * 1.5
    # All-NaN: fully transparent.
    nan_h = amrstitch.Hierarchy.from_arrays(
        (0, 0, 0), 1.0, [], [(0, (0, 0, 0), (3, 3, 3), np.full((4, 4, 4), np.nan))]
    )
    assert (amrstitch.render_image(amrstitch.Mesh(nan_h), view(nan_h), ramp_tf()).image == 0).all()


def test_camera_inside_volume():
    h = two_level(value=1.0)
    mesh = amrstitch.Mesh(h)
    cam = view(h, inside=True)
    a = 0.3
    out = amrstitch.render_image(mesh, cam, constant_tf(a), check_watertight=True)
    check_image(out.image)
    assert out.stats["unchained_pixels"] == 0
    # Uniform field: alpha from the distance between the eye and the dual box's far side.
    lo, hi = dual_box(h)
    for px, py in [(12, 12), (0, 0), (23, 5)]:
        o, d, _, _ = cam.ray(px, py)
        o, d = np.asarray(o), np.asarray(d)
        with np.errstate(divide="ignore"):
            t = np.where(d > 0, (hi - o) / d, np.where(d < 0, (lo - o) / d, np.inf))
        expect = 1 - (1 - a) ** t.min()
        assert out.image[py, px, 3] == pytest.approx(expect, abs=2e-6)


def test_grazing_rays_along_faces():
    # Orthographic views whose pixel centres lie exactly on lattice planes of both levels.
    h = two_level(value=1.0)
    mesh = amrstitch.Mesh(h)
    lo, hi = dual_box(h)
    a = 0.3
    # 32 pixels over 8 units: centres at 0.125 + k/4 hit the fine planes (x.25, x.75)
    # and the coarse ones (x.5) are pixel edges; shift by 1/8 to put centres on them.
    for shift in (0.0, 0.125):
        c = (4 + shift, 4 + shift, 4)
        cam = amrstitch.Camera.orthographic(c + np.array([0, 0, 40]), c, (0, 1, 0), 8.0, 32, 32)
        out = amrstitch.render_image(mesh, cam, constant_tf(a), check_watertight=True)
        assert out.stats["unchained_pixels"] == 0
        centres = (np.arange(32) + 0.5) / 32 * 8 - 4
        x = c[0] + centres
        y = c[1] - centres
        inside = ((x >= lo[0]) & (x < hi[0]))[None, :] & ((y >= lo[1]) & (y < hi[1]))[:, None]
        expect = np.where(inside, 1 - (1 - a) ** (hi[2] - lo[2]), 0.0)
        np.testing.assert_allclose(out.image[..., 3], expect, atol=2e-6)


def test_near_and_far_planes_clip_inside_the_volume():
    # A from_matrices camera whose near and far planes cut through the volume: the
    # uniform field's alpha follows the clipped chord, and segments still chain.
    from test_render_cases import chord_lengths

    h = two_level(value=1.0)
    mesh = amrstitch.Mesh(h)
    lo, hi = dual_box(h)
    base = amrstitch.Camera.look_at((4, 4, 12), (4, 4, 4), (0, 1, 0), 40, 20, 20)
    n, f = 9.5, 14.0  # camera at z = 12: near plane at z = 2.5, far beyond the volume
    proj = base.projection.copy()
    proj[2, 2], proj[2, 3] = -(f + n) / (f - n), -2 * f * n / (f - n)
    cam = amrstitch.Camera.from_matrices(base.world_to_camera, proj, 20, 20)
    assert cam.near == pytest.approx(n) and cam.far == pytest.approx(f)
    a = 0.3
    out = amrstitch.render_image(mesh, cam, constant_tf(a), check_watertight=True)
    assert out.stats["unchained_pixels"] == 0
    expect = 1 - (1 - a) ** chord_lengths(cam, lo, hi)
    np.testing.assert_allclose(out.image[..., 3], expect, atol=2e-6)
    full = amrstitch.render_image(mesh, base, constant_tf(a)).image
    assert out.image[..., 3].sum() < full[..., 3].sum()


def test_transparent_cells_are_skipped_exactly():
    # Cells whose corner values all map to alpha 0 are skipped; making those table
    # entries 1e-300 instead (no skipping, no visible contribution) changes nothing.
    h = two_level()
    mesh = amrstitch.Mesh(h)
    cam = view(h)
    rgba = np.array([[1, 0, 0, 0.0], [0, 1, 0, 0.0], [0, 0, 1, 0.6], [1, 1, 1, 0.9]])
    tiny = rgba.copy()
    tiny[:2, 3] = 1e-300
    for scale, lo, hi in (("linear", 0.0, 1.0), ("log", 0.05, 1.0)):
        a = amrstitch.TransferFunction(rgba, lo, hi, scale=scale)
        b = amrstitch.TransferFunction(tiny, lo, hi, scale=scale)
        for mapping in ("linear", "exact"):
            ia = amrstitch.render_image(mesh, cam, a, mapping=mapping).image
            ib = amrstitch.render_image(mesh, cam, b, mapping=mapping).image
            assert ia[..., 3].max() > 0.1
            np.testing.assert_allclose(ia, ib, atol=1e-12)
