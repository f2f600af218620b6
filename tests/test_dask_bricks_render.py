"""Bricked frames equal the single-process image to 1e-6 per channel: generated
hierarchies and the shared data, 2, 3, 4 and 8 bricks, several views; in-process for
speed, and on a LocalCluster of two worker processes (compositing tree on the workers)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import amrstitch
from amrstitch.distributed import CameraSpec, RenderSettings
from amrstitch.distributed.bricks import plan, render_bricked
from amrstitch.distributed.settings import transfer_function

from amr_cases import case, smooth_field
from shared_data import DATA

SIZE = (36, 28)
COUNTS = [2, 3, 4, 8]
# Views as (direction from the centre in units of the domain's radius, fov or None for an
# orthographic camera): oblique, axis-aligned (rays along a split plane), from below,
# orthographic, and from inside the domain.
VIEWS = {
    "oblique": ((1.3, -1.7, 1.1), 35.0),
    "axis": ((0.0, -3.0, 0.0), 30.0),
    "below": ((-1.1, 0.9, -1.6), 40.0),
    "ortho": ((1.5, 1.2, 0.8), None),
    "inside": ((0.15, -0.1, 0.05), 100.0),
}


def camera_for(h: amrstitch.Hierarchy, view: str) -> CameraSpec:
    lo, hi = (np.asarray(v, dtype=np.float64) for v in h.domain(0))
    dx, o = np.asarray(h.dx(0)), np.asarray(h.origin)
    wlo, whi = o + lo * dx, o + (hi + 1) * dx
    c, r = (wlo + whi) / 2, float(np.linalg.norm(whi - wlo) / 2)
    d, fov = VIEWS[view]
    eye = tuple(float(v) for v in c + np.asarray(d) * r)
    target = tuple(float(v) for v in c)
    if fov is None:
        return CameraSpec(eye=eye, target=target, ortho_scale=2.2 * r)
    return CameraSpec(eye=eye, target=target, fov=fov)


def settings_for(h: amrstitch.Hierarchy) -> RenderSettings:
    vmin, vmax = h.value_range
    return RenderSettings(size=SIZE, range=(vmin, vmax), samples_per_cell=2, mapping="linear")


def whole_image(h: amrstitch.Hierarchy, cam: CameraSpec, s: RenderSettings) -> np.ndarray:
    """The single-process reference: the whole mesh, no clip."""
    p = plan(h, 1)
    return amrstitch.render_image(
        amrstitch.Mesh(h),
        cam.build(s.size),
        transfer_function(s, p.domain),
        samples_per_cell=s.samples_per_cell,
        mapping=s.mapping,
        integration=s.integration,
    ).image


def check(h, source, view, counts=COUNTS, **where) -> None:
    cam, s = camera_for(h, view), settings_for(h)
    ref = whole_image(h, cam, s)
    assert ref[..., 3].max() > 0.05, "the view shows the volume"
    for n in counts:
        img, stats = render_bricked(source, cam, s, bricks=n, **where)
        assert len(stats) == n
        err = np.abs(img - ref).max()
        assert err <= 1e-6, f"{n} bricks, view {view}: max error {err:.3g}"


GENERATED_VIEWS = [
    ("touching", "oblique"), ("touching", "axis"), ("touching", "inside"),
    ("mixed_2_4", "below"), ("mixed_2_4", "ortho"),
    ("deep", "oblique"), ("deep", "ortho"),
    ("lshape_r3", "axis"), ("lshape_r3", "below"),
]  # fmt: skip
SHARED_VIEWS = [
    ("amrex/plt2_F", "oblique"), ("amrex/plt2_F", "axis"), ("amrex/plt2_F", "inside"),
    ("amrex/plt_eb_3d", "ortho"), ("amrex/plt_eb_3d", "below"),
    ("amrclaw/euler_3d_radial_r22/fort.q0003", "oblique"),
]  # fmt: skip


@pytest.mark.parametrize(("name", "view"), GENERATED_VIEWS)
def test_generated_bricks_equal_whole_in_process(name, view):
    h = case(name, field=lambda x, y, z: smooth_field(x, y, z) + 1.5)
    check(h, h, view, workers=0)


@pytest.mark.parametrize(("name", "view"), SHARED_VIEWS)
def test_shared_data_bricks_equal_whole_in_process(name, view):
    path = DATA / name
    counts = [3, 8] if "amrclaw" in name else COUNTS  # the largest file: two counts
    check(amrstitch.load(path), path, view, counts, workers=0)


def test_one_brick_with_the_domain_clip_is_the_whole_image():
    h = case("touching", field=lambda x, y, z: smooth_field(x, y, z) + 1.5)
    cam, s = camera_for(h, "oblique"), settings_for(h)
    img, _ = render_bricked(h, cam, s, bricks=1, workers=0)
    np.testing.assert_array_equal(img, whole_image(h, cam, s))


def test_preintegrated_bricks_compose_to_the_whole_image():
    """Pre-integrated pieces cut at the bricks' clip planes: their optical depths add up
    exactly, so alpha matches to float32 rounding; the colour of a cut piece is placed by
    the model's extinction-weighted mean, so colour differs by that model's error."""
    h = case("mixed_2_4", field=lambda x, y, z: smooth_field(x, y, z) + 1.5)
    cam = camera_for(h, "oblique")
    s = dataclasses.replace(settings_for(h), integration="preintegrated")
    ref = whole_image(h, cam, s)
    samples = whole_image(h, cam, settings_for(h))
    assert np.abs(ref - samples).max() > 1e-4  # the knob reached the renderer
    for n in (2, 5):
        img, _ = render_bricked(h, cam, s, bricks=n, workers=0)
        assert np.abs(img[..., 3] - ref[..., 3]).max() <= 1e-6, n
        assert np.abs(img - ref).max() <= 1e-3, n  # measured 4.8e-4


def test_float32_bricks_compose_to_the_float32_whole_image(tmp_path):
    """settings.dtype reaches every brick's reader (the plotfile region reader and the
    crop of an in-memory hierarchy): the bricks compose to the whole float32 image. The
    field varies by 1e-6 around 2, below float32's resolution at the range's scale, so
    float64 bricks would show a visibly different image."""
    from amrstitch.distributed.brick_reader import crop_hierarchy, load_region
    from amrstitch.distributed.kdtree import Brick

    h = case("mixed_2_4", field=lambda x, y, z: 2.0 + 1e-6 * smooth_field(x, y, z))
    path = amrstitch.write_plotfile(h, tmp_path / "plt_tiny")
    h32 = amrstitch.load(path, dtype="float32")
    region = Brick((0, 0, 0), (7, 7, 7))
    assert load_region(path, region, dtype="float32").dtype == "float32"
    assert crop_hierarchy(h32, region).dtype == "float32"
    cam = camera_for(h, "oblique")
    s = settings_for(h)
    ref64 = whole_image(h, cam, s)
    s = dataclasses.replace(s, dtype="float32")
    ref = whole_image(h32, cam, s)
    assert np.abs(ref - ref64).max() > 1e-2
    for source in (path, h32):
        img, _ = render_bricked(source, cam, s, bricks=3, workers=0)
        assert np.abs(img - ref).max() <= 1e-6


def test_wrong_view_order_is_caught():
    """Compositing back to front instead would not match: the equality above can fail."""
    from amrstitch.distributed import bricks as mod

    h = case("touching", field=lambda x, y, z: smooth_field(x, y, z) + 1.5)
    cam, s = camera_for(h, "oblique"), settings_for(h)
    ref = whole_image(h, cam, s)
    good, _ = render_bricked(h, cam, s, bricks=4, workers=0)
    original = mod.composite_parts
    try:
        mod.composite_parts = lambda front, back: original(back, front)
        bad, _ = render_bricked(h, cam, s, bricks=4, workers=0)
    finally:
        mod.composite_parts = original
    assert np.abs(good - ref).max() <= 1e-6 < np.abs(bad - ref).max()


def test_bricks_on_local_cluster_equal_whole(tmp_path, client):
    """Generated (written as a plotfile, so each worker reads only its region) and shared
    data, bricks rendered and composited on two worker processes."""
    h = case("mixed_2_4", field=lambda x, y, z: smooth_field(x, y, z) + 1.5)
    path = amrstitch.write_plotfile(h, tmp_path / "plt_mixed", boxes_per_file=3)
    for view in ("oblique", "below"):
        check(amrstitch.load(path), str(path), view, client=client)
    shared = DATA / "amrex" / "plt2_F"
    check(amrstitch.load(shared), str(shared), "axis", counts=[3, 8], client=client)
    _, stats = render_bricked(str(path), camera_for(h, "oblique"), settings_for(h), bricks=4,
                              client=client)  # fmt: skip
    assert len({st["pid"] for st in stats}) == 2  # both workers rendered bricks
    assert max(st["cells"] for st in stats) < amrstitch.load(path).num_cells
