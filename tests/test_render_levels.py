"""Levels left out of a render: max_level, and the per-view choice min_cell_pixels.

The image with levels left out must be the image of the mesh of the levels kept: checked
against the reference integrator (oracle.py, on Mesh(h, max_level=L)'s interpolant) in
both pass orders, against a render of that mesh bit for bit, and by the chain check. The
per-view choice is checked against cell sizes computed here from the camera's matrices.
"""

from __future__ import annotations

import math

import numpy as np
import oracle
import pytest
from oracle_cases import FLOAT32, View, camera, hierarchy, oracle_step, transfer

import amrstitch
from amrstitch.render import render_settings

from amr_cases import case, dual_domain, smooth_field


def _render(v: View, **kw) -> list[amrstitch.RenderPass]:
    return list(
        amrstitch.render(
            amrstitch.Mesh(hierarchy(v.data)),
            camera(v),
            transfer(v),
            order=v.order,
            samples_per_cell=v.samples,
            mapping=v.mapping,
            **kw,
        )
    )


def _frame(h: amrstitch.Hierarchy) -> tuple[np.ndarray, float]:
    """Centre and largest extent of the hierarchy's dual domain."""
    lo, hi = dual_domain(h)
    return (lo + hi) / 2, float(np.max(hi - lo))


def _ramp(h: amrstitch.Hierarchy) -> amrstitch.TransferFunction:
    return amrstitch.TransferFunction(
        np.array([[1, 0.2, 0, 0.1], [0, 0.4, 1, 0.7]]), *h.value_range
    )


def _mixed_view(distance: float = 1.0):
    """mixed_2_4, its mesh, an oblique look_at camera `distance` extents off its centre
    and a ramp transfer function."""
    h = case("mixed_2_4", field=smooth_field)
    c, ext = _frame(h)
    eye = c + np.array([1.1, -1.4, 0.9]) * ext * distance
    cam = amrstitch.Camera.look_at(eye, c, (0, 0, 1), 30, 48, 40)
    return h, amrstitch.Mesh(h), cam, _ramp(h)


def _small_scene():
    """lshape_r2 with an 8x8 camera and a flat transfer function: for argument checks."""
    h = case("lshape_r2", field=smooth_field)
    cam = amrstitch.Camera.look_at((3, -4, 3), (0.5, 0.5, 0.5), (0, 0, 1), 30, 8, 8)
    tf = amrstitch.TransferFunction(np.array([[1, 1, 1, 0.5]] * 2), *h.value_range)
    return amrstitch.Mesh(h), cam, tf


@pytest.mark.parametrize("order, index", [("top-down", 1), ("bottom-up", 0), ("bottom-up", 1)])
def test_left_out_levels_match_oracle(order, index):
    # mixed_2_4 has three levels; with max_level=1 the passes show levels 0..1 only:
    # top-down pass 1 is Mesh(max_level=1), bottom-up pass j its cells of level >= 1 - j.
    v = View("mixed_2_4", order=order)
    passes = _render(v, max_level=1)
    assert len(passes) == 2
    h = hierarchy(v.data)
    min_level = 0 if order == "top-down" else 1 - index
    ref = oracle.render(
        oracle.mesh_scene(h, max_level=1, min_level=min_level),
        camera(v),
        transfer(v),
        oracle_step(v),
    )
    tol = 4 * float(ref.error.max()) + FLOAT32
    diff = float(np.abs(passes[index].image - ref.image).max())
    assert diff <= tol, (order, index, diff, tol)
    levels = {"top-down": ((0,), (0, 1)), "bottom-up": ((1,), (0, 1))}[order]
    assert passes[index].levels == levels[index]


