"""The renderer against an independent reference integrator (tests/oracle.py).

Every render path is compared with the oracle, which ray-marches the interpolant
(``Mesh.sample``, or an analytic field) with fine midpoint steps and composites front to
back in NumPy. Tolerances: see tests/oracle_cases.py (4x the oracle's Richardson error
estimate, plus a stated allowance for the linear mapping and one partial pass, plus
float32 rounding; the faces, exact by default, need none).
"""

from __future__ import annotations

import numpy as np
import oracle
import oracle_cases
import pytest
from oracle_cases import (
    FLOAT32,
    LINEAR,
    PASSES,
    View,
    camera,
    compare,
    hierarchy,
    mesh,
    oracle_step,
    pass_scene,
    transfer,
)
from test_camera import blender_like_projection

import amrstitch

from amr_cases import CASES, build, case, dual_domain, linear_field, scaled

# --- the oracle itself ------------------------------------------------------------------


def _cameras():
    args = ((3, -4, 5), (0.5, 0.25, 0), (0, 0, 1))
    w2c = np.eye(4)
    w2c[2, 3] = -10.0
    return {
        "perspective": amrstitch.Camera.look_at(*args, 40.0, 9, 7),
        "orthographic": amrstitch.Camera.orthographic(*args, 3.0, 9, 7),
        "blender-shift": amrstitch.Camera.from_matrices(
            w2c, blender_like_projection(2.0, 15.0, 0.1), 9, 6
        ),
        "blender-ortho": amrstitch.Camera.from_matrices(
            w2c, blender_like_projection(1.0, 20.0, 0.1, 6.0), 9, 6
        ),
    }


@pytest.mark.parametrize("name", list(_cameras()))
def test_oracle_rays_are_the_cameras_rays(name):
    # The oracle derives rays from the matrices alone; the camera's own rays and its
    # projection (checked against Blender's convention in test_camera.py) must agree.
    cam = _cameras()[name]
    rays = oracle.camera_rays(cam)
    for py in range(cam.height):
        for px in range(cam.width):
            o, d, tmin, tmax = (np.asarray(v, float) for v in cam.ray(px, py))
            np.testing.assert_allclose(rays.direction[py, px], d, atol=1e-12)
            start = rays.origin[py, px] + rays.tmin[py, px] * rays.direction[py, px]
            np.testing.assert_allclose(start, o + tmin * d, atol=1e-12)
            assert np.isinf(tmax) == np.isinf(rays.tmax[py, px])
            if not np.isinf(tmax):
                assert abs(tmax - rays.tmax[py, px]) < 1e-9
            p = rays.origin[py, px] + (rays.tmin[py, px] + 1.0) * rays.direction[py, px]
            np.testing.assert_allclose(cam.project(p)[0], [px + 0.5, py + 0.5], atol=1e-9)


def test_oracle_table_follows_the_documented_semantics():
    tf = amrstitch.TransferFunction(
        [[1, 0, 0, 0.0], [0, 1, 0, 0.5], [0, 0, 1, 1.0]], 1.0, 3.0, unit=0.5
    )
    t = oracle.Table(tf)
    out = t(np.array([0.0, 1.0, 1.5, 2.0, 3.0, 9.0, np.nan]))
    expect = [
        [1, 0, 0, 0],  # clamped below
        [1, 0, 0, 0],
        [0.5, 0.5, 0, 0.25],  # halfway between entries 0 and 1
        [0, 1, 0, 0.5],
        [0, 0, 1, 1],
        [0, 0, 1, 1],  # clamped above
        [0, 0, 0, 0],  # NaN: transparent
    ]
    np.testing.assert_allclose(out, expect, atol=1e-15)
    log = oracle.Table(amrstitch.TransferFunction([[1, 1, 1, 0], [1, 1, 1, 1]], 1.0, 100.0, "log"))
    np.testing.assert_allclose(log(np.array([10.0, -1.0, 0.0]))[:, 3], [0.5, 0, 0], atol=1e-15)
    # Level weights: opacity scaled and clamped at 1; HSV saturation scaled, hue and
    # value kept: (1, 0.5, 0) has s = 1, v = 1; at half saturation it is (1, 0.75, 0.5).
    np.testing.assert_allclose(t(np.array([2.0]), opacity=3.0)[0, 3], 1.0)
    orange = oracle.Table(amrstitch.TransferFunction([[1, 0.5, 0, 0.2]] * 2, 0.0, 1.0))
    np.testing.assert_allclose(orange(np.array([0.5]), saturation=0.5)[0], [1, 0.75, 0.5, 0.2])
    # And the binding's own evaluation of the table (not used by the oracle) agrees.
    rng = np.random.default_rng(0)
    rgba = rng.uniform(0, 1.5, (6, 4))
    rgba[:, 3] = rng.uniform(0, 1, 6)
    for scale in ("linear", "log"):
        tf = amrstitch.TransferFunction(rgba, 0.5, 3.0, scale=scale, unit=0.7)
        v = np.concatenate([rng.uniform(-1, 4, 500), [np.nan, 0.0, 0.5, 3.0]])
        for w in [(1, 1), (0.3, 1), (1, 0), (1, 2.5), (2, 0.4)]:
            np.testing.assert_allclose(oracle.Table(tf)(v, *w), tf(v, *w), atol=1e-12)


