"""float32 value storage (Hierarchy dtype "float32", amrstitch.load(..., dtype=...)).

The claim: the core reads every stored value as a double, so a float32 hierarchy renders
exactly what a float64 hierarchy of the float32-rounded values renders. The reference
side of each comparison is built independently of the float32 path: numpy rounds the
values (astype(float32)) and the float64 storage holds them, the path every oracle test
checks. On top of that, the float32 images meet the oracle (tests/oracle.py) like the
float64 ones, and the loss against float64 storage is measured on real data.
"""

from __future__ import annotations

import numpy as np
import oracle
import pytest
from oracle_cases import FLOAT32, RAMP, View, camera, frame, oracle_step, tolerance
from oracle_cases import hierarchy as case_hierarchy
from oracle_cases import transfer as view_transfer

import amrstitch
from amrstitch.io import read_plotfile, save_npz, write_plotfile

from amr_cases import CASES
from shared_data import DATA

FRAME3 = "amrclaw/euler_3d_radial_r22/fort.q0003"


def _rebuild(h: amrstitch.Hierarchy, dtype: str = "float64", values=None) -> amrstitch.Hierarchy:
    """The same boxes with each box's values passed through `values`, stored as dtype."""
    boxes = []
    for lev in range(h.num_levels):
        for b, (lo, hi) in enumerate(np.asarray(h.boxes(lev))):
            data = np.asarray(h.data(lev, b))
            boxes.append((lev, tuple(lo), tuple(hi), values(data) if values else data))
    return amrstitch.Hierarchy.from_arrays(
        h.origin, h.dx(0), h.ratios, boxes, domain=h.domain(0), source=h.source, dtype=dtype
    )


def _rounded(data: np.ndarray) -> np.ndarray:
    return data.astype(np.float32).astype(np.float64)


def _passes(h: amrstitch.Hierarchy, v: View, **kw) -> list[amrstitch.RenderPass]:
    lo, hi = h.value_range
    tf = amrstitch.TransferFunction(np.array(RAMP), lo, hi, unit=frame(h)[1] / 8)
    return list(amrstitch.render(amrstitch.Mesh(h), camera(v), tf, **kw))


def _stats(p: amrstitch.RenderPass) -> tuple:
    keys = ("segments", "cell_crossings", "shaded_crossings", "unchained_pixels")
    return tuple(p.stats.get(k) for k in keys)


@pytest.mark.parametrize("name", CASES)
def test_float32_storage_renders_the_rounded_values_bit_for_bit(name):
    h = case_hierarchy(name)
    h32 = _rebuild(h, "float32")
    ref = _rebuild(h, "float64", _rounded)
    assert h32.dtype == "float32" and ref.dtype == "float64"
    v = View(name, size=32)
    # Every pass, with the chain check (every cell, none culled) and without it.
    for kw in (dict(check_watertight=True), dict(samples_per_cell=3, order="bottom-up")):
        got, want = _passes(h32, v, **kw), _passes(ref, v, **kw)
        assert len(got) == len(want) == h.num_levels
        for g, w in zip(got, want, strict=True):
            np.testing.assert_array_equal(g.image, w.image)
            assert _stats(g) == _stats(w)
        if kw.get("check_watertight"):
            assert got[-1].stats["unchained_pixels"] == 0


def test_float32_storage_matches_the_oracle():
    """The oracle integrates the float32 hierarchy's own interpolant (Mesh.sample)."""
    v = View("mixed_2_4")
    h32 = _rebuild(case_hierarchy(v.data), "float32")
    ref = oracle.render(oracle.mesh_scene(h32), camera(v), view_transfer(v), oracle_step(v))
    (got,) = list(
        amrstitch.render(
            amrstitch.Mesh(h32), camera(v), view_transfer(v), samples_per_cell=v.samples,
            mapping=v.mapping, progressive=False,
        )
    )  # fmt: skip
    diff = float(np.abs(got.image - ref.image).max())
    assert diff <= 4 * float(ref.error.max()) + FLOAT32, diff
    assert diff <= tolerance(v)


def test_mesh_sample_reads_the_stored_floats():
    h = case_hierarchy("mixed_2_4")
    m32 = amrstitch.Mesh(_rebuild(h, "float32"))
    m_ref = amrstitch.Mesh(_rebuild(h, "float64", _rounded))
    lo, hi = oracle.extent(h)
    p = np.random.default_rng(3).uniform(lo, hi, size=(2000, 3))
    np.testing.assert_array_equal(m32.sample(p), m_ref.sample(p))
    # At level-0 cell centres away from finer levels the sample is the stored value.
    d = np.asarray(h.dx(0))
    centre = np.asarray(h.origin) + (np.array([1, 1, 1]) + 0.5) * d
    stored = _rebuild(h, "float32").data(0, 0)[1, 1, 1]
    assert stored.dtype == np.float32
    original = float(h.data(0, 0)[1, 1, 1])
    assert abs(float(stored) - original) > 1e-9  # rounding shows at this point
    assert abs(m32.sample(centre[None])[0] - float(stored)) < 1e-15