@pytest.mark.parametrize("order", ["top-down", "bottom-up"])
@pytest.mark.parametrize("name", ["mixed_2_4", "deep"])
def test_left_out_levels_render_as_the_mesh_of_the_levels_kept(order, name):
    h = case(name, field=smooth_field)
    c, ext = _frame(h)
    cam = amrstitch.Camera.look_at(c + np.array([1.2, -1.5, 1.0]) * ext, c, (0, 0, 1), 35, 40, 32)
    tf = _ramp(h)
    full = amrstitch.Mesh(h)
    for top in range(h.num_levels - 1):
        cut = list(amrstitch.render(full, cam, tf, order=order, max_level=top, threads=2))
        own = list(amrstitch.render(amrstitch.Mesh(h, max_level=top), cam, tf, order=order))
        assert len(cut) == len(own) == top + 1
        for a, b in zip(cut, own, strict=True):
            assert a.levels == b.levels
            assert np.array_equal(a.image, b.image), (name, order, top, a.levels)
        # Every pass's segments chain into one per pixel in the mesh of the levels kept.
        checked = amrstitch.render(full, cam, tf, order=order, max_level=top, check_watertight=True)
        for p in checked:
            assert p.stats["unchained_pixels"] == 0, (name, order, top, p.levels)
        # Reuse between the passes changes nothing.
        fresh = list(amrstitch.render(full, cam, tf, order=order, max_level=top, reuse_memory_mb=0))
        for a, b in zip(cut, fresh, strict=True):
            assert np.array_equal(a.image, b.image)


def _box_corners(h: amrstitch.Hierarchy, level: int) -> np.ndarray:
    """(boxes, 8, 3) world corners of the level's boxes (cell faces, not centres)."""
    o, dx = np.asarray(h.origin, float), np.asarray(h.dx(level), float)
    b = np.asarray(h.boxes(level), float)
    lo, hi = o + b[:, 0] * dx, o + (b[:, 1] + 1) * dx
    bits = np.array([[(c >> k) & 1 for k in range(3)] for c in range(8)], bool)
    return np.where(bits[None], hi[:, None], lo[:, None])


