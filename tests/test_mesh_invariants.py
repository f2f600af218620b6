"""The four invariants of DESIGN.md section 4 on generated hierarchies."""

import numpy as np
import pytest

import amrstitch

from amr_cases import CASES, case, dual_domain, linear_field, smooth_field


def random_points(h, n, seed=0):
    lo, hi = dual_domain(h)
    return np.random.default_rng(seed).uniform(lo, hi, (n, 3))


@pytest.mark.parametrize("name", CASES)
def test_linear_field_is_reproduced_everywhere(name):
    h = case(name)
    mesh = amrstitch.Mesh(h)
    p = random_points(h, 20000)
    exact = linear_field(p[:, 0], p[:, 1], p[:, 2])
    got = mesh.sample(p)
    assert not np.isnan(got).any()
    np.testing.assert_allclose(got, exact, rtol=1e-12, atol=1e-12 * np.abs(exact).max())


@pytest.mark.parametrize("name", CASES)
def test_random_points_lie_in_exactly_one_cell(name):
    h = case(name)
    mesh = amrstitch.Mesh(h)
    counts = mesh.containing_cells(random_points(h, 20000, seed=1))
    assert np.bincount(counts, minlength=3).tolist()[:3] == [0, 20000, 0]
    assert counts.max() == 1


@pytest.mark.parametrize("name", CASES)
def test_cells_tile_the_level0_dual_domain(name):
    h = case(name)
    mesh = amrstitch.Mesh(h)
    lo, hi = dual_domain(h)
    inside = np.prod(hi - lo)
    # Where fine boxes touch the domain boundary their cells reach a little beyond it.
    extra = 0.0
    boxes, dx0 = h.boxes, h.dx(0)[0]
    if name == "boundary":
        assert mesh.volume() > inside
        extra = mesh.volume() - inside
        assert extra < 6 * (hi - lo).max() ** 2 * dx0 / 2
    else:
        assert mesh.volume() == pytest.approx(inside, rel=1e-12)
    assert boxes(0).shape == (1, 2, 3)


@pytest.mark.parametrize("name", CASES)
def test_no_cell_is_inverted(name):
    mesh = amrstitch.Mesh(case(name))
    jmin, jmax = mesh.jacobian_range()
    assert jmin > 0
    assert np.isfinite(jmax)
    # Corners, edges and faces too: zero where a cube collapses, never negative.
    assert mesh.jacobian_range(boundary=True)[0] > -1e-12


@pytest.mark.parametrize("name", CASES)
def test_box_corners_are_tiled_exactly_once(name):
    """Convex corners of fine boxes are where collapsed cubes deform the most."""
    h = case(name)
    mesh = amrstitch.Mesh(h)
    rng = np.random.default_rng(4)
    lo_dom, hi_dom = dual_domain(h)
    pts = []
    for level in range(1, h.num_levels):
        dx = np.array(h.dx(level))
        for lo, hi in h.boxes(level):
            grid = np.meshgrid(*zip(lo, hi + 1, strict=True), indexing="ij")
            for corner in np.array(grid).reshape(3, -1).T:
                c = np.array(h.origin) + corner * dx
                pts.append(c + rng.uniform(-3, 3, (200, 3)) * dx)
    p = np.concatenate(pts)
    p = p[np.all((p > lo_dom) & (p < hi_dom), axis=1)]
    counts = mesh.containing_cells(p)
    assert len(p) > 500
    assert (counts == 1).all(), np.bincount(counts)


def test_folded_cubes_at_ratio_4_are_split():
    """At ratio >= 3 the plain collapsed cube at a convex box corner folds; we split it."""
    mesh = amrstitch.Mesh(case("lshape_r4"))
    assert mesh.cell_counts()["folded_cubes_split"] > 0
    assert amrstitch.Mesh(case("lshape_r2")).cell_counts()["folded_cubes_split"] == 0


@pytest.mark.parametrize("name", CASES)
def test_value_at_uncovered_cell_centres_equals_data(name):
    h = case(name, field=smooth_field)
    mesh = amrstitch.Mesh(h)
    for level in range(h.num_levels):
        dx = np.array(h.dx(level))
        for b, (lo, hi) in enumerate(h.boxes(level)):
            axes = [np.arange(lo[a], hi[a] + 1) for a in range(3)]
            idx = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
            data = np.asarray(h.data(level, b)).reshape(-1)
            if level + 1 < h.num_levels:
                # Cells covered by the next level are represented by the finer data.
                r = h.ratios[level]
                fine = h.boxes(level + 1)
                covered = np.zeros(len(idx), bool)
                for flo, fhi in fine:
                    covered |= np.all((idx * r >= flo) & (idx * r <= fhi), axis=1)
                idx, data = idx[~covered], data[~covered]
            centres = np.array(h.origin) + (idx + 0.5) * dx
            np.testing.assert_allclose(mesh.sample(centres), data, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("name", CASES)
def test_no_jump_along_lines_through_level_boundaries(name):
    """A jump would not shrink when the sampling gets denser; a continuous field does."""
    h = case(name, field=smooth_field)
    mesh = amrstitch.Mesh(h)
    lo, hi = dual_domain(h)
    rng = np.random.default_rng(2)
    starts = rng.uniform(lo, hi, (40, 3))
    ends = rng.uniform(lo, hi, (40, 3))

    def max_step(n):
        s = np.linspace(0, 1, n)
        pts = starts[:, None, :] + s[None, :, None] * (ends - starts)[:, None, :]
        v = mesh.sample(pts.reshape(-1, 3)).reshape(len(starts), n)
        return np.abs(np.diff(v, axis=1)).max()

    coarse, fine = max_step(2000), max_step(16000)
    assert fine < coarse / 4, (coarse, fine)


def test_two_then_four_counts_every_stitch_shape():
    mesh = amrstitch.Mesh(case("mixed_2_4"))
    counts = mesh.cell_counts()
    assert counts["dual_hexahedra"] > 0
    assert counts["pyramid"] > 0 and counts["prism"] > 0 and counts["hexahedron"] > 0
    assert set(counts) == {
        "dual_hexahedra",
        "hexahedron",
        "prism",
        "pyramid",
        "tetrahedron",
        "other",
        "folded_cubes_split",
    }


def test_max_level_drops_finer_levels():
    h = case("deep")
    full = amrstitch.Mesh(h)
    coarse = amrstitch.Mesh(h, max_level=0)
    assert coarse.max_level == 0
    assert coarse.cell_counts()["pyramid"] == 0
    assert full.max_level == h.num_levels - 1
    p = random_points(h, 2000, seed=3)
    np.testing.assert_allclose(coarse.sample(p), linear_field(*p.T), rtol=1e-12)