def test_float32_storage_halves_the_values_memory():
    h = case_hierarchy("mixed_2_4")
    h32 = _rebuild(h, "float32")
    assert h.memory_bytes - h32.memory_bytes == 4 * h.num_cells
    assert h32.num_cells == h.num_cells
    lo32, hi32 = h32.value_range
    assert (lo32, hi32) == tuple(float(np.float32(x)) for x in h.value_range)
    # The dual blocks gather their corner values in the hierarchy's storage too (the
    # touching boxes have dual blocks, mixed_2_4 has none).
    t = case_hierarchy("touching")
    m64, m32 = amrstitch.Mesh(t), amrstitch.Mesh(_rebuild(t, "float32"))
    assert m32.dual_block_bytes < m64.dual_block_bytes


def test_values_beyond_float32_range_name_the_box():
    h = case_hierarchy("lshape_r2")
    boxes = []
    for lev in range(h.num_levels):
        for b, (lo, hi) in enumerate(np.asarray(h.boxes(lev))):
            data = np.array(h.data(lev, b))
            if (lev, b) == (1, 1):
                data[0, 0, 0] = 1e39
            boxes.append((lev, tuple(lo), tuple(hi), data))
    args = (h.origin, h.dx(0), h.ratios, boxes)
    with pytest.raises(amrstitch.HierarchyError, match=r"level 1 box 1 .*1e\+39.*float32"):
        amrstitch.Hierarchy.from_arrays(*args, source="big.npz", dtype="float32")
    assert amrstitch.Hierarchy.from_arrays(*args).value_range[1] == 1e39  # float64 keeps it


def test_float32_storage_keeps_nan_and_refuses_infinities():
    a = np.ones((4, 4, 4), np.float32)
    a[1, 2, 3] = np.nan
    h = amrstitch.Hierarchy.from_arrays((0, 0, 0), 1.0, [], [(0, (0, 0, 0), (3, 3, 3), a)],
                                        dtype="float32")  # fmt: skip
    assert np.isnan(h.data(0, 0)[1, 2, 3]) and h.value_range == (1.0, 1.0)
    a[1, 2, 3] = np.inf
    with pytest.raises(amrstitch.HierarchyError, match="level 0 box 0.*infinite"):
        amrstitch.Hierarchy.from_arrays((0, 0, 0), 1.0, [], [(0, (0, 0, 0), (3, 3, 3), a)],
                                        dtype="float32")  # fmt: skip


@pytest.mark.parametrize("dtype", ["float16", "int32", "f8x", "double precision"])
def test_other_storages_are_refused(dtype, tmp_path):
    a = np.ones((2, 2, 2))
    with pytest.raises(amrstitch.HierarchyError, match="not a value storage"):
        amrstitch.Hierarchy.from_arrays((0, 0, 0), 1.0, [], [(0, (0, 0, 0), (1, 1, 1), a)],
                                        dtype=dtype)  # fmt: skip
    h = amrstitch.Hierarchy.from_arrays((0, 0, 0), 1.0, [], [(0, (0, 0, 0), (1, 1, 1), a)])
    save_npz(h, tmp_path / "h.npz")
    with pytest.raises(amrstitch.HierarchyError, match=r"h\.npz.*not a value storage"):
        amrstitch.load(tmp_path / "h.npz", dtype=dtype)


def test_a_float32_plotfile_loads_exactly(tmp_path):
    """A float32 file stored as float32 loses nothing: same values, same image as float64
    storage of the same file, bit for bit."""
    h = case_hierarchy("mixed_2_4")
    path = write_plotfile(h, tmp_path / "plt_f4", dtype="<f4")
    h64 = read_plotfile(path)
    h32 = amrstitch.load(path, dtype="float32")
    assert (h64.dtype, h32.dtype) == ("float64", "float32")
    for lev in range(h.num_levels):
        for b in range(h.num_boxes(lev)):
            d32 = h32.data(lev, b)
            assert d32.dtype == np.float32
            np.testing.assert_array_equal(d32, np.asarray(h.data(lev, b)).astype(np.float32))
            np.testing.assert_array_equal(h64.data(lev, b), d32.astype(np.float64))
    v = View("mixed_2_4", size=32)
    for g, w in zip(_passes(h32, v), _passes(h64, v), strict=True):
        np.testing.assert_array_equal(g.image, w.image)


def test_npz_keeps_the_storage(tmp_path):
    h32 = _rebuild(case_hierarchy("lshape_r3"), "float32")
    path = save_npz(h32, tmp_path / "h.npz")
    with np.load(path) as z:
        assert z["values"].dtype == np.float32
    again = amrstitch.load(path, dtype="float32")
    as64 = amrstitch.load(path)
    assert (again.dtype, as64.dtype) == ("float32", "float64")
    for b in range(h32.num_boxes(1)):
        np.testing.assert_array_equal(again.data(1, b), h32.data(1, b))
        np.testing.assert_array_equal(as64.data(1, b), h32.data(1, b).astype(np.float64))


