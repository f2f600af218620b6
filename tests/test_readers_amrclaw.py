"""AMRClaw reader against the shared Clawpack 5.14 frames, and binary frames made from
them by the test (the shared data has ASCII output only)."""

import shutil

import numpy as np
import pytest

import amrstitch
from amrstitch import HierarchyError
from amrstitch.io.amrclaw import EULER_NAMES, read_amrclaw_grids, write_amrclaw

from test_readers_data import CLAW

LABELS = ["grid_number", "AMR_level", "mx", "my", "mz", "xlow", "ylow", "zlow", "dx", "dy", "dz"]


def parse_independently(path):
    """A plain line-by-line parse of fort.q: list of (level, n, lower, dx, (meqn, n) values)."""
    lines = [ln for ln in path.read_text().splitlines() if ln.strip()]
    out, i = [], 0
    while i < len(lines):
        head = [ln.split() for ln in lines[i : i + 11]]
        assert [h[1] for h in head] == LABELS
        lev, mx, my, mz = (int(h[0]) for h in head[1:5])
        lower = [float(h[0]) for h in head[5:8]]
        dx = [float(h[0]) for h in head[8:11]]
        i += 11
        rows = [[float(v) for v in ln.split()] for ln in lines[i : i + mx * my * mz]]
        i += mx * my * mz
        out.append((lev, (mx, my, mz), lower, dx, np.array(rows)))
    return out


@pytest.mark.parametrize(
    "frame,counts,time", [("0000", [1, 3, 6], 0.0), ("0003", [1, 8, 117], 1.5)]
)
def test_grid_counts_and_metadata(frame, counts, time):
    h = amrstitch.load(CLAW / f"fort.q{frame}")
    assert [h.num_boxes(lev) for lev in range(h.num_levels)] == counts
    assert h.time == time
    assert h.ratios == [2, 2]
    assert h.origin == (0.0, 0.0, 0.0)
    assert h.dx(0) == (0.1, 0.1, 0.1)
    assert h.domain(0) == ((0, 0, 0), (19, 19, 19))
    assert h.fields == EULER_NAMES and h.field == "density"
    assert h.source.endswith(f"fort.q{frame}")


def test_frame0_values_match_an_independent_parse():
    grids = parse_independently(CLAW / "fort.q0000")
    for comp, name in enumerate(EULER_NAMES):
        h = amrstitch.load(CLAW / "fort.t0000", field=name)
        count = [0, 0, 0]
        for lev, n, lower, dx, rows in grids:
            b = count[lev - 1]
            count[lev - 1] += 1
            lo, hi = h.boxes(lev - 1)[b]
            assert tuple(hi - lo + 1) == n
            np.testing.assert_allclose(h.origin + lo * np.array(h.dx(lev - 1)), lower, atol=1e-12)
            assert h.dx(lev - 1) == pytest.approx(dx, rel=1e-12)
            want = rows[:, comp].reshape(n, order="F")
            np.testing.assert_array_equal(h.data(lev - 1, b), want)


def test_frame3_small_grids_and_ranges():
    grids = parse_independently(CLAW / "fort.q0003")
    h = amrstitch.load(CLAW / "fort.q0003", field="energy")
    sizes = h.boxes(2)[:, 1] - h.boxes(2)[:, 0] + 1
    assert sizes.min() == 2  # level-3 grids as small as 2x2x2
    mins = sorted(rows[:, 4].min() for lev, *_, rows in grids if lev == 3)
    ours = sorted(h.data(2, b).min() for b in range(h.num_boxes(2)))
    assert mins == ours
    assert h.value_range == (
        min(r[:, 4].min() for *_, r in grids),
        max(r[:, 4].max() for *_, r in grids),
    )


def test_field_by_index_and_alias():
    a = amrstitch.load(CLAW / "fort.q0000", field="z_momentum")
    b = amrstitch.load(CLAW / "fort.q0000", field=3)
    c = amrstitch.load(CLAW / "fort.q0000", field="q3")
    for lev in range(3):
        for box in range(a.num_boxes(lev)):
            np.testing.assert_array_equal(a.data(lev, box), b.data(lev, box))
            np.testing.assert_array_equal(a.data(lev, box), c.data(lev, box))
    with pytest.raises(HierarchyError, match="no field 'pressure'"):
        amrstitch.load(CLAW / "fort.q0000", field="pressure")
    with pytest.raises(HierarchyError, match="field index 5 out of range"):
        amrstitch.load(CLAW / "fort.q0000", field=5)


def test_max_level():
    h = amrstitch.load(CLAW / "fort.q0003", max_level=1)
    assert h.num_levels == 2 and h.num_boxes(1) == 8
    full = amrstitch.load(CLAW / "fort.q0003")
    assert h.memory_bytes < full.memory_bytes
    np.testing.assert_array_equal(h.data(1, 4), full.data(1, 4))


