"""A corpus of corrupted inputs, made here in tmp_path from good files: each must give
a HierarchyError with a clear message naming the file, quickly, without allocating
what the file merely claims (peak traced memory is bounded)."""

import io
import re
import shutil
import time
import tracemalloc
import zipfile

import numpy as np
import pytest

import amrstitch
from amrstitch import HierarchyError
from amrstitch.io.amrclaw import ClawGrid, write_amrclaw

MAX_PEAK = 32 << 20  # bytes: far below any claimed size in the corpus


def expect_error(path, patterns, load_path=None):
    target = load_path or path
    tracemalloc.start()
    # CPU seconds, not wall time: a loaded machine stretches wall time, not the work; a
    # reader that spins on bad input still runs past the bound.
    t0 = time.process_time()
    try:
        with pytest.raises(HierarchyError) as err:
            amrstitch.load(target)
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    msg = str(err.value)
    assert time.process_time() - t0 < 10
    assert peak < MAX_PEAK, f"peak {peak} bytes for {msg}"
    for p in patterns:
        assert re.search(p, msg), f"{p!r} not in {msg!r}"
    return msg


# ------------------------------------------------------------------------ plotfiles


def good_plotfile(tmp_path):
    rng = np.random.default_rng(1)
    boxes = [
        (0, (0, 0, 0), (7, 7, 7), {"a": rng.random((8, 8, 8)), "b": rng.random((8, 8, 8))}),
        (1, (4, 4, 4), (7, 11, 11), {"a": rng.random((4, 8, 8)), "b": rng.random((4, 8, 8))}),
        (1, (8, 4, 4), (11, 11, 11), {"a": rng.random((4, 8, 8)), "b": rng.random((4, 8, 8))}),
    ]
    return amrstitch.write_plotfile(boxes, tmp_path / "plt", ratios=[2], boxes_per_file=1)


def edit(path, old, new, count=1):
    text = path.read_text()
    assert old in text, (path, old)
    path.write_text(text.replace(old, new, count))


def edit_line(path, index, new):
    lines = path.read_text().split("\n")
    lines[index] = new
    path.write_text("\n".join(lines))


def edit_bytes(path, old, new):
    data = path.read_bytes()
    assert old in data and len(old) == len(new)
    path.write_bytes(data.replace(old, new, 1))


