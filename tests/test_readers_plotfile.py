"""AMReX plotfile reader and writer, against the shared real plotfiles and yt 4.4."""

import re
import shutil
from pathlib import Path

import numpy as np
import pytest
import yt

import amrstitch
from amrstitch import HierarchyError
from amrstitch.io.plotfile import read_header

from test_readers_data import DATA

PLOTFILES = {
    "plt_eb_3d": (["volFrac", "density"], [1, 1], [2]),
    "plt2_F": (["x_velocity", "density", "temp"], [1, 8, 64], [2, 2]),
}
yt.set_log_level(50)


def stored_cell_h(path):
    """Boxes and stored per-box minima/maxima of a Cell_H, parsed independently."""
    text = Path(path).read_text()
    boxes = [
        [[int(v) for v in m[0:3]], [int(v) for v in m[3:6]]]
        for m in re.findall(r"\(\((\d+),(\d+),(\d+)\) \((\d+),(\d+),(\d+)\) \(0,0,0\)\)", text)
    ]
    blocks = re.findall(r"\n(\d+),(\d+)\n((?:[^\n]+\n?)+)", text)
    tables = []
    for n, nc, body in blocks:
        vals = [float(v) for v in body.replace(",", " ").split()]
        tables.append(np.array(vals).reshape(int(n), int(nc)))
    return np.array(boxes), tables[0], tables[1]


def header_numbers(folder):
    lines = (folder / "Header").read_text().splitlines()
    nv = int(lines[1])
    prob_lo = [float(v) for v in lines[nv + 5].split()]
    time = float(lines[nv + 3])
    return prob_lo, time


@pytest.mark.parametrize("name", sorted(PLOTFILES))
def test_shared_plotfile_matches_stored_minmax(name):
    folder = DATA / "amrex" / name
    fields, nboxes, ratios = PLOTFILES[name]
    prob_lo, time = header_numbers(folder)
    for comp, field in enumerate(fields):
        h = amrstitch.load(folder, field=field)
        assert h.field == field and h.fields == fields
        assert h.ratios == ratios
        assert h.time == time
        assert h.origin == tuple(prob_lo)
        assert [h.num_boxes(lev) for lev in range(h.num_levels)] == nboxes
        for lev in range(h.num_levels):
            boxes, mins, maxs = stored_cell_h(folder / f"Level_{lev}" / "Cell_H")
            np.testing.assert_array_equal(h.boxes(lev), boxes)
            for b in range(len(boxes)):
                d = h.data(lev, b)
                assert d.min() == mins[b, comp], (lev, b, field)
                assert d.max() == maxs[b, comp], (lev, b, field)


def test_header_path_and_index_field():
    folder = DATA / "amrex" / "plt2_F"
    a = amrstitch.load(folder / "Header", field=2)
    b = amrstitch.load(folder, field="temp")
    assert a.field == "temp"
    np.testing.assert_array_equal(a.data(2, 5), b.data(2, 5))
    assert amrstitch.load(folder).field == "x_velocity"  # default: first field


def test_unknown_field_lists_the_fields():
    with pytest.raises(HierarchyError, match="no field 'pressure'.*volFrac, density"):
        amrstitch.load(DATA / "amrex" / "plt_eb_3d", field="pressure")


def test_max_level_reads_no_finer_data(tmp_path):
    copy = tmp_path / "plt2_F"
    shutil.copytree(DATA / "amrex" / "plt2_F", copy)
    full = amrstitch.load(copy, field="density")
    shutil.rmtree(copy / "Level_2")  # not even opened with max_level=1
    h = amrstitch.load(copy, field="density", max_level=1)
    assert h.num_levels == 2
    assert h.num_cells == 8**3 + 8 * 8**3
    assert h.memory_bytes < full.memory_bytes
    np.testing.assert_array_equal(h.data(1, 3), full.data(1, 3))
    assert amrstitch.load(copy, max_level=0).num_levels == 1


