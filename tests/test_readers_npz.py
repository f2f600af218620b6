"""The project's .npz format and the load() dispatcher."""

import shutil

import numpy as np
import pytest

import amrstitch
from amrstitch import HierarchyError
from amrstitch.io import detect_format

from test_readers_data import AMREX, CLAW


def same(a, b):
    assert a.num_levels == b.num_levels and a.ratios == b.ratios
    assert a.origin == b.origin and a.time == b.time and a.field == b.field
    assert a.fields == b.fields and a.domain(0) == b.domain(0)
    for lev in range(a.num_levels):
        assert a.dx(lev) == b.dx(lev)
        np.testing.assert_array_equal(a.boxes(lev), b.boxes(lev))
        for box in range(a.num_boxes(lev)):
            np.testing.assert_array_equal(a.data(lev, box), b.data(lev, box))


@pytest.mark.parametrize("compress", [False, True])
def test_npz_round_trip(tmp_path, compress):
    h = amrstitch.load(CLAW / "fort.q0003", field="energy")
    path = amrstitch.save_npz(h, tmp_path / "frame3.npz", compress=compress)
    g = amrstitch.load(path)
    same(g, h)
    assert g.source == str(path)
    two = amrstitch.load(path, max_level=1)
    assert two.num_levels == 2 and two.num_boxes(1) == 8
    assert amrstitch.load(path, field="energy").field == "energy"
    with pytest.raises(HierarchyError, match="no field 'density'; the file holds energy"):
        amrstitch.load(path, field="density")


def test_npz_keeps_nan_and_fields(tmp_path):
    data = np.arange(64.0).reshape(4, 4, 4)
    data[1, 2, 3] = np.nan
    h = amrstitch.Hierarchy.from_arrays(
        (1, 2, 3),
        (0.5, 0.25, 1.0),
        [],
        [(0, (0, 0, 0), (3, 3, 3), data)],
        field="rho",
        fields=["rho", "p"],
        time=4.5,
        domain=((0, 0, 0), (7, 7, 7)),
    )
    g = amrstitch.load(amrstitch.save_npz(h, tmp_path / "x.npz"))
    same(g, h)
    assert np.isnan(g.data(0, 0)[1, 2, 3])


def test_npz_file_is_plain_numpy(tmp_path):
    h = amrstitch.load(AMREX / "plt_eb_3d", field="density")
    path = amrstitch.save_npz(h, tmp_path / "eb.npz")
    with np.load(path, allow_pickle=False) as z:
        assert str(z["format"]) == "amrstitch-hierarchy" and int(z["version"]) == 1
        assert z["boxes"].shape == (2, 2, 3) and list(z["levels"]) == [0, 1]
        b = 1
        lo, hi = z["boxes"][b]
        block = z["values"][z["offsets"][b] : z["offsets"][b + 1]]
        np.testing.assert_array_equal(block.reshape(hi - lo + 1, order="F"), h.data(1, 0))


def test_detect_format(tmp_path):
    assert detect_format(AMREX / "plt2_F") == "plotfile"
    assert detect_format(AMREX / "plt2_F" / "Header") == "plotfile"
    assert detect_format(CLAW / "fort.t0000") == "amrclaw"
    assert detect_format(CLAW / "fort.q0003") == "amrclaw"
    npz = amrstitch.save_npz(amrstitch.load(CLAW / "fort.q0000"), tmp_path / "a.npz")
    assert detect_format(npz) == "npz"
    shutil.copy(npz, tmp_path / "noext")
    assert detect_format(tmp_path / "noext") == "npz"
    with pytest.raises(HierarchyError, match="no such file"):
        amrstitch.load(tmp_path / "missing")
    (tmp_path / "notes.txt").write_text("hello")
    with pytest.raises(HierarchyError, match=r"notes\.txt: unknown format"):
        amrstitch.load(tmp_path / "notes.txt")
    with pytest.raises(HierarchyError, match="folder without a plotfile Header"):
        amrstitch.load(tmp_path)
    with pytest.raises(HierarchyError, match="max_level -1 is negative"):
        amrstitch.load(npz, max_level=-1)


def test_describe_reads_headers_only(tmp_path):
    from amrstitch.io import describe

    d = describe(AMREX / "plt2_F")
    assert d["format"] == "plotfile" and d["fields"] == ["x_velocity", "density", "temp"]
    assert d["boxes_per_level"] == [1, 8, 64] and d["ratios"] == [2, 2]
    c = describe(CLAW / "fort.t0003")
    assert c["format"] == "amrclaw" and c["time"] == 1.5
    assert c["boxes_per_level"] == [1, 8, 117] and c["fields"][0] == "density"
    h = amrstitch.load(CLAW / "fort.q0000", field="energy")
    n = describe(amrstitch.save_npz(h, tmp_path / "e.npz"))
    assert n["format"] == "npz" and n["boxes_per_level"] == [1, 3, 6]
    assert n["fields"] == c["fields"]