H, L0, L1 = "Header", "Level_0/Cell_H", "Level_1/Cell_H"
D10 = "Level_1/Cell_D_00000"
PLOTFILE_CASES = {
    "header missing": (lambda p: (p / H).unlink(), [r"plt: folder without a plotfile Header"]),
    "header empty": (lambda p: (p / H).write_text(""), [r"Header: ends early"]),
    "header binary garbage": (
        lambda p: (p / H).write_bytes(bytes(range(256)) * 8),
        [r"Header: not a text header"],
    ),
    "header text garbage": (
        lambda p: (p / H).write_text("this is not\na plotfile\n"),
        [r"Header: line 1: not a plotfile version string"],
    ),
    "header truncated": (
        lambda p: (p / H).write_text("\n".join((p / H).read_text().split("\n")[:14])),
        [r"Header: ends early"],
    ),
    "huge field count": (lambda p: edit_line(p / H, 1, "1000000000"), [r"out of range"]),
    "field count too large": (lambda p: edit_line(p / H, 1, "40"), [r"Header: (line|ends)"]),
    "2d plotfile": (lambda p: edit_line(p / H, 4, "2"), [r"only 3D"]),
    "finest level beyond data": (
        lambda p: edit_line(p / H, 6, "5"),
        [r"Header: line \d+: .*(ratios|domains)"],
    ),
    "huge grid count": (
        lambda p: edit(p / H, "\n1 2 ", "\n1 40000000 "),
        [r"Header: level 1: ends early \(40000000 grids claimed\)"],
    ),
    "ratio zero": (lambda p: edit_line(p / H, 9, "0"), [r"refinement ratio 0 of level 0"]),
    "ratio garbage": (lambda p: edit_line(p / H, 9, "two"), [r"expected refinement ratios"]),
    "dx inconsistent with ratio": (
        lambda p: edit_line(p / H, 13, "0.3 0.3 0.3"),
        [r"plt: level 1: cell size .* does not match ratio 2"],
    ),
    "dx0 inconsistent with prob_hi": (
        lambda p: edit_line(p / H, 12, "0.9 0.9 0.9"),
        [r"plt: level-0 cell size \[0\.9, 0\.9, 0\.9\] does not match prob_lo"],
    ),
    "level domain not refined": (
        lambda p: edit(p / H, "((0,0,0) (15,15,15) (0,0,0))", "((0,0,0) (15,15,17) (0,0,0))"),
        [r"plt: level 1: domain \(0,0,0\)-\(15,15,17\) is not the level-0 domain refined"],
    ),
    "coordinate system": (lambda p: edit_line(p / H, 14, "1"), [r"not Cartesian"]),
    "data path escapes": (
        lambda p: edit(p / H, "Level_1/Cell", "../../Level_1/Cell"),
        [r"leaves the plotfile folder"],
    ),
    "missing level folder": (
        lambda p: shutil.rmtree(p / "Level_1"),
        [r"Level_1/Cell_H: cannot read"],
    ),
    "cell_h garbage": (
        lambda p: (p / L1).write_text("garbage\n"),
        [r"Cell_H: line 1: expected VisMF version"],
    ),
    "cell_h empty": (lambda p: (p / L1).write_text(""), [r"Cell_H: ends early"]),
    "cell_h huge box count": (
        lambda p: edit(p / L1, "(2 0", "(900000000 0"),
        [r"Level_1/Cell_H: level 1: claims 900000000 boxes"],
    ),
    "cell_h fewer boxes": (lambda p: edit(p / L1, "(2 0", "(1 0"), [r"expected '\)'"]),
    "cell_h wrong fab count": (
        lambda p: edit(p / L1, ")\n2\n", ")\n3\n"),
        [r"3 FabOnDisk entries for 2 boxes"],
    ),
    "cell_h bad box": (
        lambda p: edit(p / L1, "((4,4,4) (7,11,11)", "((4,4,4) (x,11,11)"),
        [r"Cell_H: line 6: expected box 0"],
    ),
    "cell_h nodal box": (
        lambda p: edit(p / L1, "(7,11,11) (0,0,0)", "(7,11,11) (1,0,0)"),
        [r"not cell-centred"],
    ),
    "cell_h component count": (lambda p: edit_line(p / L1, 2, "5"), [r"5 components, but"]),
    "cell_h fab name with path": (
        lambda p: edit(p / L1, "FabOnDisk: Cell_D_00000", "FabOnDisk: ../Cell_D_00000"),
        [r"not a plain name"],
    ),
    "cell_h bad minmax": (
        lambda p: edit(p / L0, "\n1,2\n", "\n7,2\n"),
        [r"minima block should start with '1,2'"],
    ),
    "data truncated": (
        lambda p: (p / D10).write_bytes((p / D10).read_bytes()[:1000]),
        [r"plt: level 1 box 0 \(4,4,4\)-\(7,11,11\): Cell_D_00000 is truncated"],
    ),
    "data empty": (
        lambda p: (p / D10).write_bytes(b""),
        [r"level 1 box 0 .*offset 0 is beyond the end of Cell_D_00000 \(0 bytes\)"],
    ),
    "data missing": (
        lambda p: (p / "Level_1" / "Cell_D_00001").unlink(),
        [r"level 1 box 1 .*Cell_D_00001 does not exist"],
    ),
    "wrong offset": (
        lambda p: edit(p / L1, "Cell_D_00001 0", "Cell_D_00001 7"),
        [r"level 1 box 1 .*no FAB header at offset 7 of Cell_D_00001"],
    ),
    "offset beyond end": (
        lambda p: edit(p / L1, "Cell_D_00001 0", "Cell_D_00001 1000000000000"),
        [r"level 1 box 1 .*offset 1000000000000 is beyond the end"],
    ),
    "fab garbage": (
        lambda p: edit_bytes(p / D10, b"FAB ((8", b"XYZ ((8"),
        [r"level 1 box 0 .*no FAB header"],
    ),
    "fab byte order": (
        lambda p: edit_bytes(p / D10, b"(8 7 6 5 4 3 2 1)", b"(2 1 4 3 6 5 8 7)"),
        [r"level 1 box 0.*byte order \[2, 1, 4, 3, 6, 5, 8, 7\] is neither"],
    ),
    "fab real format": (
        lambda p: edit_bytes(p / D10, b"(64 11 52 0 1 12 0 1023)", b"(64 11 51 0 1 12 0 1023)"),
        [r"is not IEEE float64"],
    ),
    "fab component count": (
        lambda p: edit_bytes(p / D10, b") 2\n", b") 3\n"),
        [r"level 1 box 0 .*has 3 components, Cell_H says 2"],
    ),
    "fab box smaller than cell_h box": (
        lambda p: edit_bytes(p / D10, b"(7,11,11) (0,0,0)) 2", b"(7,11,10) (0,0,0)) 2"),
        [r"does not hold the box"],
    ),
}