def test_oracle_level_map_follows_the_lattice_rule():
    # mixed_2_4: level 1 over level-0 cells 3..12 x 3..11 x 3..10, level 2 (ratio 4 to
    # level 1) over level-0 cells 5..8 x 5..9 x 5..7 (amr_cases.case_boxes).
    lm = oracle.LevelMap(hierarchy("mixed_2_4"))
    pts = np.array([[0.1, 0.1, 0.1], [0.45, 0.45, 0.45], [0.7, 0.75, 0.65], [1.2, 1.0, 0.9]])
    assert lm(pts).tolist() == [0, 1, 2, 1]
    # Just outside the coarse lattice cubes with a covered corner: still level 0.
    assert lm(np.array([[0.24, 0.5, 0.5], [0.26, 0.5, 0.5]])).tolist() == [0, 1]


def test_oracle_converges_at_second_order():
    # Halving the step must cut the error about 4x (midpoint rule, O(dt^2)): compare
    # three steps on a smooth analytic field with an exact answer in closed form.
    # Constant opacity and a colour linear in z along a ray parallel to z: E and T are
    # known exactly (straight colour c(z), extinction tau per unit length).
    lo, hi = np.zeros(3), np.ones(3)
    cam = amrstitch.Camera.orthographic((0.5, 0.5, 3), (0.5, 0.5, 0), (0, 1, 0), 0.5, 2, 2)
    tf = amrstitch.TransferFunction([[0, 0, 0, 0.6], [1, 1, 1, 0.6]], 0.0, 1.0)
    scene = oracle.analytic_scene(lambda x, y, z: z, lo, hi)
    tau = -np.log(0.4)
    # Ray from z = 1 down to 0: s = 1 - z; E = int_0^1 (1 - s) tau exp(-tau s) ds.
    exact = 1 - (1 - np.exp(-tau)) / tau
    errs = [
        abs(oracle.render(scene, cam, tf, step).image[0, 0, 0] - exact)
        for step in (0.1, 0.05, 0.025)
    ]
    assert 3.5 < errs[0] / errs[1] < 4.5 and 3.5 < errs[1] / errs[2] < 4.5, errs
    img = oracle.render(scene, cam, tf, 0.025)
    assert abs(img.image[0, 0, 0] - exact) < 1.5 * img.error[0, 0, 0]
    np.testing.assert_allclose(img.image[0, 0, 3], 1 - np.exp(-tau), atol=1e-12)


# --- generated layouts: every cell shape, both mappings ---------------------------------


