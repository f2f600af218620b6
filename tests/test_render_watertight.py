"""Watertightness: every pixel's segments chain, and uniform data gives the analytic
transparency exp(-tau L) with L the chord through the level-0 dual box, so any crack or
overlap anywhere along a ray would show."""

import numpy as np
import pytest
from test_render_cases import (
    chord_lengths,
    constant_tf,
    dual_box,
    nested,
    ramp_tf,
    three_level,
    two_level,
)

import amrstitch

import amr_cases

A = 0.3  # slab opacity per world unit


def cameras(lo, hi, size=24):
    c = (np.asarray(lo) + np.asarray(hi)) / 2
    ext = float(np.max(np.asarray(hi) - np.asarray(lo)))
    far = 3 * ext
    return {
        "persp-oblique": amrstitch.Camera.look_at(
            c + np.array([-1.1, -1.7, -2.3]) * ext, c, (0, 0, 1), 35, size, size
        ),
        "ortho-oblique": amrstitch.Camera.orthographic(
            c + np.array([1.3, 0.7, 2.1]) * ext, c, (0, 1, 0), 1.4 * ext, size, size
        ),
        # Along the axes with pixel centres on lattice planes: rays lie in cell faces and
        # pass through edges and vertices.
        "ortho-z": amrstitch.Camera.orthographic(
            c + (0, 0, far), c, (0, 1, 0), float(hi[1] - lo[1]) + 1, size, size
        ),
        "ortho-x": amrstitch.Camera.orthographic(
            c - (far, 0, 0), c, (0, 0, 1), float(hi[2] - lo[2]) + 1, size, size
        ),
        "persp-y": amrstitch.Camera.look_at(c - (0, far, 0), c, (0, 0, 1), 30, size + 1, size + 1),
        "persp-z": amrstitch.Camera.look_at(c + (0, 0, far), c, (0, 1, 0), 30, size + 1, size + 1),
    }


HIERARCHIES = {
    "one-level": lambda v: amrstitch.Hierarchy.from_arrays(
        (0, 0, 0),
        1.0,
        [],
        [
            (0, (0, 0, 0), (5, 7, 7), np.full((6, 8, 8), v)),
            (0, (6, 0, 0), (7, 7, 7), np.full((2, 8, 8), v)),
        ],
    ),
    "two-level": lambda v: two_level(value=v),
    "two-level-r4": lambda v: two_level(value=v, ratio=4),
    "two-level-r3": lambda v: two_level(value=v, ratio=3),
    "three-level": lambda v: three_level(value=v),
}


@pytest.mark.parametrize("name", list(HIERARCHIES))
def test_uniform_field_is_exact_and_chained(name):
    h = HIERARCHIES[name](1.0)
    mesh = amrstitch.Mesh(h)
    tf = constant_tf(A)
    lo, hi = dual_box(h)
    for cname, cam in cameras(lo, hi).items():
        for order in ("top-down", "bottom-up"):
            passes = list(amrstitch.render(mesh, cam, tf, order=order, check_watertight=True))
            for p in passes:
                assert p.stats["unchained_pixels"] == 0, (name, cname, order, p.levels)
        img = passes[-1].image
        expect = 1 - (1 - A) ** chord_lengths(cam, lo, hi)
        np.testing.assert_allclose(img[..., 3], expect, atol=2e-6, err_msg=f"{name} {cname}")
        # Emission of a constant colour: E = C * alpha.
        np.testing.assert_allclose(img[..., 0], 1.0 * expect, atol=2e-6)
        np.testing.assert_allclose(img[..., 2], 0.25 * expect, atol=2e-6)


@pytest.mark.parametrize("name", ["two-level", "three-level"])
def test_random_field_chained_every_pass(name):
    h = HIERARCHIES[name](None)
    mesh = amrstitch.Mesh(h)
    lo, hi = dual_box(h)
    for cname, cam in cameras(lo, hi, size=20).items():
        for order in ("top-down", "bottom-up"):
            for p in amrstitch.render(mesh, cam, ramp_tf(), order=order, check_watertight=True):
                assert p.stats["unchained_pixels"] == 0, (name, cname, order, p.levels)
                assert p.stats["segments"] > 0


def test_ten_levels():
    h = nested(10, value=1.0)
    mesh = amrstitch.Mesh(h)
    lo, hi = dual_box(h)
    c = (lo + hi) / 2
    cam = amrstitch.Camera.look_at(c + (-9, -13, -17), c, (0, 0, 1), 30, 24, 24)
    passes = list(amrstitch.render(mesh, cam, constant_tf(A), check_watertight=True))
    assert [p.levels for p in passes][-1] == tuple(range(10))
    for p in passes:
        assert p.stats["unchained_pixels"] == 0
    expect = 1 - (1 - A) ** chord_lengths(cam, lo, hi)
    np.testing.assert_allclose(passes[-1].image[..., 3], expect, atol=2e-6)


@pytest.mark.parametrize("name", amr_cases.CASES)
def test_mesh_cases_chained(name):
    """The lead's transition cases (L-shapes at ratios 2-4, mixed ratios, boxes touching
    by faces, edges and corners, boxes at the domain boundary, deep nesting)."""
    uniform = name != "boundary"  # there fine cells stick out of the level-0 dual box
    field = (lambda x, y, z: 0 * x + 1.0) if uniform else amr_cases.smooth_field
    h = amr_cases.case(name, field=field)
    mesh = amrstitch.Mesh(h)
    lo, hi = dual_box(h)
    counts = mesh.cell_counts()
    total = sum(v for k, v in counts.items() if k != "folded_cubes_split")
    for cname, cam in cameras(lo, hi, size=20).items():
        passes = list(amrstitch.render(mesh, cam, constant_tf(A), check_watertight=True))
        for p in passes:
            assert p.stats["unchained_pixels"] == 0, (name, cname, p.levels)
        # Regions, dual blocks and the other explicit cells are the complete mesh, once:
        # projected where they cover a pixel centre, unseen elsewhere.
        last = passes[-1].stats
        assert last["cells_projected"] + last["unseen_cells"] == total, (name, cname)
        if uniform:
            expect = 1 - (1 - A) ** chord_lengths(cam, lo, hi)
            np.testing.assert_allclose(passes[-1].image[..., 3], expect, atol=2e-6)