@pytest.mark.parametrize("path", [FRAME3, "amrex/plt2_F"])
def test_shared_data_float32_against_float64(path):
    """Real data: float32 storage renders the rounded values bit for bit, and differs
    from float64 storage by little. The bound is loose on purpose; the measured loss is
    what bench/bench_float32.py reports."""
    full = DATA / path
    h64 = amrstitch.load(full)
    h32 = amrstitch.load(full, dtype="float32")
    v = View(path, size=48)
    got, want = _passes(h32, v)[-1], _passes(_rebuild(h64, "float64", _rounded), v)[-1]
    np.testing.assert_array_equal(got.image, want.image)
    exact = _passes(h64, v)[-1]
    loss = float(np.abs(got.image - exact.image).max())
    assert loss < 1e-4, loss


def _many_boxes(n0: int = 64, side: int = 16) -> amrstitch.Hierarchy:
    """One level of (n0 / side)^3 boxes, float64 values."""
    rng = np.random.default_rng(5)
    boxes = []
    for lo in np.ndindex(*(n0 // side,) * 3):
        lo = tuple(side * v for v in lo)
        hi = tuple(v + side - 1 for v in lo)
        boxes.append((0, lo, hi, rng.random((side,) * 3)))
    return amrstitch.Hierarchy.from_arrays((0, 0, 0), 1.0 / n0, [], boxes)


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_plotfile_boxes_are_read_as_they_are_stored(tmp_path, dtype):
    """The reader hands the core one box at a time (a generator), so the arrays it
    allocates at once stay far below the data's size, and the values are allocated
    once for the header's cell count (no growth, no spare capacity)."""
    import tracemalloc

    h = _many_boxes()
    path = write_plotfile(h, tmp_path / "plt", dtype="<f8")
    data_bytes = 8 * h.num_cells  # 2.1 MB in 64 boxes of 32 kB
    tracemalloc.start()
    try:
        loaded = amrstitch.load(path, dtype=dtype)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert loaded.num_cells == h.num_cells
    assert peak < data_bytes / 4, (peak, data_bytes)
    other = amrstitch.load(path, dtype="float32" if dtype == "float64" else "float64")
    assert abs(loaded.memory_bytes - other.memory_bytes) == 4 * h.num_cells


def test_boxes_from_a_generator_and_any_cells_hint():
    """from_arrays takes any iterable of boxes; the cells hint only sizes the storage, so
    a wrong one changes nothing but the allocation; a generator that fails midway gives
    its own error, and a bad item is named."""
    h = _many_boxes(16, 8)
    items = [(0, tuple(lo), tuple(hi), h.data(0, b)) for b, (lo, hi) in enumerate(h.boxes(0))]
    args = ((0, 0, 0), h.dx(0), [])
    for dtype in ("float64", "float32"):
        want = amrstitch.Hierarchy.from_arrays(*args, items, dtype=dtype)
        for cells in (None, 0, -5, 1, h.num_cells, 10 * h.num_cells):
            got = amrstitch.Hierarchy.from_arrays(*args, iter(items), dtype=dtype, cells=cells)
            assert got.num_cells == want.num_cells and got.dtype == dtype
            for b in range(len(items)):
                np.testing.assert_array_equal(got.data(0, b), want.data(0, b))

    def failing():
        yield items[0]
        raise amrstitch.HierarchyError("gen.npz: level 0 box 1: truncated")

    with pytest.raises(amrstitch.HierarchyError, match="box 1: truncated"):
        amrstitch.Hierarchy.from_arrays(*args, failing())
    with pytest.raises(amrstitch.HierarchyError, match="each box is"):
        amrstitch.Hierarchy.from_arrays(*args, (x for x in [items[0], "not a box"]))


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_binary_amrclaw_grids_are_read_as_they_are_stored(tmp_path, dtype):
    """A binary AMRClaw frame's grids are read from the memory map as the core copies
    them (126 grids of frame 3, at most 8000 cells each): the arrays alive at once stay
    far below the data's size, and the values equal the eager reader's."""
    import tracemalloc

    from amrstitch.io import read_amrclaw, read_amrclaw_grids, write_amrclaw

    info, grids = read_amrclaw_grids(DATA / FRAME3, comp=None)
    write_amrclaw(grids, tmp_path, 3, time=info.time, format="binary64")
    tracemalloc.start()
    try:
        h = read_amrclaw(tmp_path / "fort.q0003", dtype=dtype)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    data_bytes = 8 * h.num_cells  # 2.0 MB
    assert peak < data_bytes / 4, (peak, data_bytes)
    assert h.dtype == dtype
    _, eager = read_amrclaw_grids(tmp_path / "fort.q0003", comp=0)
    for b, g in enumerate(g for g in eager if g.level == 2):
        np.testing.assert_array_equal(h.data(1, b), g.data.astype(dtype))
