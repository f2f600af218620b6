"""The mesh frame (issue 12): geometry is computed relative to the world origin of
index 0, in units of the finest cell, so neither the cell size nor where the domain
sits enters the rounding. Scaling a scene (cells, camera and opacity unit together) by
1e-300 or 1e300 gives the unit scene's image; a domain far from the origin keeps its
mesh exactly; only the camera's own world position limits precision, and past 1e-3 of
a finest cell the render says so."""

import numpy as np
import pytest
from test_render_cases import ramp_tf, two_level

import amrstitch

EYE = np.array([-4.0, -6.5, -9.0])
TARGET = np.array([4.0, 4.0, 4.0])


def scene(scale=1.0, origin=(0.0, 0.0, 0.0), ratio=2):
    """two_level scaled by `scale` and moved to `origin`; camera and unit follow."""
    origin = np.asarray(origin, float)
    h = two_level(ratio=ratio, origin=tuple(origin), dx0=scale)
    cam = amrstitch.Camera.look_at(
        origin + EYE * scale, origin + TARGET * scale, (0, 0, 1), 40, 32, 32
    )
    base = ramp_tf()
    tf = amrstitch.TransferFunction(base.rgba, base.vmin, base.vmax, unit=scale)
    return h, cam, tf


def render(h, cam, tf, **kw):
    return amrstitch.render_image(amrstitch.Mesh(h), cam, tf, check_watertight=True, **kw)


@pytest.mark.parametrize("ratio", [2, 3])
@pytest.mark.parametrize("scale", [1e-300, 1e-150, 1e-103, 1e103, 1e150, 1e300])
def test_cell_size_does_not_change_the_image(scale, ratio):
    ref = render(*scene(1.0, ratio=ratio))
    out = render(*scene(scale, ratio=ratio))
    assert ref.stats["unchained_pixels"] == 0 and out.stats["unchained_pixels"] == 0
    assert ref.image[..., 3].max() > 0.2
    diff = np.abs(out.image - ref.image).max()
    assert diff < 1e-6, f"scale {scale}: max difference {diff}"


@pytest.mark.parametrize("scale", [1e-300, 1e300])
def test_mesh_measures_in_world_units(scale):
    h1, h = two_level(dx0=1.0), two_level(dx0=scale)
    m1, m = amrstitch.Mesh(h1), amrstitch.Mesh(h)
    assert m.jacobian_range() == m1.jacobian_range()
    pts = np.random.default_rng(2).uniform(0.6, 7.4, (400, 3))
    np.testing.assert_allclose(m.sample(pts * scale), m1.sample(pts), rtol=0, atol=1e-12)
    pos, _ = m._explicit_cell_arrays()
    pos1, _ = m1._explicit_cell_arrays()
    np.testing.assert_allclose(pos / scale, pos1, rtol=1e-15, atol=0)


@pytest.mark.parametrize("scale", [1e-90, 1e90])
def test_volume_in_world_units(scale):
    v1 = amrstitch.Mesh(two_level(dx0=1.0)).volume()
    v = amrstitch.Mesh(two_level(dx0=scale)).volume()
    np.testing.assert_allclose(v, v1 * scale**3, rtol=1e-12)


@pytest.mark.parametrize("origin", [(1e6, -3e6, 2e5), (2e11, 2e11, 2e11), (1e12, 0, 0)])
def test_far_origin_loses_nothing_in_the_mesh(origin):
    # At dx 1e-3 an origin of 2e11 used to invert stitch cells (Jacobian -0.49) and 1e12
    # failed to build. In the frame the mesh is the same as at the origin, bit for bit.
    h0, h = two_level(ratio=3, dx0=1e-3), two_level(ratio=3, origin=origin, dx0=1e-3)
    m0, m = amrstitch.Mesh(h0), amrstitch.Mesh(h)
    assert m.jacobian_range() == m0.jacobian_range()
    assert m.jacobian_range()[0] > 0
    assert m.cell_counts() == m0.cell_counts()
    assert m.volume() == m0.volume()
    assert h.origin == tuple(float(v) for v in origin)


def test_far_origin_image_matches_when_the_camera_is_precise_enough():
    # Origin 1e6 at dx 1e-6: the camera's world coordinates carry 1e-10 absolute error,
    # 1e-4 of a cell, so the image must agree with the one at the origin.
    ref = render(*scene(1e-6))
    out = render(*scene(1e-6, origin=(1e6, -1e6, 5e5)))
    assert out.stats["unchained_pixels"] == 0
    assert np.abs(out.image - ref.image).max() < 1e-3


@pytest.mark.parametrize("origin", [(2e11, 0, 0), (1e12, 1e12, 1e12)])
def test_camera_too_imprecise_for_the_cells_is_an_error(origin):
    h, cam, tf = scene(1e-3, origin=origin)
    with pytest.raises(
        ValueError,
        match=r"camera: its world coordinates .* too large for the "
        r"data's finest cells .* limit is 1e-3",
    ):
        render(h, cam, tf)


@pytest.mark.parametrize("scale", [1e-300, 1e300])
def test_ray_ranges_are_world_distances_at_any_scale(scale):
    # depth (t along each camera ray) and the clip box are world quantities: scaled with
    # the scene they cut the same image.
    h1, cam1, tf1 = scene(1.0)
    h, cam, tf = scene(scale)
    depth = np.full((32, 32), 14.0)
    box = ((2.0, 1.5, 2.5), (6.5, 6.0, 5.5))
    ref = amrstitch.render_image(amrstitch.Mesh(h1), cam1, tf1, depth=depth, clip=box)
    out = amrstitch.render_image(
        amrstitch.Mesh(h), cam, tf, depth=depth * scale, clip=tuple(np.array(box) * scale)
    )
    full = amrstitch.render_image(amrstitch.Mesh(h1), cam1, tf1)
    assert 0.01 < np.abs(full.image - ref.image).max()  # the range does cut
    assert np.abs(out.image - ref.image).max() < 1e-6