def huge_box(p):
    """Cell_H and FAB both claim a box of 10^15 cells; the file holds 4 kB."""
    edit(p / L0, "((0,0,0) (7,7,7)", "((0,0,0) (99999,99999,99999)")
    data = (p / "Level_0" / "Cell_D_00000").read_bytes()
    data = data.replace(b"(7,7,7) (0,0,0)) 2", b"(99999,99999,99999) (0,0,0)) 2", 1)
    (p / "Level_0" / "Cell_D_00000").write_bytes(data)


def infinite_value(p):
    path = p / "Level_1" / "Cell_D_00001"
    data = bytearray(path.read_bytes())
    start = data.index(b"\n") + 1 + 8 * 17
    data[start : start + 8] = np.array([np.inf]).tobytes()
    path.write_bytes(bytes(data))


PLOTFILE_CASES["huge claimed box"] = (huge_box, [r"level 0 box 0 .*is truncated"])
PLOTFILE_CASES["infinite value"] = (infinite_value, [r"plt: level 1 box 1 .*infinite value"])


@pytest.mark.parametrize("case", sorted(PLOTFILE_CASES))
def test_corrupt_plotfile(tmp_path, case):
    path = good_plotfile(tmp_path)
    assert amrstitch.load(path).num_levels == 2  # the good file loads
    mutate, patterns = PLOTFILE_CASES[case]
    mutate(path)
    expect_error(path, patterns)


# ------------------------------------------------------------------------- AMRClaw


def good_frame(tmp_path, fmt="ascii"):
    rng = np.random.default_rng(2)
    grids = [
        ClawGrid(1, 1, (8, 8, 8), (0.0, 0.0, 0.0), (0.5, 0.5, 0.5), rng.random((5, 8, 8, 8))),
        ClawGrid(7, 2, (4, 6, 4), (1.0, 1.0, 1.0), (0.25,) * 3, rng.random((5, 4, 6, 4))),
        ClawGrid(3, 2, (4, 4, 4), (2.0, 1.0, 1.0), (0.25,) * 3, rng.random((5, 4, 4, 4))),
    ]
    write_amrclaw(grids, tmp_path, 1, time=0.5, format=fmt)
    return tmp_path / "fort.q0001"


T, Q, B = "fort.t0001", "fort.q0001", "fort.b0001"


def line_edit(name, index, new):
    return lambda d: edit_line(d / name, index, new)


