"""Per-pixel ray ranges: depth limits and clip boxes/arrays (render(depth=, clip=)).

A limit cuts the slabs of the Riemann samples it passes through and nothing else, so a
range split in two composites back to the whole, and a depth inside a cell cuts that cell
exactly where the interpolant says."""

import numpy as np
import pytest
from test_render_cases import ramp_tf, three_level, two_level

import amrstitch

import amr_cases


def over(front: np.ndarray, back: np.ndarray) -> np.ndarray:
    """Premultiplied over: front composited over back."""
    return front + (1.0 - front[..., 3:4]) * back


def ray_arrays(cam: amrstitch.Camera) -> tuple[np.ndarray, np.ndarray]:
    o = np.zeros((cam.height, cam.width, 3))
    d = np.zeros_like(o)
    for y in range(cam.height):
        for x in range(cam.width):
            ro, rd, _, _ = cam.ray(x, y)
            o[y, x], d[y, x] = ro, rd
    return o, d


def oblique_camera(lo, hi, size=(20, 16), ortho=False):
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    c = (lo + hi) / 2
    e = float(np.max(hi - lo))
    eye = c + np.array([-0.9, -1.4, 1.1]) * e
    if ortho:
        return amrstitch.Camera.orthographic(eye, c, (0, 0, 1), 1.3 * e, *size)
    return amrstitch.Camera.look_at(eye, c, (0, 0, 1), 38, *size)


def scene(name):
    if name == "three-level":
        h = three_level()
        tf = ramp_tf()
    elif name == "two-level-r3":
        h = two_level(ratio=3)
        tf = ramp_tf()
    else:
        h = amr_cases.case(name, field=amr_cases.smooth_field)
        lo, hi = h.value_range
        tf = ramp_tf(lo, hi)
    mesh = amrstitch.Mesh(h)
    lo, hi = amr_cases.dual_domain(h)
    return h, mesh, tf, lo, hi


SCENES = ["three-level", "two-level-r3", "mixed_2_4", "boundary"]


@pytest.mark.parametrize("name", SCENES)
def test_infinite_depth_is_no_depth_bit_for_bit(name):
    _, mesh, tf, lo, hi = scene(name)
    for ortho in (False, True):
        cam = oblique_camera(lo, hi, ortho=ortho)
        inf = np.full((cam.height, cam.width), np.inf)
        for kw in ({}, {"order": "bottom-up", "check_watertight": True}, {"quality": "reference"}):
            plain = list(amrstitch.render(mesh, cam, tf, **kw))
            limited = list(amrstitch.render(mesh, cam, tf, depth=inf, **kw))
            wide = np.stack([np.full(inf.shape, -np.inf), inf], axis=-1)
            clipped = list(amrstitch.render(mesh, cam, tf, clip=wide, **kw))
            for a, b, c in zip(plain, limited, clipped, strict=True):
                assert np.array_equal(a.image, b.image), (name, ortho, kw, a.levels)
                assert np.array_equal(a.image, c.image), (name, ortho, kw, a.levels)


def cut_depths(cam, lo, hi, rng):
    """Per-pixel t between where the ray enters and leaves the data box (some beyond)."""
    o, d = ray_arrays(cam)
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (np.asarray(lo) - o) / d, (np.asarray(hi) - o) / d
    ta = np.nanmax(np.minimum(t1, t2), axis=-1)
    tb = np.nanmin(np.maximum(t1, t2), axis=-1)
    f = rng.uniform(-0.1, 1.1, size=ta.shape)
    return ta + f * (tb - ta)


@pytest.mark.parametrize("name", SCENES)
@pytest.mark.parametrize("mapping", ["linear", "exact"])
def test_complementary_ranges_composite_to_the_whole(name, mapping):
    _, mesh, tf, lo, hi = scene(name)
    rng = np.random.default_rng(7)
    cam = oblique_camera(lo, hi)
    t = cut_depths(cam, lo, hi, rng)
    kw = {"samples_per_cell": 3, "mapping": mapping, "image_dtype": "float64"}
    whole = amrstitch.render_image(mesh, cam, tf, **kw).image
    inf = np.full(t.shape, np.inf)
    front = amrstitch.render_image(mesh, cam, tf, depth=t, **kw).image
    back = amrstitch.render_image(mesh, cam, tf, clip=np.stack([t, inf], -1), **kw).image
    assert np.abs(over(front, back) - whole).max() < 1e-12
    # The cut changes the picture where it lies inside the data (it is not a no-op).
    assert np.abs(front - whole).max() > 1e-3


