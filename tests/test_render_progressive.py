"""Progressive passes, level transfer functions, threads, cancel."""

import threading

import numpy as np
from test_render_cases import dual_box, ramp_tf, three_level

import amrstitch


def setup(size=32):
    h = three_level()
    mesh = amrstitch.Mesh(h)
    lo, hi = dual_box(h)
    c = (lo + hi) / 2
    cam = amrstitch.Camera.look_at(c + (-14, -19, -23), c, (0, 0, 1), 30, size, size)
    return h, mesh, cam


def test_top_down_and_bottom_up_agree():
    _, mesh, cam = setup()
    tf = ramp_tf()
    td = list(amrstitch.render(mesh, cam, tf, order="top-down"))
    bu = list(amrstitch.render(mesh, cam, tf, order="bottom-up"))
    assert [p.levels for p in td] == [(0,), (0, 1), (0, 1, 2)]
    assert [p.levels for p in bu] == [(2,), (1, 2), (0, 1, 2)]
    np.testing.assert_allclose(td[-1].image, bu[-1].image, atol=1e-5)
    for p in td + bu:
        img = p.image
        assert img.shape == (32, 32, 4) and img.dtype == np.float32
        assert np.isfinite(img).all() and img.min() >= 0 and img[..., 3].max() <= 1
        assert (img[..., :3] <= img[..., 3:] + 1e-6).all()  # premultiplied
        for key in ("unchained_pixels", "segments", "cells_projected", "seconds"):
            assert key in p.stats
        assert p.stats["peak_segment_bytes"] > 0
    # Each top-down pass is a complete picture of its levels: the passes differ, and
    # bottom-up's first pass (finest level alone) covers less than the whole.
    assert np.abs(td[0].image - td[-1].image).max() > 1e-3
    assert bu[0].image[..., 3].sum() < bu[-1].image[..., 3].sum()


def test_level_weights():
    _, mesh, cam = setup()
    tf = ramp_tf()
    base = amrstitch.render_image(mesh, cam, tf).image
    ones = amrstitch.render_image(
        mesh, cam, tf, level_opacity=[1, 1, 1], level_saturation=[1, 1, 1]
    )
    assert np.array_equal(ones.image, base)  # weights of 1: the base function, bit for bit
    # Opacity 0 on levels 0 and 1 leaves exactly the finest level's cells of the complete
    # mesh, which is what bottom-up's first pass renders.
    only2 = amrstitch.render_image(mesh, cam, tf, level_opacity=[0, 0, 1]).image
    bu0 = next(iter(amrstitch.render(mesh, cam, tf, order="bottom-up"))).image
    np.testing.assert_allclose(only2, bu0, atol=1e-6)
    none = amrstitch.render_image(mesh, cam, tf, level_opacity=[0, 0, 0]).image
    assert (none == 0).all()
    grey = amrstitch.render_image(mesh, cam, tf, level_saturation=[0, 0, 0]).image
    np.testing.assert_allclose(grey[..., 0], grey[..., 1], atol=1e-6)
    np.testing.assert_allclose(grey[..., 1], grey[..., 2], atol=1e-6)
    half = amrstitch.render_image(mesh, cam, tf, level_opacity=[0.5, 1, 1]).image
    assert half[..., 3].sum() < base[..., 3].sum()


def test_threads_give_identical_images():
    _, mesh, cam = setup()
    tf = ramp_tf()
    one = amrstitch.render_image(mesh, cam, tf, threads=1)
    many = amrstitch.render_image(mesh, cam, tf, threads=4, tile_size=8)
    assert np.array_equal(one.image, many.image)
    assert one.stats["segments"] == many.stats["segments"]


def test_background_is_composited_behind():
    _, mesh, cam = setup(16)
    tf = ramp_tf()
    plain = amrstitch.render_image(mesh, cam, tf).image
    bg = amrstitch.render_image(mesh, cam, tf, background=(0.2, 0.3, 0.4, 1.0)).image
    T = 1 - plain[..., 3]
    np.testing.assert_allclose(bg[..., 0], plain[..., 0] + 0.2 * T, atol=1e-6)
    np.testing.assert_allclose(bg[..., 3], 1.0, atol=1e-6)


def test_cancel_and_progress():
    _, mesh, cam = setup(16)
    tf = ramp_tf()
    control = amrstitch.RenderControl()
    passes = list(amrstitch.render(mesh, cam, tf, control=control))
    assert len(passes) == 3 and control.progress == 1.0 and not control.cancelled
    control = amrstitch.RenderControl()
    control.cancel()
    assert list(amrstitch.render(mesh, cam, tf, control=control)) == []
    assert control.cancelled
    # Cancel from another thread while a (large, slow) pass runs: the iterator ends.
    big = amrstitch.Camera.look_at((-14, -19, -23), (6, 6, 6), (0, 0, 1), 30, 600, 600)
    control = amrstitch.RenderControl()
    seen = []

    def watch():
        while control.progress == 0.0:
            pass
        seen.append(control.progress)
        control.cancel()

    t = threading.Thread(target=watch)
    t.start()
    out = list(amrstitch.render(mesh, big, tf, control=control, samples_per_cell=8, threads=1))
    t.join()
    assert control.cancelled and len(out) < 3 and 0 < seen[0] < 1