@pytest.mark.parametrize("name", CASES)
@pytest.mark.parametrize("mapping", ["exact", "linear"])
def test_generated_layout_matches_oracle(name, mapping):
    allowance = LINEAR if mapping == "linear" else 0.0
    v = View(name, mapping=mapping, allowance=allowance)
    diff, tol, r = compare(v)
    assert diff <= tol, (name, mapping, diff, tol)
    # The paths this view exercised: regular regions and stitch cells always; dual blocks
    # where boxes of one level touch (the L-shapes and "touching").
    assert r.stats["regions"] > 0 and r.stats["explicit_cells"] > 0
    if name.startswith("lshape") or name == "touching":
        assert r.stats["dual_blocks"] > 0
    counts = mesh(name).cell_counts()
    assert min(counts["pyramid"], counts["prism"], counts["hexahedron"]) > 0
    if name in ("lshape_r4", "mixed_2_4"):
        assert counts["folded_cubes_split"] > 0  # folded splits at ratio 4


def test_background_is_composited_behind_the_volume():
    v = View("lshape_r2", background=(0.2, 0.3, 0.4, 1.0))
    diff, tol, _ = compare(v)
    assert diff <= tol, (diff, tol)


# --- progressive passes and level transfer functions ------------------------------------


@pytest.mark.parametrize(
    "order, index", [("top-down", 0), ("top-down", 1), ("bottom-up", 0), ("bottom-up", 1)]
)
def test_each_progressive_pass_matches_oracle(order, index):
    # mixed_2_4 has three levels; pass 2 of either order is the complete image (above).
    # Bottom-up pass 0 (the finest level alone) needs PASSES (oracle_cases.py).
    v = View("mixed_2_4", order=order, pass_index=index, allowance=PASSES)
    diff, tol, r = compare(v)
    assert diff <= tol, (order, index, diff, tol)
    assert r.levels == ((0,), (0, 1))[index] if order == "top-down" else ((2,), (1, 2))[index]


@pytest.mark.parametrize("order, index", [("top-down", -1), ("bottom-up", 1)])
def test_level_weights_match_oracle(order, index):
    # Opacity weights above and below 1, saturation reduced and raised (clamped at 1).
    # Opacity stays below 1 (0.6 * 1.6): a weighted alpha clamped at 1 is a jump of the
    # integrand the oracle does not locate, which would make its rule O(dt) there.
    v = View(
        "mixed_2_4",
        order=order,
        pass_index=index,
        level_opacity=(0.4, 1.6, 0.7),
        level_saturation=(0.2, 1.0, 3.0),
    )
    diff, tol, _ = compare(v)
    assert diff <= tol, (order, index, diff, tol)


# --- the exact mapping: the inverse trilinear map, checked on a linear field ------------


def _axis_view(name: str, axis: int, size: int = 32):
    """Orthographic, nearly along `axis`: rays run close to the collapsed edges of the
    stitch cells, where a poor inverse of the trilinear map shows most."""
    h = case(name, field=linear_field)
    lo, hi = dual_domain(h)
    c, ext = (lo + hi) / 2, float(np.max(hi - lo))
    d = np.zeros(3)
    d[axis], d[(axis + 1) % 3], d[(axis + 2) % 3] = 1.0, 0.01, 0.007
    up = np.zeros(3)
    up[(axis + 2) % 3] = 1.0
    cam = amrstitch.Camera.orthographic(c + 3 * ext * d, c, up, 1.6, size, size)
    vm = float(linear_field(*c))
    tf = amrstitch.TransferFunction([[1, 0, 0, 0.3], [0, 0, 1, 0.6]], vm - 1, vm + 1, unit=ext / 8)
    return h, (lo, hi), cam, tf


@pytest.mark.parametrize("name, axis", [("mixed_2_4", 0), ("mixed_2_4", 1), ("lshape_r3", 2)])
def test_exact_mapping_reproduces_a_linear_field(name, axis):
    # A field linear in x, y, z is reproduced exactly by the interpolant in every cell
    # (DESIGN.md invariant 3), so the oracle evaluates it analytically inside the level-0
    # dual box (these layouts do not touch the domain boundary): no Mesh.sample at all.
    h, (lo, hi), cam, tf = _axis_view(name, axis)
    ref = oracle.render(oracle.analytic_scene(linear_field, lo, hi), cam, tf, step=0.001)
    img = amrstitch.render_image(
        amrstitch.Mesh(h), cam, tf, samples_per_cell=64, mapping="exact"
    ).image
    # No allowance: with exact faces the differences are 1.7e-7 to 7.5e-7 against a
    # sampling tolerance of 2.4e-6 to 3.7e-6 (the triangle split was off by up to 6.7e-6;
    # a 1-iteration Newton solve errs by 2e-5 to 5e-5 here).
    tol = 4 * ref.error.max() + FLOAT32
    diff = np.abs(img - ref.image).max()
    assert diff <= tol, (name, axis, diff, tol)