CLAW_CASES = {
    "fort.t missing": (lambda d: (d / T).unlink(), [r"fort\.t0001: not found"]),
    "fort.t garbage": (lambda d: (d / T).write_text("xx\n"), [r"fort\.t0001: missing entry"]),
    "fort.t meqn garbage": (line_edit(T, 1, "five meqn"), [r"fort\.t0001: garbage value"]),
    "fort.t ngrids more": (
        line_edit(T, 2, "5 ngrids"),
        [r"fort\.q0001: grid 3 \(of 5 in fort\.t\): the file ends before"],
    ),
    "fort.t ngrids fewer": (line_edit(T, 2, "2 ngrids"), [r"data after the last of the 2"]),
    "fort.t ngrids huge": (line_edit(T, 2, "1000000000000 ngrids"), [r"implausible"]),
    "fort.t meqn wrong": (
        line_edit(T, 1, "4 meqn"),
        [r"fort\.q0001: grid 0 .*holds 2560 values, the header claims 8x8x8 cells x 4 comp"],
    ),
    "fort.t format unknown": (line_edit(T, 6, "netcdf format"), [r"'netcdf' not supported"]),
    "fort.t 2d": (line_edit(T, 4, "2 ndim"), [r"only 3D"]),
    "fort.q empty": (lambda d: (d / Q).write_text(""), [r"fort\.q0001: empty file"]),
    "fort.q truncated": (
        lambda d: (d / Q).write_text((d / Q).read_text()[:-3000]),
        [r"fort\.q0001: grid 2 .*truncated"],
    ),
    "fort.q label garbage": (
        lambda d: edit(d / Q, " mx\n", " mq\n"),
        [r"grid 0 .*header line 3: expected label 'mx', found b'mq'"],
    ),
    "fort.q value garbage": (
        lambda d: edit_line(d / Q, -3, "  1.0E-0x" + (d / Q).read_text().split("\n")[-3][28:]),
        [r"grid 2 .*non-numeric value b'.*E-0x'"],
    ),
    "fort.q header value garbage": (
        lambda d: edit(d / Q, "     8                 mx", "    8a                 mx"),
        [r"grid 0 .*garbage in the grid header"],
    ),
    "fort.q huge grid claimed": (
        lambda d: edit(d / Q, "     8                 mx", "100000000                 mx"),
        [r"grid 0 .*holds 2560 values, the header claims 100000000x8x8 cells x 5 components"],
    ),
    "fort.q zero size": (
        lambda d: edit(d / Q, "     8                 mx", "     0                 mx"),
        [r"implausible header"],
    ),
    "fort.q off lattice": (
        lambda d: edit(d / Q, "2.0000000000000000E+00    xlow", "2.1000000000000000E+00    xlow"),
        [r"fort\.q0001: level 1 box 1 \(grid_number 3\): corner .* not on the level's"],
    ),
    "fort.q missing level": (
        lambda d: edit(
            d / Q, "     2                 AMR_level", "     3                 AMR_level", 2
        ),
        [r"AMR levels \[1, 3\] are not consecutive"],
    ),
    "fort.q non-integer ratio": (
        lambda d: edit(d / Q, "2.5000000000000000E-01    d", "2.0000000000000000E-01    d", 3),
        [r"fort\.q0001: level 1: cell size ratio \(2\.5, 2\.5, 2\.5\) to level 0 is not"],
    ),
    "not a frame name": (lambda d: None, [r"unknown format"]),
}


@pytest.mark.parametrize("case", sorted(CLAW_CASES))
def test_corrupt_amrclaw(tmp_path, case):
    qpath = good_frame(tmp_path)
    assert amrstitch.load(qpath).num_levels == 2
    mutate, patterns = CLAW_CASES[case]
    mutate(tmp_path)
    target = qpath
    if case == "not a frame name":
        target = tmp_path / "fort.x0001"
        shutil.copy(qpath, target)
    expect_error(target, patterns)


