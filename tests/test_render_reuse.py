"""Progressive reuse (issue 16): pass k+1 keeps the segments of pass k that level k+1
leaves alone and computes only the rest. The images must be those of passes rendered
from scratch (reuse_memory_mb=0), bit for bit; the oracle tests (test_render_oracle.py)
compare the same progressive passes with the independent oracle."""

import numpy as np
import pytest
from test_render_cases import dual_box, ramp_tf, three_level

import amrstitch
from amrstitch._core import Renderer
from amrstitch.render import render_settings

import amr_cases

ORDERS = ["top-down", "bottom-up"]


def camera(h, size=40):
    lo, hi = dual_box(h)
    c = (lo + hi) / 2
    ext = float(np.max(hi - lo))
    return amrstitch.Camera.look_at(
        c + np.array([-1.1, -1.7, -2.3]) * ext, c, (0, 0, 1), 35, size, size
    )


def passes(mesh, cam, tf, **kw):
    return list(amrstitch.render(mesh, cam, tf, threads=2, **kw))


def assert_same_passes(a, b):
    assert len(a) == len(b)
    for p, q in zip(a, b, strict=True):
        assert p.levels == q.levels
        assert np.array_equal(p.image, q.image), p.levels
        # The same segments composited: kept plus new ones equal those made from scratch.
        assert p.stats["segments"] == q.stats["segments"], p.levels


@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize("name", amr_cases.CASES)
def test_reuse_gives_the_passes_from_scratch(name, order):
    h = amr_cases.case(name, amr_cases.smooth_field)
    mesh = amrstitch.Mesh(h)
    cam = camera(h)
    lo, hi = dual_box(h)
    f = np.linspace(0.05, 0.95, 7)
    grid = np.stack(np.meshgrid(f, f, f), -1).reshape(-1, 3)
    vals = mesh.sample(lo + grid * (hi - lo))
    tf = amrstitch.TransferFunction(
        [[0.1, 0.3, 1.0, 0.0], [1.0, 0.8, 0.2, 0.6]], float(np.nanmin(vals)), float(np.nanmax(vals))
    )
    kept = passes(mesh, cam, tf, order=order)
    fresh = passes(mesh, cam, tf, order=order, reuse_memory_mb=0)
    assert_same_passes(kept, fresh)
    assert all(p.stats["reused_segments"] == 0 for p in fresh)
    # Every later pass built on the one before, and the last keeps nothing for later.
    assert all(p.stats["reused_tiles"] > 0 for p in kept[1:])
    assert any(p.stats["reused_segments"] > 0 for p in kept[1:])
    assert all(p.stats["reuse_bytes"] > 0 for p in kept[:-1]) and kept[-1].stats["reuse_bytes"] == 0
    # The last pass is the complete image alone.
    assert np.array_equal(kept[-1].image, amrstitch.render_image(mesh, cam, tf, threads=2).image)


@pytest.mark.parametrize("order", ORDERS)
def test_reuse_with_the_chain_check_and_small_tiles(order):
    h = three_level()
    mesh = amrstitch.Mesh(h)
    cam = camera(h, 33)
    tf = ramp_tf()
    kw = dict(order=order, check_watertight=True, tile_size=8)
    kept = passes(mesh, cam, tf, **kw)
    fresh = passes(mesh, cam, tf, reuse_memory_mb=0, **kw)
    assert_same_passes(kept, fresh)
    assert all(p.stats["unchained_pixels"] == 0 for p in kept)
    assert kept[-1].stats["reused_segments"] > 0


def test_reuse_with_ray_limits_and_level_weights():
    h = amr_cases.case("mixed_2_4", amr_cases.smooth_field)
    mesh = amrstitch.Mesh(h)
    cam = camera(h, 36)
    lo, hi = dual_box(h)
    clip = (lo + 0.2 * (hi - lo), lo + 0.85 * (hi - lo))
    kw = dict(clip=clip, level_opacity=[1.0, 0.5, 2.0], level_saturation=[0.0, 1.0, 1.0])
    tf = ramp_tf(-1.0, 3.0)
    assert_same_passes(passes(mesh, cam, tf, **kw), passes(mesh, cam, tf, reuse_memory_mb=0, **kw))


def test_a_budget_too_small_renders_tiles_from_scratch():
    h = three_level()
    mesh = amrstitch.Mesh(h)
    cam = camera(h, 48)
    tf = ramp_tf()
    full = passes(mesh, cam, tf, tile_size=8)
    ntiles = 6 * 6
    assert full[1].stats["reused_tiles"] == ntiles
    # A budget of a few tiles' segments: the rest are emitted from scratch.
    small = passes(
        mesh, cam, tf, tile_size=8, reuse_memory_mb=full[0].stats["reuse_bytes"] / 4 / 2**20
    )
    assert 0 < small[1].stats["reused_tiles"] < ntiles
    assert small[0].stats["reuse_bytes"] <= full[0].stats["reuse_bytes"] / 4
    assert_same_passes(small, full)


def test_out_of_order_and_cancelled_passes_start_from_scratch():
    h = three_level()
    mesh = amrstitch.Mesh(h)
    cam = camera(h)
    tf = ramp_tf()
    settings = render_settings(cam, threads=2)
    fresh = passes(mesh, cam, tf, reuse_memory_mb=0)
    r = Renderer(mesh, cam, tf, settings)
    # Pass 2 straight after pass 0 has nothing to build on.
    r.render_pass(0)
    image, _, stats = r.render_pass(2)
    assert stats["reused_tiles"] == 0 and np.array_equal(image, fresh[2].image)
    # The same pass twice: the second is not built on the first.
    r.render_pass(0)
    r.render_pass(1)
    image, _, stats = r.render_pass(1)
    assert stats["reused_tiles"] == 0 and np.array_equal(image, fresh[1].image)
    # A cancelled pass leaves nothing behind: the next starts from scratch.
    r.render_pass(0)
    control = amrstitch.RenderControl()
    control.cancel()
    assert r.render_pass(1, control) is None
    image, _, stats = r.render_pass(2)
    assert stats["reused_tiles"] == 0 and np.array_equal(image, fresh[2].image)
    # In order again: built on the pass before.
    r.render_pass(0)
    image, _, stats = r.render_pass(1)
    assert stats["reused_tiles"] > 0 and np.array_equal(image, fresh[1].image)


def test_reuse_memory_must_be_a_size():
    h = three_level()
    cam = camera(h)
    for bad in (-1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="reuse_memory_mb"):
            render_settings(cam, reuse_memory_mb=bad)


def test_top_down_pass_marches_only_what_the_new_level_changes():
    """Level 0 of three_level is one region with holes: pass 0 cuts its runs at them, so
    pass 1 keeps every piece outside the holes and marches only level 1's cells and the
    stitch cells towards it."""
    h = three_level()
    mesh = amrstitch.Mesh(h)
    cam = camera(h, 48)
    tf = ramp_tf()
    kept = passes(mesh, cam, tf)
    fresh = passes(mesh, cam, tf, reuse_memory_mb=0)
    assert_same_passes(kept, fresh)
    level0 = fresh[0].stats["cell_crossings"]  # pass 0: the level-0 region alone
    saved = fresh[1].stats["cell_crossings"] - kept[1].stats["cell_crossings"]
    # The holes take a small part of level 0: most of its crossings are kept.
    assert saved > 0.5 * level0, (saved, level0)