def test_without_claw_and_amr_data(tmp_path):
    for name in ("fort.t0003", "fort.q0003"):
        shutil.copy(CLAW / name, tmp_path / name)
    a = amrstitch.load(tmp_path / "fort.q0003")  # ratios from dx, domain from level 1
    b = amrstitch.load(CLAW / "fort.q0003")
    assert a.ratios == b.ratios and a.domain(0) == b.domain(0) and a.origin == b.origin
    for lev in range(3):
        np.testing.assert_array_equal(a.boxes(lev), b.boxes(lev))


def test_amr_data_ratio_contradicting_dx(tmp_path):
    for name in ("fort.t0000", "fort.q0000", "claw.data"):
        shutil.copy(CLAW / name, tmp_path / name)
    text = (
        (CLAW / "amr.data")
        .read_text()
        .replace(
            "2 2                  =: refinement_ratios_x",
            "4 2                  =: refinement_ratios_x",
        )
    )
    text = text.replace(
        "2 2                  =: refinement_ratios_y", "4 2  =: refinement_ratios_y"
    )
    text = text.replace(
        "2 2                  =: refinement_ratios_z", "4 2  =: refinement_ratios_z"
    )
    (tmp_path / "amr.data").write_text(text)
    with pytest.raises(
        HierarchyError, match=r"level 1: cell size ratio .* not the integer ratio 4"
    ):
        amrstitch.load(tmp_path / "fort.q0000")


@pytest.fixture(scope="module")
def frame3_all():
    return read_amrclaw_grids(CLAW / "fort.q0003")


@pytest.mark.parametrize("fmt", ["binary64", "binary32"])
def test_binary_frames_agree_with_ascii(tmp_path, frame3_all, fmt):
    info, grids = frame3_all
    assert info.meqn == 5 and len(grids) == 126
    assert all(g.data.shape == (5, *g.n) for g in grids)
    for name in ("claw.data", "amr.data"):
        shutil.copy(CLAW / name, tmp_path / name)
    write_amrclaw(grids, tmp_path, 3, time=info.time, format=fmt, nghost=2, ghost_value=-7e30)
    assert (tmp_path / "fort.b0003").stat().st_size == sum(
        5 * np.prod(np.array(g.n) + 4) for g in grids
    ) * (8 if fmt == "binary64" else 4)
    for name in ("density", "energy", "y_momentum"):
        asc = amrstitch.load(CLAW / "fort.q0003", field=name)
        for path in (tmp_path / "fort.b0003", tmp_path / "fort.t0003"):
            binh = amrstitch.load(path, field=name)
            assert binh.time == 1.5 and binh.ratios == asc.ratios
            for lev in range(3):
                np.testing.assert_array_equal(binh.boxes(lev), asc.boxes(lev))
                for b in range(asc.num_boxes(lev)):
                    want = asc.data(lev, b)
                    if fmt == "binary32":
                        want = want.astype(np.float32).astype(np.float64)
                    np.testing.assert_array_equal(binh.data(lev, b), want)
            assert binh.value_range[0] > -1e30  # ghost cells were dropped


def test_binary_max_level_touches_only_needed_grids(tmp_path, frame3_all):
    info, grids = frame3_all
    write_amrclaw(grids, tmp_path, 3, time=info.time, format="binary64")
    h = amrstitch.load(tmp_path / "fort.b0003", field="energy", max_level=0)
    assert h.num_levels == 1 and h.num_cells == 20**3


def test_ascii_writer_round_trip(tmp_path, frame3_all):
    info, grids = frame3_all
    write_amrclaw(grids, tmp_path, 7, time=2.25, format="ascii")
    a = amrstitch.load(tmp_path / "fort.q0007", field="x_momentum")
    b = amrstitch.load(CLAW / "fort.q0003", field="x_momentum")
    assert a.time == 2.25
    for lev in range(3):
        for box in range(b.num_boxes(lev)):
            np.testing.assert_array_equal(a.data(lev, box), b.data(lev, box))


def test_fortran_exponent_without_e(tmp_path):
    # Fortran's E format drops the 'E' for 3-digit exponents: 0.1234-100
    for name in ("fort.t0000", "claw.data", "amr.data"):
        shutil.copy(CLAW / name, tmp_path / name)
    lines = (CLAW / "fort.q0000").read_text().split("\n")
    assert lines[10].split()[1] == "dz" and not lines[11].strip()
    row = lines[12].split()
    row[1] = "0.1000000000000000-100"  # x_momentum of cell (0, 0, 0)
    lines[12] = "    " + "    ".join(row)
    text = "\n".join(lines)
    (tmp_path / "fort.q0000").write_text(text)
    h = amrstitch.load(tmp_path / "fort.q0000", field="x_momentum")
    ref = amrstitch.load(CLAW / "fort.q0000", field="x_momentum")
    d, r = h.data(0, 0), ref.data(0, 0)
    assert d[0, 0, 0] == 1e-101 and r[0, 0, 0] == 0.0
    assert np.count_nonzero(d != r) == 1
