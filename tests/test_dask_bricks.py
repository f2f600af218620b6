"""Bricks without the renderer: the k-d split tiles the domain and balances cells, the
view order matches the order rays meet the bricks, each brick's ghost layer rebuilds
the whole mesh's cells inside the brick (its interpolant equals the whole one bit for
bit), the plotfile brick reader reads only what a region needs, and the over operator's
tree reduction equals the serial composite."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import amrstitch
from amrstitch.distributed.brick_reader import (
    crop_hierarchy,
    load_region,
    plotfile_layout,
    read_plotfile_region,
)
from amrstitch.distributed.bricks import DEFAULT_GHOST
from amrstitch.distributed.composite import over, over_all, reduce_tree
from amrstitch.distributed.kdtree import Brick, brick_cells, layout_of_hierarchy, split, view_order
from amrstitch.io.plotfile import read_header

from amr_cases import case
from shared_data import DATA

SHARED = ["amrex/plt2_F", "amrex/plt_eb_3d", "amrclaw/euler_3d_radial_r22/fort.q0003"]
GENERATED = ["touching", "mixed_2_4", "deep", "boundary", "lshape_r3"]
COUNTS = [2, 3, 4, 8]


def shell(n0: int = 16) -> amrstitch.Hierarchy:
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
    from generated import shell_hierarchy

    return shell_hierarchy(n0, 3)


def hierarchy(name: str) -> amrstitch.Hierarchy:
    if name == "shell":
        return shell()
    if "/" in name:
        return amrstitch.load(DATA / name)
    return case(name)


def _cells(b: Brick) -> set:
    r = [range(b.lo[a], b.hi[a] + 1) for a in range(3)]
    return {(i, j, k) for i in r[0] for j in r[1] for k in r[2]}


@pytest.mark.parametrize("count", [1, *COUNTS, 16])
def test_split_tiles_the_domain_and_balances_cells(count):
    layout = layout_of_hierarchy(shell())
    bricks, _ = split(layout, count)
    assert len(bricks) == count
    seen: set = set()
    for b in bricks:
        c = _cells(b)
        assert not (c & seen)  # disjoint
        seen |= c
    assert seen == _cells(Brick(*layout.domain))  # and they cover the domain
    per = np.array([brick_cells(layout, b) for b in bricks])
    assert per.sum() == layout.num_cells
    # Balanced to within a level-0 slab's worth of cells of the ideal share.
    assert per.max() <= 1.35 * layout.num_cells / count, per


def _ray_box(o, d, lo, hi):
    """Entry and exit t of rays (N, 3) through an axis-aligned box (slab method)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t0 = (np.asarray(lo) - o) / d
        t1 = (np.asarray(hi) - o) / d
    near = np.nanmax(np.minimum(t0, t1), axis=1)
    far = np.nanmin(np.maximum(t0, t1), axis=1)
    return near, far


@pytest.mark.parametrize("ortho", [False, True])
@pytest.mark.parametrize("eye", [(3.1, -2.2, 1.7), (0.5, 0.55, 0.45), (-1.5, 0.3, -2.0)])
def test_view_order_is_the_order_rays_meet_the_bricks(eye, ortho):
    h = shell()
    layout = layout_of_hierarchy(h)
    bricks, root = split(layout, 8)
    size = 24
    target = (0.5, 0.5, 0.5)
    if ortho:
        cam = amrstitch.Camera.orthographic(eye, target, (0, 0, 1), 2.5, size, size)
    else:
        inside = all(0 < v < 1 for v in eye)
        cam = amrstitch.Camera.look_at(eye, target, (0, 0, 1), 100 if inside else 30, size, size)
    rank = {b: i for i, b in enumerate(view_order(root, layout, cam))}
    assert sorted(rank) == list(range(8))
    rays = [cam.ray(x, y) for y in range(size) for x in range(size)]
    o = np.array([r[0] for r in rays])
    d = np.array([r[1] for r in rays])
    checked = 0
    boxes = [layout.world(b) for b in bricks]
    hits = np.array([_ray_box(o, d, lo, hi) for lo, hi in boxes])  # (bricks, 2, N)
    for n in range(len(rays)):
        met = [b for b in range(8) if hits[b, 1, n] > max(hits[b, 0, n], 0.0) + 1e-12]
        met.sort(key=lambda b: max(hits[b, 0, n], 0.0))
        assert [rank[b] for b in met] == sorted(rank[b] for b in met)
        checked += len(met) > 1
    assert checked > 20  # many rays cross several bricks


def _points_in(lo, hi, n, rng):
    """Random points in a box, plus points on and just off its faces."""
    lo, hi = np.asarray(lo), np.asarray(hi)
    p = lo + rng.random((n, 3)) * (hi - lo)
    face = p.copy()
    axis = rng.integers(0, 3, n)
    side = rng.integers(0, 2, n)
    face[np.arange(n), axis] = np.where(side, hi[axis], lo[axis])
    return np.concatenate([p, face])