@pytest.mark.parametrize("name, axis", [("mixed_2_4", 0), ("lshape_r4", 1)])
def test_riemann_sums_converge_at_second_order(name, axis):
    # The paper's sums at few samples per cell: midpoint samples make the error fall 4x
    # per doubling (O(ds^2)); samples placed off the midpoints in any kind of cell add
    # an O(ds) term and the ratio drops towards 2. Linear field, analytic oracle (its
    # own error is far below the renderer's at these sample counts).
    h, (lo, hi), cam, tf = _axis_view(name, axis, size=24)
    ref = oracle.render(oracle.analytic_scene(linear_field, lo, hi), cam, tf, step=0.002)
    m = amrstitch.Mesh(h)
    errs = [
        np.abs(
            amrstitch.render_image(m, cam, tf, samples_per_cell=n, mapping="exact").image
            - ref.image
        ).mean()
        for n in (1, 2, 4)
    ]
    assert errs[0] / errs[1] > 3.2 and errs[1] / errs[2] > 3.2, errs


# --- the linear mapping: where it samples inside stitch cells ---------------------------


def _x_field(x, y, z):
    return 1.0 + 2.0 * x + 0.0 * (y + z)


def _x_slab(r: int) -> amrstitch.Hierarchy:
    """Level 1 over level-0 cells 5..9 in x and the whole domain in y and z: the only
    level transitions are the two faces normal to x."""
    return build([(1, *scaled(r, (5, 0, 0), (9, 15, 15)))], [r], field=_x_field)


# Cube-parameter bits of a cell's corners (corner c: u = c & 1, v = c >> 1 & 1, w = c >> 2
# & 1, as the trilinear weights take them) and a constant: x affine in (u, v, w).
_AFFINE = np.array([[c & 1, c >> 1 & 1, c >> 2 & 1, 1] for c in range(8)], float)


@pytest.mark.parametrize("r", [2, 3, 4])
@pytest.mark.parametrize("mapping", ["linear", "exact"])
def test_stitch_cells_are_sampled_at_slab_midpoints(r, mapping):
    # The LINEAR allowance (up to 1.05e-3) hides where mapping="linear" samples stitch
    # cells. Here it is not needed: on a slab refined across the whole y-z extent every
    # stitch cell's corner x is affine in its cube parameters (checked below), so with a
    # field of x alone the interpolant there is f(x) and linear parameters between entry
    # and exit give f at the ray's own points, exactly as the exact mapping does. What
    # is left is the midpoint rule: its O(ds^2) error bounds the tolerance, while
    # samples off the slab midpoints of the stitch cells (box cells keep theirs) add
    # O(ds) at both transitions, in the same direction (f grows along every ray).
    h = _x_slab(r)
    m = amrstitch.Mesh(h)
    x = m._explicit_cell_arrays()[0][:, :, 0]  # (cells, 8 corners)
    fit = np.linalg.lstsq(_AFFINE, x.T, rcond=None)[0]
    assert len(x) > 1000 and np.abs(_AFFINE @ fit - x.T).max() < 1e-12

    lo, hi = dual_domain(h)
    c, ext = (lo + hi) / 2, float(np.max(hi - lo))
    d = np.array([1.0, 0.01, 0.007])  # along x, a little off the lattice planes
    # Ortho height 1 of the 1.5 wide y-z extent: the rays stay clear of the boundary
    # slivers where level 1 meets the domain's y and z faces.
    cam = amrstitch.Camera.orthographic(c + 3 * ext * d, c, (0, 0, 1), 1.0, 10, 10)
    vlo, vhi = _x_field(lo[0], 0.0, 0.0), _x_field(hi[0], 0.0, 0.0)
    tf = amrstitch.TransferFunction([[1, 0, 0, 0.2], [0, 0, 1, 0.5]], vlo, vhi, unit=ext / 2)
    n = 16
    rendered = amrstitch.render_image(m, cam, tf, samples_per_cell=n, mapping=mapping)
    assert rendered.stats["explicit_cells"] > 0

    scene = oracle.analytic_scene(_x_field, lo, hi)
    ref = oracle.render(scene, cam, tf, step=1e-3)
    # The renderer's longest slab: no cell is longer in x than a level-0 cell, and a
    # ray's chord is its x extent times |d| / d_x. The oracle's Richardson estimate at
    # that step is the size of a midpoint rule's error there (the renderer's slabs are
    # no longer); 4x as in oracle_cases.
    ds_max = h.dx(0)[0] * np.linalg.norm(d) / d[0] / n
    coarse = oracle.render(scene, cam, tf, step=ds_max)
    tol = 4 * (coarse.error.max() + ref.error.max()) + FLOAT32
    diff = np.abs(rendered.image - ref.image).max()
    assert diff <= tol, (r, mapping, diff, tol)
    assert tol < LINEAR / 20 and rendered.image[..., 3].min() > 0.2