BINARY_CASES = {
    "fort.b truncated": (
        lambda d: (d / B).write_bytes((d / B).read_bytes()[:-8]),
        [r"fort\.b0001: holds \d+ bytes, but 3 grids of 5 binary64 values .* need"],
    ),
    "fort.b empty": (lambda d: (d / B).write_bytes(b""), [r"fort\.b0001: holds 0 bytes"]),
    "fort.b missing": (lambda d: (d / B).unlink(), [r"fort\.b0001: not found"]),
    "fort.b wrong precision": (line_edit(T, 6, "binary32 format"), [r"binary32 values"]),
    "fort.b wrong ghost count": (line_edit(T, 5, "3 nghost"), [r"with 3 ghost cells need"]),
    "fort.q with ascii data": (
        lambda d: good_frame(d, "ascii") and edit_line(d / T, 6, "binary64 format"),
        [r"fort\.q0001: grid 0 .*values after the header, but fort\.t says the frame is binary"],
    ),
}


@pytest.mark.parametrize("case", sorted(BINARY_CASES))
def test_corrupt_binary_amrclaw(tmp_path, case):
    qpath = good_frame(tmp_path, "binary64")
    assert amrstitch.load(tmp_path / B).num_levels == 2
    mutate, patterns = BINARY_CASES[case]
    mutate(tmp_path)
    expect_error(qpath, patterns)


# ----------------------------------------------------------------------------- npz


def good_npz(tmp_path):
    h = amrstitch.load(good_plotfile(tmp_path))
    return amrstitch.save_npz(h, tmp_path / "h.npz")


def rewrite_npz(path, **changes):
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    for k, v in changes.items():
        if v is None:
            arrays.pop(k)
        else:
            arrays[k] = v(arrays[k]) if callable(v) else v
    with open(path, "wb") as f:
        np.savez(f, **arrays)


def huge_member(path):
    """A 'values' member whose .npy header claims 10^11 doubles; 80 bytes follow."""
    head = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        head, {"descr": "<f8", "fortran_order": False, "shape": (10**11,)}
    )
    with np.load(path) as z:
        keep = {k: z[k] for k in z.files if k != "values"}
    with zipfile.ZipFile(path, "w") as zf:
        for k, v in keep.items():
            buf = io.BytesIO()
            np.lib.format.write_array(buf, v)
            zf.writestr(k + ".npy", buf.getvalue())
        zf.writestr("values.npy", b"\x93NUMPY\x01\x00" + head.getvalue()[8:] + b"\0" * 80)