def random_hierarchy_boxes(rng):
    """Three levels, ratios 2 then 4, several boxes per level, two fields."""
    boxes = []

    def add(level, lo, hi):
        shape = tuple(b - a + 1 for a, b in zip(lo, hi, strict=True))
        boxes.append((level, lo, hi, {"rho": rng.random(shape), "p": rng.normal(size=shape)}))

    add(0, (0, 0, 0), (7, 7, 3))
    add(0, (8, 0, 0), (11, 7, 3))
    add(1, (2, 2, 2), (9, 9, 5))
    add(1, (10, 2, 2), (19, 7, 5))
    add(2, (16, 16, 12), (31, 23, 19))
    add(2, (32, 16, 12), (39, 27, 19))
    return boxes


@pytest.mark.parametrize("dtype", ["<f8", ">f8", "<f4", ">f4"])
@pytest.mark.parametrize("per_file", [None, 1, 2])
def test_writer_round_trip(tmp_path, dtype, per_file):
    boxes = random_hierarchy_boxes(np.random.default_rng(3))
    path = amrstitch.write_plotfile(
        boxes,
        tmp_path / "plt",
        origin=(-1.0, 0.5, 2.0),
        dx0=(0.25, 0.25, 0.5),
        ratios=[2, 4, 2],  # longer than needed, like real AMReX headers
        time=1.25,
        dtype=dtype,
        boxes_per_file=per_file,
    )
    files = sorted(p.name for p in (path / "Level_2").iterdir())
    assert len(files) == 1 + (1 if per_file is None else -(-2 // per_file))
    for comp, field in enumerate(("rho", "p")):
        h = amrstitch.load(path, field=field)
        assert h.fields == ["rho", "p"] and h.time == 1.25
        assert h.origin == (-1.0, 0.5, 2.0) and h.ratios == [2, 4]
        assert h.dx(2) == (0.25 / 8, 0.25 / 8, 0.5 / 8)
        count = [0, 0, 0]
        for level, lo, hi, arrays in boxes:
            b = count[level]
            count[level] += 1
            assert tuple(h.boxes(level)[b, 0]) == lo and tuple(h.boxes(level)[b, 1]) == hi
            want = arrays[field].astype(np.dtype(dtype)).astype(np.float64)
            np.testing.assert_array_equal(h.data(level, b), want)
        # the stored min/max equal the data as stored, as in AMReX files
        lev = read_header(path).levels[2]
        np.testing.assert_array_equal(lev.mins[:, comp], [h.data(2, b).min() for b in range(2)])


def test_write_hierarchy_round_trip(tmp_path):
    h = amrstitch.load(DATA / "amrex" / "plt2_F", field="temp")
    path = amrstitch.write_plotfile(h, tmp_path / "copy")
    g = amrstitch.load(path)
    assert g.field == "temp" and g.fields == ["temp"] and g.time == h.time
    assert g.ratios == h.ratios and g.origin == h.origin and g.dx(2) == h.dx(2)
    for lev in range(h.num_levels):
        np.testing.assert_array_equal(g.boxes(lev), h.boxes(lev))
        for b in range(h.num_boxes(lev)):
            np.testing.assert_array_equal(g.data(lev, b), h.data(lev, b))


def test_ghost_cells_are_cut(tmp_path):
    data = np.random.default_rng(0).random((10, 10, 10))
    path = amrstitch.write_plotfile([(0, (0, 0, 0), (9, 9, 9), data)], tmp_path / "g")
    cell_h = path / "Level_0" / "Cell_H"
    text = cell_h.read_text().splitlines()
    text[3] = "1"  # nghost: the FAB holds one ghost layer around the valid box
    text[5] = "((1,1,1) (8,8,8) (0,0,0))"
    cell_h.write_text("\n".join(text[:10]) + "\n")  # drop min/max (optional in VisMF)
    h = amrstitch.load(path)
    np.testing.assert_array_equal(h.boxes(0), [[[1, 1, 1], [8, 8, 8]]])
    np.testing.assert_array_equal(h.data(0, 0), data[1:9, 1:9, 1:9])


def test_world_coordinates_follow_prob_lo():
    h = amrstitch.load(DATA / "amrex" / "plt_eb_3d")
    # Header: prob_lo (-0.02, 0, 0), dx0 0.00125, level-1 box x 0..63 -> [-0.02, 0.02]
    assert h.origin == (-0.02, 0.0, 0.0)
    assert h.dx(0) == (0.00125,) * 3
    hi = h.boxes(1)[0, 1]
    right = h.origin[0] + (hi[0] + 1) * h.dx(1)[0]
    assert abs(right - 0.02) < 1e-15


# ----------------------------------------------------------------------------- yt


def compare_with_yt(path, h, field):
    ds = yt.load(str(path))
    grids = ds.index.grids
    assert len(grids) == sum(h.num_boxes(lev) for lev in range(h.num_levels))
    origin = np.array(h.origin)
    seen = set()
    for g in grids:
        lev = int(g.Level)
        dx = np.array(h.dx(lev))
        lo = np.rint((g.LeftEdge.d - origin) / dx).astype(int)
        boxes = h.boxes(lev)
        match = np.flatnonzero(np.all(boxes[:, 0] == lo, axis=1))
        assert match.size == 1, (lev, lo)
        b = int(match[0])
        seen.add((lev, b))
        np.testing.assert_allclose(g.LeftEdge.d, origin + boxes[b, 0] * dx, rtol=0, atol=1e-12)
        np.testing.assert_allclose(
            g.RightEdge.d, origin + (boxes[b, 1] + 1) * dx, rtol=0, atol=1e-12
        )
        np.testing.assert_array_equal(g[("boxlib", field)].d, h.data(lev, b))
    assert len(seen) == len(grids)


@pytest.mark.parametrize("name", sorted(PLOTFILES))
def test_shared_plotfiles_agree_with_yt(name):
    folder = DATA / "amrex" / name
    for field in PLOTFILES[name][0]:
        compare_with_yt(folder, amrstitch.load(folder, field=field), field)


def test_written_plotfile_opens_in_yt(tmp_path):
    boxes = random_hierarchy_boxes(np.random.default_rng(11))
    path = amrstitch.write_plotfile(
        boxes, tmp_path / "plt_written", origin=(0.5, -2.0, 1.0), dx0=0.125, ratios=[2, 4]
    )
    ds = yt.load(str(path))
    assert sorted(f for _, f in ds.field_list) == ["p", "rho"]
    np.testing.assert_allclose(ds.domain_left_edge.d, [0.5, -2.0, 1.0])
    np.testing.assert_allclose(ds.domain_right_edge.d, [0.5 + 1.5, -2.0 + 1.0, 1.0 + 0.5])
    for field in ("rho", "p"):
        compare_with_yt(path, amrstitch.load(path, field=field), field)
    # and the values yt sees are the ones handed to the writer
    g = next(
        g
        for g in ds.index.grids
        if g.Level == 2 and abs(g.LeftEdge.d[0] - (0.5 + 32 * 0.125 / 8)) < 1e-12
    )
    np.testing.assert_array_equal(g[("boxlib", "rho")].d, boxes[5][3]["rho"])


def test_written_big_endian_float32_opens_in_yt(tmp_path):
    boxes = random_hierarchy_boxes(np.random.default_rng(5))
    path = amrstitch.write_plotfile(boxes, tmp_path / "plt_be", ratios=[2, 4], dtype=">f4")
    compare_with_yt(path, amrstitch.load(path, field="p"), "p")


def test_ratio_line_longer_than_needed(tmp_path):
    boxes = random_hierarchy_boxes(np.random.default_rng(8))
    path = amrstitch.write_plotfile(boxes, tmp_path / "plt", ratios=[2, 4])
    lines = (path / "Header").read_text().split("\n")
    assert lines[9] == "2 4"
    lines[9] = "2 4 2 8 16"
    (path / "Header").write_text("\n".join(lines))
    h = amrstitch.load(path, field="p")
    assert h.ratios == [2, 4]
    lines[9] = "2"
    (path / "Header").write_text("\n".join(lines))
    with pytest.raises(HierarchyError, match=r"Header: line 10: 1 refinement ratios for 3 levels"):
        amrstitch.load(path)