# --- the shared real data ---------------------------------------------------------------

FRAME3 = "amrclaw/euler_3d_radial_r22/fort.q0003"
SHARED = [
    # Stitch cells and dual blocks of a real AMRClaw run; fine boxes at the domain
    # boundary, whose outer faces the triangle split misplaced (it needed 3e-4).
    View(FRAME3, note="amrclaw frame 3"),
    View(FRAME3, scale="log", note="log scale"),
    View(FRAME3, order="bottom-up", pass_index=0),
    # Every level covers the whole domain: only dual hexahedra (regular regions and dual
    # blocks), where both mappings are exact: no allowance.
    View("amrex/plt2_F"),
    View("amrex/plt2_F", mapping="linear"),
    View("amrex/plt2_F", order="top-down", pass_index=1),
    # (1.3, -1.7, 1.1) sends one ray of 24x24 through a corner of the mesh for 6e-5,
    # less than an oracle step (oracle.py: such a sliver can be missed); look past it.
    View("amrex/plt_eb_3d", direction=(1.3, -1.7, 1.2)),
]


@pytest.mark.parametrize(
    "v", SHARED, ids=[f"{v.data}-{v.mapping}-{v.scale}-{v.order}{v.pass_index}" for v in SHARED]
)
def test_shared_data_matches_oracle(v):
    diff, tol, r = compare(v)
    assert diff <= tol, (v.data, diff, tol)
    assert r.image[..., 3].max() > 0.05  # something is in view


# Transparent space: alpha 0 over the lower part of the value range, so runs of
# transparent cubes (skipped a group of 4^3 at a time, region_march.h) lie before, between
# and behind opaque ones, as in a blast wave's quiet surroundings.
WINDOW = [[0.2, 0.3, 1.0, 0.0], [0.2, 0.3, 1.0, 0.0], [1.0, 0.6, 0.1, 0.0], [1.0, 0.9, 0.3, 0.7]]


@pytest.mark.parametrize("data", [FRAME3, "mixed_2_4", "deep"])
def test_transparent_space_matches_oracle(data):
    v = View(data)
    h = hierarchy(data)
    _, ext = oracle_cases.frame(h)
    lo, hi = h.value_range
    tf = amrstitch.TransferFunction(np.array(WINDOW), lo, hi, unit=ext / 8)
    # A quarter of the usual oracle step: where a ray grazes the window's edge (alpha's
    # kink) the oracle's own error estimate is too small at its usual step (frame 3:
    # estimated 2e-5, off by 2.2e-4, 1.4e-6 at a quarter of the step).
    ref = oracle.render(pass_scene(v), camera(v), tf, oracle_step(v) / 4)
    r = amrstitch.render_image(
        mesh(data), camera(v), tf, samples_per_cell=v.samples, mapping=v.mapping
    )
    tol = 4 * float(ref.error.max()) + FLOAT32
    diff = float(np.abs(r.image - ref.image).max())
    assert diff <= tol, (diff, tol)
    assert r.image[..., 3].max() > 0.05  # something is in view
    # Most of what the rays cross is transparent.
    assert r.stats["shaded_crossings"] < 0.6 * r.stats["cell_crossings"]