def _to_pixels(cam: amrstitch.Camera, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pixel coordinates (x right, y down) and depth, from the camera's two matrices."""
    w2c, proj = np.asarray(cam.world_to_camera), np.asarray(cam.projection)
    q = np.concatenate([p, np.ones(p.shape[:-1] + (1,))], -1) @ w2c.T
    clip = q @ proj.T
    ndc = clip[..., :2] / clip[..., 3:4]
    x = (ndc[..., 0] + 1) / 2 * cam.width
    y = (1 - ndc[..., 1]) / 2 * cam.height
    return np.stack([x, y], -1), -q[..., 2]


def _expected_cell_pixels(h: amrstitch.Hierarchy, cam: amrstitch.Camera) -> list[float]:
    """The documented measure, for views that see every box whole and in front: per
    level, over its boxes, the longest projected cell edge at the box's nearest corner."""
    out = []
    for level in range(h.num_levels):
        dx = np.asarray(h.dx(level), float)
        corners = _box_corners(h, level)
        _, depth = _to_pixels(cam, corners)
        near = corners[np.arange(len(corners)), np.argmin(depth, 1)]
        at, _ = _to_pixels(cam, near)
        edges = [_to_pixels(cam, near + np.eye(3)[k] * dx[k])[0] for k in range(3)]
        longest = np.max([np.hypot(*(e - at).T) for e in edges], 0)
        out.append(float(longest.max()))
    return out


@pytest.mark.parametrize("perspective", [False, True])
def test_cell_pixels_follow_the_camera(perspective):
    h = case("mixed_2_4", field=smooth_field)
    c, ext = _frame(h)
    eye = c + np.array([0.9, -1.3, 1.1]) * ext
    if perspective:
        cam = amrstitch.Camera.look_at(eye, c, (0, 0, 1), 40, 64, 48)
    else:
        cam = amrstitch.Camera.orthographic(eye, c, (0, 0, 1), 2 * ext, 64, 48)
    mesh = amrstitch.Mesh(h)
    got = amrstitch.view_levels(mesh, cam)
    assert got.finest_level == h.num_levels - 1
    np.testing.assert_allclose(got.cell_pixels, _expected_cell_pixels(h, cam), rtol=1e-9)
    # Level l + 1 is refined by 2 then 4: its cells appear that much smaller.
    assert got.cell_pixels[0] > got.cell_pixels[1] > got.cell_pixels[2] > 0
    if not perspective:
        # Orthographic: every cell the same size; an edge face-on spans dx * H / height.
        dx = h.dx(0)[0]
        assert got.cell_pixels[0] <= dx * 48 / (2 * ext) * math.sqrt(2) + 1e-9
        assert got.cell_pixels[0] >= dx * 48 / (2 * ext) * 0.5


def test_cell_pixels_off_screen_and_at_the_eye():
    h = case("mixed_2_4", field=smooth_field)
    mesh = amrstitch.Mesh(h)
    c, ext = _frame(h)
    ex = np.array([1.0, 0, 0]) * ext
    away = amrstitch.Camera.look_at(c + 2 * ex, c + 3 * ex, (0, 0, 1), 30, 16, 16)
    assert amrstitch.view_levels(mesh, away).cell_pixels == (0.0, 0.0, 0.0)
    # The eye inside the finest box: its cells (and every coarser level's) have no bound.
    fine = _box_corners(h, 2)[0]
    inside = fine.mean(0)
    at_eye = amrstitch.Camera.look_at(
        inside, inside + np.array([1.0, 0.3, 0.2]), (0, 0, 1), 60, 16, 16
    )
    assert amrstitch.view_levels(mesh, at_eye).cell_pixels == (math.inf,) * 3


def test_min_cell_pixels_keeps_the_levels_whose_cells_are_large_enough():
    _, mesh, cam, tf = _mixed_view()
    px = amrstitch.view_levels(mesh, cam).cell_pixels
    cases = [
        (0.0, 2),
        (px[2], 2),  # equal to level 2's size: kept
        (np.nextafter(px[2], math.inf), 1),
        (px[1], 1),
        ((px[1] + px[0]) / 2, 0),
        (1e9, 0),  # level 0 always stays
    ]
    for threshold, top in cases:
        assert amrstitch.view_levels(mesh, cam, threshold).finest_level == top
        passes = list(amrstitch.render(mesh, cam, tf, min_cell_pixels=threshold))
        assert [p.levels[-1] for p in passes] == list(range(top + 1))
        same = amrstitch.render_image(mesh, cam, tf, max_level=top)
        assert np.array_equal(passes[-1].image, same.image), threshold
    # max_level and min_cell_pixels together: the fewer levels of the two.
    both = list(amrstitch.render(mesh, cam, tf, max_level=0, min_cell_pixels=px[2]))
    assert [p.levels for p in both] == [(0,)]
    # A zoomed-in view keeps the finest level at a threshold the whole view drops it at.
    _, _, zoom, _ = _mixed_view(distance=0.25)
    assert amrstitch.view_levels(mesh, zoom, px[1]).finest_level == 2


@pytest.mark.parametrize(
    "kw",
    [
        dict(max_level=-1),
        dict(max_level=1.5),
        dict(max_level=True),
        dict(min_cell_pixels=-1.0),
        dict(min_cell_pixels=math.nan),
        dict(min_cell_pixels=math.inf),
    ],
)
def test_bad_level_settings_are_refused(kw):
    mesh, cam, tf = _small_scene()
    with pytest.raises(ValueError, match="max_level|min_cell_pixels"):
        amrstitch.render_image(mesh, cam, tf, **kw)
    if "min_cell_pixels" in kw:
        with pytest.raises(ValueError, match="min_cell_pixels"):
            amrstitch.view_levels(mesh, cam, kw["min_cell_pixels"])


def test_native_settings_refuse_what_python_would():
    mesh, cam, tf = _small_scene()
    for field_name, value in [("max_level", -2), ("min_cell_pixels", -0.5)]:
        s = render_settings(cam)
        setattr(s, field_name, value)
        with pytest.raises(ValueError, match=field_name):
            amrstitch._core.Renderer(mesh, cam, tf, s)


def test_renderer_reports_the_sizes_it_chose_by():
    _, mesh, cam, tf = _mixed_view()
    px = amrstitch.view_levels(mesh, cam).cell_pixels
    r = amrstitch._core.Renderer(mesh, cam, tf, render_settings(cam, min_cell_pixels=px[1]))
    assert tuple(r.level_cell_pixels) == px
    assert (r.finest_level, r.num_passes) == (1, 2)
    # Off (the default), the boxes are not visited and nothing is reported.
    off = amrstitch._core.Renderer(mesh, cam, tf, render_settings(cam))
    assert off.level_cell_pixels == [] and off.finest_level == 2