@pytest.mark.parametrize("name", ["shell", *GENERATED, *SHARED])
def test_brick_mesh_equals_whole_mesh_inside_the_brick(name):
    h = hierarchy(name)
    whole = amrstitch.Mesh(h)
    layout = layout_of_hierarchy(h)
    rng = np.random.default_rng(7)
    for count in COUNTS:
        bricks, _ = split(layout, count)
        for b in bricks:
            part = crop_hierarchy(h, b.grown(DEFAULT_GHOST, Brick(*layout.domain)))
            pts = _points_in(*layout.world(b), 400, rng)
            want = whole.sample(pts)
            got = amrstitch.Mesh(part).sample(pts)
            np.testing.assert_array_equal(got, want, err_msg=f"{name} {count} bricks {b}")
            assert np.isfinite(want).sum() > 200  # most points are inside the mesh


def test_without_ghost_layer_the_brick_mesh_differs():
    """The check above can fail: a brick cut with no ghost layer lacks the cells that
    cross its faces."""
    h = hierarchy("touching")
    layout = layout_of_hierarchy(h)
    bricks, _ = split(layout, 2)
    pts = _points_in(*layout.world(bricks[0]), 400, np.random.default_rng(1))
    want = amrstitch.Mesh(h).sample(pts)
    got = amrstitch.Mesh(crop_hierarchy(h, bricks[0])).sample(pts)
    assert not np.array_equal(np.isnan(got), np.isnan(want))


def _same_hierarchy(a: amrstitch.Hierarchy, b: amrstitch.Hierarchy) -> None:
    assert a.num_levels == b.num_levels and a.origin == b.origin and a.dx(0) == b.dx(0)
    assert a.domain(0) == b.domain(0)
    for lev in range(a.num_levels):
        np.testing.assert_array_equal(a.boxes(lev), b.boxes(lev))
        for i in range(a.num_boxes(lev)):
            np.testing.assert_array_equal(a.data(lev, i), b.data(lev, i))


@pytest.mark.parametrize("source", ["amrex/plt2_F", "amrex/plt_eb_3d", "written"])
def test_plotfile_brick_reader_reads_only_its_region(source, tmp_path):
    if source == "written":  # many boxes over several files, float32 stored
        path = amrstitch.write_plotfile(shell(), tmp_path / "plt", dtype="<f4", boxes_per_file=7)
    else:
        path = DATA / source
    whole = amrstitch.load(path)
    header = read_header(path)
    layout = plotfile_layout(header)
    other = layout_of_hierarchy(whole)
    assert (layout.ratios, layout.domain, layout.origin, layout.dx0) == (
        other.ratios, other.domain, other.origin, other.dx0)  # fmt: skip
    for mine, theirs in zip(layout.boxes, other.boxes, strict=True):
        np.testing.assert_array_equal(mine, theirs)
    total = sum(whole.data(lev, b).size for lev in range(whole.num_levels)
                for b in range(whole.num_boxes(lev)))  # fmt: skip
    itemsize = 4 if source == "written" else 8
    for count in (2, 4):
        bricks, _ = split(layout, count)
        for b in bricks:
            region = b.grown(DEFAULT_GHOST, Brick(*layout.domain))
            part, nbytes = read_plotfile_region(path, region)
            _same_hierarchy(part, crop_hierarchy(whole, region))
            _same_hierarchy(load_region(path, region), part)
            assert nbytes < total * itemsize  # not the whole file's data
    # A small region reads little: one brick of 8 reads well under half the data.
    bricks, _ = split(layout, 8)
    _, nbytes = read_plotfile_region(path, bricks[0])
    assert nbytes < 0.5 * total * itemsize


def _premultiplied(rng, shape):
    a = rng.random((*shape, 1)).astype(np.float32) ** 2
    return np.concatenate([rng.random((*shape, 3)).astype(np.float32) * a, a], axis=-1)


def test_over_tree_equals_serial_front_to_back_composite():
    rng = np.random.default_rng(3)
    h = shell()
    layout = layout_of_hierarchy(h)
    bricks, root = split(layout, 8)
    cam = amrstitch.Camera.look_at((2.5, -1.9, 1.3), (0.5,) * 3, (0, 0, 1), 40, 9, 7)
    images = [_premultiplied(rng, (7, 9)) for _ in bricks]
    order = view_order(root, layout, cam)
    serial = over_all([images[i] for i in order])
    tree = reduce_tree(root, layout, cam, lambda i: images[i], over)
    np.testing.assert_allclose(tree, serial, rtol=0, atol=1e-6)
    wrong = over_all([images[i] for i in reversed(order)])
    assert np.abs(wrong - serial).max() > 1e-2  # the order matters, and is checked
    # over is the premultiplied formula: transparent front leaves the back unchanged.
    np.testing.assert_array_equal(over(np.zeros_like(images[0]), images[1]), images[1])
    with pytest.raises(ValueError, match="differ in shape"):
        over(images[0], images[1][:3])


def test_bad_brick_requests_are_clear_errors():
    h = hierarchy("touching")
    with pytest.raises(ValueError, match="too small for 9000 bricks"):
        split(layout_of_hierarchy(h), 9000)
    with pytest.raises(ValueError, match="must be >= 1"):
        split(layout_of_hierarchy(h), 0)
    from amrstitch.distributed import CameraSpec
    from amrstitch.distributed.bricks import render_bricked

    with pytest.raises(TypeError, match="give its file path"):
        render_bricked(h, CameraSpec(), bricks=2, workers=2)