def _ball(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    return 2.0 - np.sqrt((x - 1.4) ** 2 + (y - 1.3) ** 2 + (z - 1.5) ** 2)


def test_transparent_space_around_a_ball_matches_oracle():
    # An opaque ball (refined at its centre) in transparent space: rays cross whole
    # groups of transparent level-0 cubes and enter the ball right after one, where a
    # group skipped one cube too far (or too short) changes the image.
    h = build([(1, *scaled(2, (11, 10, 12), (17, 16, 18)))], [2], n0=28, field=_ball)
    lo, hi = dual_domain(h)
    c, ext = (lo + hi) / 2, float(np.max(hi - lo))
    cam = amrstitch.Camera.look_at(c + np.array([1.3, -1.7, 1.1]) * ext, c, (0, 0, 1), 30.0, 32, 32)
    vlo, vhi = h.value_range
    tf = amrstitch.TransferFunction(np.array(WINDOW), vlo, vhi, unit=ext / 8)
    scene = oracle.mesh_scene(h)
    ref = oracle.render(scene, cam, tf, float(h.dx(0)[0]) / 48)
    r = amrstitch.render_image(amrstitch.Mesh(h), cam, tf, samples_per_cell=32, mapping="exact")
    tol = 4 * float(ref.error.max()) + FLOAT32
    diff = float(np.abs(r.image - ref.image).max())
    assert diff <= tol, (diff, tol)
    assert r.image[..., 3].max() > 0.3
    assert r.stats["shaded_crossings"] < 0.3 * r.stats["cell_crossings"]


# --- ray ranges: depth limits and clip boxes ----------------------------------------------


def _range_setup():
    v = View("mixed_2_4")
    h = hierarchy(v.data)
    return v, h, camera(v), transfer(v), oracle.mesh_scene(h)


def test_depth_limit_matches_oracle():
    # Each pixel's ray ends somewhere between 15 % and 85 % of its way through the
    # volume (cutting cells of every kind); one column has no limit (inf).
    v, h, cam, tf, scene = _range_setup()
    t0, t1 = oracle.clip_to_box(oracle.camera_rays(cam), scene.lo, scene.hi)
    frac = (
        np.linspace(0.15, 0.85, cam.width)[None, :] + 0.1 * np.sin(np.arange(cam.height))[:, None]
    )
    depth = np.where(t1 > t0, t0 + frac * (t1 - t0), 0.0)
    depth[:, 3] = np.inf
    ref = oracle.render(scene, cam, tf, oracle_step(v), depth=depth)
    img = amrstitch.render_image(
        mesh(v.data), cam, tf, samples_per_cell=v.samples, mapping="exact", depth=depth
    ).image
    full = amrstitch.render_image(mesh(v.data), cam, tf, samples_per_cell=v.samples).image
    tol = 4 * ref.error.max() + FLOAT32
    diff = np.abs(img - ref.image).max()
    assert diff <= tol, (diff, tol)
    assert np.abs(img - full).max() > 100 * tol  # the limit matters in this view


def test_clip_box_matches_oracle():
    v, h, cam, tf, scene = _range_setup()
    box = (np.array([0.3, 0.2, 0.35]), np.array([1.1, 0.9, 1.2]))
    clipped = oracle.Scene(
        scene.sample,
        np.maximum(scene.lo, box[0]),
        np.minimum(scene.hi, box[1]),
        scene.level_of,
        scene.min_level,
        scene.planes,
    )
    ref = oracle.render(clipped, cam, tf, oracle_step(v))
    img = amrstitch.render_image(
        mesh(v.data), cam, tf, samples_per_cell=v.samples, mapping="exact",
        clip=(tuple(box[0]), tuple(box[1])),
    ).image  # fmt: skip
    tol = 4 * ref.error.max() + FLOAT32
    diff = np.abs(img - ref.image).max()
    assert diff <= tol, (diff, tol)