@pytest.mark.parametrize("name", SCENES)
def test_bricks_composite_to_the_whole(name):
    """Two clip boxes split along a lattice plane, composited in view order."""
    h, mesh, tf, lo, hi = scene(name)
    cam = oblique_camera(lo, hi)  # the eye is on the low-x, low-y, high-z side
    kw = {"samples_per_cell": 2, "image_dtype": "float64", "check_watertight": True}
    whole = amrstitch.render_image(mesh, cam, tf, **kw)
    big = 10 * float(np.max(np.asarray(hi) - np.asarray(lo)))
    dx = h.dx(0)[0]
    split = h.origin[0] + 4.5 * dx  # a level-0 lattice plane
    lo_box = ((lo[0] - big, lo[1] - big, lo[2] - big), (split, hi[1] + big, hi[2] + big))
    hi_box = ((split, lo[1] - big, lo[2] - big), (hi[0] + big, hi[1] + big, hi[2] + big))
    near = amrstitch.render_image(mesh, cam, tf, clip=lo_box, **kw)
    far = amrstitch.render_image(mesh, cam, tf, clip=hi_box, **kw)
    assert near.stats["unchained_pixels"] == 0 and far.stats["unchained_pixels"] == 0
    assert np.abs(over(near.image, far.image) - whole.image).max() < 1e-12
    assert np.abs(near.image - whole.image).max() > 1e-3


def reference_depth_image(mesh, cam, tf, depth, lo, hi, n=4000):
    """Independent integration of Mesh.sample along every ray up to the depth: midpoint
    samples of emission-absorption with the transfer function's slab opacity."""
    o, d = ray_arrays(cam)
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (np.asarray(lo) - o) / d, (np.asarray(hi) - o) / d
    ta = np.maximum(np.nanmax(np.minimum(t1, t2), axis=-1), 0)
    tb = np.minimum(np.nanmin(np.maximum(t1, t2), axis=-1), depth)
    out = np.zeros((*depth.shape, 4))
    for y in range(cam.height):
        for x in range(cam.width):
            if not tb[y, x] > ta[y, x]:
                continue
            ds = (tb[y, x] - ta[y, x]) / n
            ts = ta[y, x] + (np.arange(n) + 0.5) * ds
            v = mesh.sample(o[y, x] + ts[:, None] * d[y, x])
            rgba = tf(np.where(np.isnan(v), 0.0, v))
            a = np.where(np.isnan(v), 0.0, rgba[:, 3])
            op = -np.expm1(ds / tf.unit * np.log1p(-a))
            T = np.concatenate([[1.0], np.cumprod(1 - op)[:-1]])
            out[y, x, :3] = (T[:, None] * op[:, None] * rgba[:, :3]).sum(0)
            out[y, x, 3] = 1 - np.prod(1 - op)
    return out


def test_depth_plane_against_independent_integration():
    """A plane z = const inside the data (an opaque floor seen from above at an angle)
    ends every ray; coarse single-level cells so that a dropped partial cell would show."""
    n = 6
    axes = (np.arange(n) + 0.5) * 1.0
    x, y, z = np.meshgrid(axes, axes, axes, indexing="ij")
    field = 0.2 + 0.12 * x + 0.05 * y + 0.08 * z
    h = amrstitch.Hierarchy.from_arrays((0, 0, 0), 1.0, [], [(0, (0, 0, 0), (5, 5, 5), field)])
    mesh = amrstitch.Mesh(h)
    tf = ramp_tf(0.0, 1.5)
    lo, hi = amr_cases.dual_domain(h)
    cam = oblique_camera(lo, hi, size=(14, 12))
    o, d = ray_arrays(cam)

    def plane(zc):
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(d[..., 2] < 0, (zc - o[..., 2]) / d[..., 2], np.inf)

    depth = plane(2.37)  # inside the layer of cells between the lattice planes 1.5 and 2.5
    got = amrstitch.render_image(mesh, cam, tf, depth=depth, quality="reference").image
    ref = reference_depth_image(mesh, cam, tf, depth, lo, hi)
    err = np.abs(got - ref).max()
    assert err < 2e-5
    # Dropping the cells the plane cuts (ending the rays at z = 2.5) would be far off.
    dropped = reference_depth_image(mesh, cam, tf, plane(2.5), lo, hi, n=1000)
    assert np.abs(dropped - ref).max() > 100 * err


def test_bad_ranges_are_rejected():
    _, mesh, tf, lo, hi = scene("three-level")
    cam = oblique_camera(lo, hi)
    shape = (cam.height, cam.width)
    bad = np.full(shape, 5.0)
    bad[3, 4] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        amrstitch.render_image(mesh, cam, tf, depth=bad)
    with pytest.raises(ValueError, match="shape"):
        amrstitch.render_image(mesh, cam, tf, depth=np.ones((3, 3)))
    with pytest.raises(ValueError, match="clip"):
        amrstitch.render_image(mesh, cam, tf, clip=((0, 0, 0), (1, 1)))
    with pytest.raises(ValueError, match="clip"):
        amrstitch.render_image(mesh, cam, tf, clip=((0, 0, 0), (1, -1, 1)))
