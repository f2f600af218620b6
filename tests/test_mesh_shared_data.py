"""The mesh invariants on real simulation output (AMRClaw and AMReX plotfiles)."""

import numpy as np
import pytest

import amrstitch

from amr_cases import dual_domain, linear_field
from test_readers_data import AMREX, CLAW

DATASETS = {
    "amrclaw_frame0": CLAW / "fort.q0000",
    "amrclaw_frame3": CLAW / "fort.q0003",
    "plt_eb_3d": AMREX / "plt_eb_3d",
    "plt2_F": AMREX / "plt2_F",
}


@pytest.fixture(scope="module", params=sorted(DATASETS))
def dataset(request):
    h = amrstitch.load(DATASETS[request.param])
    return request.param, h, amrstitch.Mesh(h)


def with_linear_data(h):
    """Same boxes, a field linear in x, y, z sampled at the cell centres."""
    boxes = []
    for level in range(h.num_levels):
        dx = np.array(h.dx(level))
        for lo, hi in h.boxes(level):
            axes = [h.origin[a] + (np.arange(lo[a], hi[a] + 1) + 0.5) * dx[a] for a in range(3)]
            boxes.append((level, lo, hi, linear_field(*np.meshgrid(*axes, indexing="ij"))))
    return amrstitch.Hierarchy.from_arrays(
        h.origin, h.dx(0), h.ratios, boxes, domain=h.domain(0), source=h.source
    )


def test_tiling_on_real_data(dataset):
    _, h, mesh = dataset
    lo, hi = dual_domain(h)
    p = np.random.default_rng(7).uniform(lo, hi, (20000, 3))
    assert (mesh.containing_cells(p) == 1).all()


def test_linear_field_on_real_grids(dataset):
    _, h, _ = dataset
    mesh = amrstitch.Mesh(with_linear_data(h))
    lo, hi = dual_domain(h)
    p = np.random.default_rng(8).uniform(lo, hi, (20000, 3))
    exact = linear_field(*p.T)
    np.testing.assert_allclose(mesh.sample(p), exact, rtol=1e-12, atol=1e-12 * abs(exact).max())


def test_no_inverted_cells_on_real_data(dataset):
    _, _, mesh = dataset
    assert mesh.jacobian_range()[0] > 0
    assert mesh.jacobian_range(boundary=True)[0] > -1e-12


def test_real_data_values_at_finest_cell_centres(dataset):
    _, h, mesh = dataset
    level = h.num_levels - 1
    dx = np.array(h.dx(level))
    for b, (lo, hi) in enumerate(h.boxes(level)[:8]):
        axes = [np.arange(lo[a], hi[a] + 1) for a in range(3)]
        idx = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        centres = np.array(h.origin) + (idx + 0.5) * dx
        data = np.asarray(h.data(level, b)).reshape(-1)
        # Exact up to the rounding of the centre coordinates.
        atol = 1e-12 * max(abs(h.value_range[0]), abs(h.value_range[1]))
        np.testing.assert_allclose(mesh.sample(centres), data, rtol=1e-12, atol=atol)


def test_frame3_mesh_is_smaller_than_its_data():
    h = amrstitch.load(DATASETS["amrclaw_frame3"])
    mesh = amrstitch.Mesh(h)
    counts = mesh.cell_counts()
    assert h.num_boxes(2) == 117
    assert counts["pyramid"] > 0 and counts["prism"] > 0 and counts["hexahedron"] > 0
    assert mesh.memory_bytes < h.num_cells * 8


def test_rebuilding_with_max_level_models_only_what_is_asked():
    h = amrstitch.load(DATASETS["amrclaw_frame3"])
    coarse = amrstitch.Mesh(h, max_level=0)
    full = amrstitch.Mesh(h)
    assert coarse.memory_bytes < full.memory_bytes / 10
    assert coarse.volume() == pytest.approx(np.prod(np.subtract(*dual_domain(h)[::-1])))


def test_stitch_corners_are_exact_cell_centres():
    """The renderer's watertightness needs corners computed exactly as cell centres."""
    h = amrstitch.load(DATASETS["amrclaw_frame3"])
    pos, info = amrstitch.Mesh(h)._explicit_cell_arrays()
    level, split = info[:, 0], info[:, 2].astype(bool)
    assert len(pos) > 1000 and not split.any()
    origin = np.array(h.origin)
    on_lattice = np.zeros(pos.shape[:2], bool)
    for m in range(h.num_levels):
        dx = np.array(h.dx(m))
        idx = np.round((pos - origin) / dx - 0.5)
        exact = np.all(origin + (idx + 0.5) * dx == pos, axis=2)
        # A corner is a cell of the cell's own level or of the level below it.
        on_lattice |= exact & ((level[:, None] == m) | (level[:, None] == m + 1))
    assert on_lattice.all()
    # Each cell has at least one corner on its own level (the cube it came from).
    own = np.zeros(len(pos), bool)
    for m in range(h.num_levels):
        dx = np.array(h.dx(m))
        idx = np.round((pos - origin) / dx - 0.5)
        own |= (level == m) & np.any(np.all(origin + (idx + 0.5) * dx == pos, axis=2), axis=1)
    assert own.all()