NPZ_CASES = {
    "empty": (lambda p: p.write_bytes(b""), [r"h\.npz: empty file"]),
    "garbage": (lambda p: p.write_bytes(b"hello world" * 10), [r"not a valid \.npz archive"]),
    "truncated": (
        lambda p: p.write_bytes(p.read_bytes()[: len(p.read_bytes()) // 2]),
        [r"h\.npz: (not a valid|corrupt|array)"],
    ),
    "missing values": (lambda p: rewrite_npz(p, values=None), [r"missing array 'values'"]),
    "wrong offsets": (
        lambda p: rewrite_npz(p, offsets=lambda o: o + np.arange(len(o))),
        [r"box \d+: offsets do not match"],
    ),
    "wrong format tag": (
        lambda p: rewrite_npz(p, format=np.array("something-else")),
        [r"format 'something-else' is not 'amrstitch-hierarchy'"],
    ),
    "future version": (
        lambda p: rewrite_npz(p, version=np.array(2)),
        [r"format version 2 not supported"],
    ),
    "float boxes": (
        lambda p: rewrite_npz(p, boxes=lambda b: b.astype(float)),
        [r"array 'boxes' has dtype float64"],
    ),
    "object array": (
        lambda p: np.savez(p, format=np.array([{"a": 1}], dtype=object)),
        [r"holds Python objects"],
    ),
    "huge claimed shape": (huge_member, [r"array 'values' claims 800000000000 bytes"]),
    "boxes not matching levels": (
        lambda p: rewrite_npz(p, levels=lambda v: v[:-1]),
        [r"levels entries but boxes"],
    ),
    "unsorted levels": (
        lambda p: rewrite_npz(p, levels=lambda v: v[::-1].copy()),
        [r"not sorted by level"],
    ),
}


@pytest.mark.parametrize("case", sorted(NPZ_CASES))
def test_corrupt_npz(tmp_path, case):
    path = good_npz(tmp_path)
    assert amrstitch.load(path).num_levels == 2
    mutate, patterns = NPZ_CASES[case]
    mutate(path)
    expect_error(path, patterns)


# ------------------------------------------- issue 12: clear errors, never a hang


def float32_claim(p):
    """The FAB header says float32, the data after it is float64 (plt_eb_3d-like)."""
    data = (p / D10).read_bytes()
    old = b"((8, (64 11 52 0 1 12 0 1023)),(8, (8 7 6 5 4 3 2 1)))"
    assert old in data
    (p / D10).write_bytes(data.replace(old, b"((8, (32 8 23 0 1 9 0 127)),(4, (4 3 2 1)))", 1))


def pad_cell_h(p, nbytes=64 << 20):
    with open(p / L1, "ab") as f:
        f.write(b"\n" * nbytes)


def dir_for_data(p):
    (p / "Level_1" / "Cell_D_00001").unlink()
    (p / "Level_1" / "Cell_D_00001").mkdir()


ISSUE12_PLOTFILE = {
    "fab claims float32 over float64 data": (
        float32_claim,
        [
            r"plt: level 1 box 0 \(4,4,4\)-\(7,11,11\): the FAB header in Cell_D_00000 claims "
            r"float32, but .* twice that: the data is float64"
        ],
    ),
    "fab byte order claims big-endian": (
        lambda p: edit_bytes(p / D10, b"(8 7 6 5 4 3 2 1)", b"(1 2 3 4 5 6 7 8)"),
        [
            r"plt: level 1 box 0 .*values in Cell_D_00000 span .* but Cell_H records "
            r"\[.*\] for this box: the FAB header's real format or byte order"
        ],
    ),
    "cell_h box index beyond 2^60": (
        lambda p: edit(p / L1, "((4,4,4) (7,11,11)", "((4,4,4) (99999999999999999999999,11,11)"),
        [r"Level_1/Cell_H: line 6: box 0 has indices beyond 2\^60"],
    ),
    "cell_h box index 2^61 (within int64)": (
        lambda p: edit(p / L1, "((4,4,4) (7,11,11)", "((4,4,4) (2305843009213693952,11,11)"),
        [r"Level_1/Cell_H: line 6: box 0 has indices beyond 2\^60"],
    ),
    "header domain beyond 2^60": (
        lambda p: edit(
            p / H, "((0,0,0) (7,7,7) (0,0,0))", "((0,0,0) (7,7,9223372036854775808) (0,0,0))"
        ),
        [r"Header: line \d+: domain has indices beyond 2\^60"],
    ),
    "cell_h padded with 64 MB of lines": (
        pad_cell_h,
        [r"Level_1/Cell_H: header file is \d+ bytes, more than the \d+ it can need"],
    ),
    "data file is a directory": (
        dir_for_data,
        [r"Level_1/Cell_D_00001: is a directory, expected a file"],
    ),
    "header is a directory": (
        lambda p: (p / H).unlink() or (p / H).mkdir(),
        [r"plt: folder without a plotfile Header|Header: is a directory"],
    ),
}


@pytest.mark.parametrize("case", sorted(ISSUE12_PLOTFILE))
def test_corrupt_plotfile_issue12(tmp_path, case):
    path = good_plotfile(tmp_path)
    assert amrstitch.load(path).num_levels == 2
    mutate, patterns = ISSUE12_PLOTFILE[case]
    mutate(path)
    expect_error(path, patterns)


ISSUE12_CLAW = {
    "fort.q is a directory": (
        lambda d: (d / Q).unlink() or (d / Q).mkdir(),
        [r"fort\.q0001: is a directory, expected a file"],
    ),
    "fort.q corner at 1e308": (
        lambda d: edit(d / Q, "2.0000000000000000E+00    xlow", "1.0000000000000000E+308    xlow"),
        [r"fort\.q0001: level 1 box 1 \(grid_number 3\): corner .* beyond 2\^60"],
    ),
    "fort.q grid of 2^40 cells": (
        lambda d: edit(d / Q, "     8                 mx", "1099511627776                 mx"),
        [r"grid 0 .*implausible header"],
    ),
    "fort.t is a directory": (
        lambda d: (d / T).unlink() or (d / T).mkdir(),
        [r"fort\.t0001: is a directory"],
    ),
}


@pytest.mark.parametrize("case", sorted(ISSUE12_CLAW))
def test_corrupt_amrclaw_issue12(tmp_path, case):
    qpath = good_frame(tmp_path)
    mutate, patterns = ISSUE12_CLAW[case]
    mutate(tmp_path)
    expect_error(qpath, patterns)


def garbage_npy_header(path, header):
    """Rewrite the 'boxes' member with a raw .npy header text."""
    with np.load(path) as z:
        keep = {k: z[k] for k in z.files if k != "boxes"}
    with zipfile.ZipFile(path, "w") as zf:
        for k, v in keep.items():
            buf = io.BytesIO()
            np.lib.format.write_array(buf, v)
            zf.writestr(k + ".npy", buf.getvalue())
        text = header.ljust(118) + b"\n"
        zf.writestr("boxes.npy", b"\x93NUMPY\x01\x00" + len(text).to_bytes(2, "little") + text)


ISSUE12_NPZ = {
    "level stored as uint64 above 2^63": (
        lambda p: rewrite_npz(
            p, levels=lambda v: np.where(v == 1, np.uint64(2**63 + 1), v.astype("u8"))
        ),
        [r"h\.npz: array 'levels' entry \(\d\,\) = 9223372036854775809 is out of range \[0, 63\]"],
    ),
    "boxes stored as uint64 near 2^64": (
        lambda p: rewrite_npz(p, boxes=lambda b: b.astype("u8") + np.uint64(2**64 - 100)),
        [r"array 'boxes' entry .* is out of range"],
    ),
    "negative ratio": (
        lambda p: rewrite_npz(p, ratios=np.array([-2])),
        [r"array 'ratios' entry \(0,\) = -2 is out of range"],
    ),
    "npy header unterminated tuple": (
        lambda p: garbage_npy_header(p, b"{'descr': '<i8', 'fortran_order': False, 'shape': (3,"),
        [r"h\.npz: corrupt \.npz archive"],
    ),
    "npy header not a literal": (
        lambda p: garbage_npy_header(p, b"{'descr': '<i8', 'fortran_order': False, 'shape': x}"),
        [r"h\.npz: corrupt \.npz archive"],
    ),
    "npy header strange dtype": (
        lambda p: garbage_npy_header(
            p, b"{'descr': [('a', '<i8', (2**70,))], 'fortran_order': False, 'shape': (3,)}"
        ),
        [r"h\.npz: corrupt \.npz archive"],
    ),
}


@pytest.mark.parametrize("case", sorted(ISSUE12_NPZ))
def test_corrupt_npz_issue12(tmp_path, case):
    path = good_npz(tmp_path)
    mutate, patterns = ISSUE12_NPZ[case]
    mutate(path)
    expect_error(path, patterns)


@pytest.mark.parametrize("which", ["Cell_H", "Header", "fort.q", "npz"])
def test_fifo_in_place_of_a_file_does_not_hang(tmp_path, which):
    # Reading a FIFO blocks until a writer appears: the readers must refuse non-regular
    # files. A subprocess with a timeout turns a regression into a failure, not a hang.
    import os
    import subprocess
    import sys

    if which in ("Cell_H", "Header"):
        plt = good_plotfile(tmp_path)
        target, load = (plt / L1 if which == "Cell_H" else plt / H), plt
    elif which == "fort.q":
        load = good_frame(tmp_path)
        target = load
    else:
        load = good_npz(tmp_path)
        target = load
    target.unlink()
    os.mkfifo(target)
    code = (
        "import amrstitch\n"
        "try:\n"
        f"    amrstitch.load({str(load)!r})\n"
        "except amrstitch.HierarchyError as e:\n"
        "    print(e)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "is not a regular file (a FIFO, device or socket?)" in proc.stdout, proc.stdout
