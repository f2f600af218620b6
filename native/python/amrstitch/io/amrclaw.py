"""AMRClaw (Clawpack 5) output frames: fort.tNNNN + fort.qNNNN (+ fort.bNNNN), 3D.

fort.tNNNN: "value label" lines: time, meqn, ngrids, naux, ndim, nghost and (5.x)
format = ascii | binary | binary64 | binary32.

fort.qNNNN: per grid an 11-line header (grid_number, AMR_level counted from 1, mx, my,
mz, xlow, ylow, zlow, dx, dy, dz; each value followed by its label); in ASCII output
then mx*my*mz lines of meqn values, i fastest, then j, then k, no ghost cells. In
binary output the values are in fort.bNNNN instead, grid after grid in the same order,
each a block (meqn, mx+2g, my+2g, mz+2g), component fastest, ghost cells included
(this reader drops them), raw little-endian float64 / float32 (Fortran stream I/O).

Mapping to the Hierarchy: AMR_level 1 is level 0. The domain comes from claw.data
(lower, upper, num_cells) next to the frame if it exists, else from the bounding box
of the level-1 grids; box indices are (xlow - lower) / dx, rounded (a grid more than
1e-3 cells off the lattice is an error). Ratios come from amr.data
(refinement_ratios_x/y/z, which must agree: the Hierarchy is isotropic) if present,
else from the ratio of the cell sizes; both are checked against the cell sizes.

Fields: "q0", "q1", ... by component index (an int works too). With meqn == 5 the
components are also named as in the Euler examples: density, x_momentum, y_momentum,
z_momentum, energy (and ``fields`` reports these names). The default is component 0
(density for Euler).

Parsing never loops over values in Python: the ASCII file is split into tokens once,
and each grid's chosen component is a strided slice converted by numpy; binary frames
are memory-mapped and only the chosen component of grids up to max_level is copied.
"""

from __future__ import annotations

import math
import mmap
import os
import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._core import Hierarchy, HierarchyError
from ._common import (
    MAX_BOXES,
    MAX_FIELDS,
    MAX_INDEX,
    as_values,
    build,
    choose_field,
    fail,
    file_size,
    reader,
    regular_size,
    value_dtype,
    where,
)

EULER_NAMES = ["density", "x_momentum", "y_momentum", "z_momentum", "energy"]
_LABELS = [b"grid_number", b"AMR_level", b"mx", b"my", b"mz"] + [
    s.encode() for s in ("xlow", "ylow", "zlow", "dx", "dy", "dz")
]
_HEADER = re.compile(
    rb"\s*"
    + rb"".join(rb"[ \t]*(\S+)[ \t]+" + re.escape(lab) + rb"[ \t]*(?:\r?\n|\Z)" for lab in _LABELS)
)
_FRAME = re.compile(r"fort\.[tqb](\d+)")
_FORTRAN_EXP = re.compile(rb"(\d)([+-]\d{3})\b")  # Fortran drops the E: 0.1234-100
_TOL = 1e-3  # how far (in cells) a grid corner may sit off the lattice


@dataclass
class FrameInfo:
    """The contents of fort.tNNNN."""

    path: Path
    time: float
    meqn: int
    ngrids: int
    naux: int
    ndim: int
    nghost: int
    format: str  # ascii | binary64 | binary32


@dataclass
class ClawGrid:
    """One grid of a frame; level counts from 1 as in the file."""

    number: int
    level: int
    n: tuple[int, int, int]
    lower: tuple[float, float, float]
    dx: tuple[float, float, float]
    data: np.ndarray | None = None  # (meqn, mx, my, mz) or (mx, my, mz) for one field


def frame_paths(path: str | os.PathLike) -> tuple[Path, str]:
    """(folder, frame digits) of a fort.t / fort.q / fort.b path."""
    p = Path(path)
    m = _FRAME.fullmatch(p.name)
    if not m:
        raise fail(p, "not an AMRClaw frame file (fort.tNNNN, fort.qNNNN or fort.bNNNN)")
    return p.parent, m.group(1)


def field_names(meqn: int) -> list[str]:
    return list(EULER_NAMES) if meqn == 5 else [f"q{i}" for i in range(meqn)]


def read_fort_t(path: Path) -> FrameInfo:
    if not path.exists():
        raise fail(path, "not found (an AMRClaw frame needs its fort.t file)")
    regular_size(path, "fort.t frame header")
    with open(path, "rb") as f:
        text = f.read(1 << 16).decode("ascii", "replace")  # a fort.t is a few hundred bytes
    vals: dict[str, str] = {}
    for line in text.splitlines():
        parts = line.split()
        if len(parts) >= 2:
            vals.setdefault(parts[-1], parts[0])
    try:
        time = float(vals["time"].replace("D", "E"))
        ints = {k: int(vals[k]) for k in ("meqn", "ngrids", "naux", "ndim")}
        nghost = int(vals.get("nghost", "0"))
    except KeyError as e:
        raise fail(path, f"missing entry {e.args[0]!r}") from None
    except ValueError:
        raise fail(path, f"garbage value in {text[:200]!r}") from None
    fmt = vals.get("format", "ascii").lower()
    fmt = {"binary": "binary64"}.get(fmt, fmt)
    if fmt not in ("ascii", "binary64", "binary32"):
        raise fail(path, f"output format {fmt!r} not supported (ascii, binary64, binary32)")
    if ints["ndim"] != 3:
        raise fail(path, f"ndim = {ints['ndim']}; only 3D frames are supported")
    if not (1 <= ints["meqn"] <= MAX_FIELDS and 1 <= ints["ngrids"] <= MAX_BOXES):
        raise fail(path, f"implausible meqn {ints['meqn']} or ngrids {ints['ngrids']}")
    if not 0 <= nghost <= 64 or not np.isfinite(time):
        raise fail(path, f"implausible nghost {nghost} or time {time}")
    return FrameInfo(path, time, ints["meqn"], ints["ngrids"], ints["naux"], 3, nghost, fmt)


def _vec(v: Sequence[float]) -> str:
    return "(" + ", ".join(f"{float(x):.10g}" for x in v) + ")"


def _to_float(tokens: list[bytes], at: str) -> np.ndarray:
    try:
        return np.array(tokens, dtype=np.bytes_).astype(np.float64)
    except ValueError:
        pass
    fixed = _FORTRAN_EXP.sub(rb"\1E\2", b" ".join(tokens).replace(b"D", b"E")).split()
    try:
        return np.array(fixed, dtype=np.bytes_).astype(np.float64)
    except ValueError:
        bad = next((t for t in fixed if not _is_number(t)), b"?")
        raise fail(at, f"non-numeric value {bad[:30]!r} in the grid data") from None


def _is_number(t: bytes) -> bool:
    try:
        float(t)
    except ValueError:
        return False
    return True


def _header_error(at: str, chunk: bytes) -> HierarchyError:
    """Say what is wrong with a grid header that did not parse."""
    tok = chunk.split()[:22]
    if not tok:
        return fail(at, "the file ends before this grid's header")
    labels = tok[1::2]
    for i, want in enumerate(_LABELS):
        if i >= len(labels) or labels[i] != want:
            found = labels[i][:30] if i < len(labels) else b"<end of file>"
            return fail(
                at,
                f"header line {i + 1}: expected label {want.decode()!r}, found {found!r} "
                "(wrong count or garbage?)",
            )
    return fail(at, f"malformed grid header {b' '.join(tok)[:120]!r}")


def _parse_q(
    qpath: Path, info: FrameInfo, comp: int | None, max_level: int | None, binary: bool
) -> list[ClawGrid]:
    """Grid headers (and, for ASCII, data: comp=None means all components).

    Works grid by grid on a memory map: a grid's values are the tokens between the end
    of its header and the line of the next "grid_number", so a wrong count in any
    header is caught exactly and memory stays at one grid's tokens.
    """
    size = file_size(qpath)
    if size == 0:
        raise fail(qpath, "empty file")
    with open(qpath, "rb") as f, mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as data:
        return _parse_q_data(data, qpath, info, comp, max_level, binary)


def _parse_q_data(
    data: mmap.mmap,
    qpath: Path,
    info: FrameInfo,
    comp: int | None,
    max_level: int | None,
    binary: bool,
) -> list[ClawGrid]:
    grids: list[ClawGrid] = []
    pos, meqn, size = 0, info.meqn, len(data)
    for g in range(info.ngrids):
        at = f"{qpath}: grid {g} (of {info.ngrids} in fort.t)"
        m = _HEADER.match(data, pos)
        if m is None:
            raise _header_error(at, data[pos : pos + 4096])
        v = m.groups()
        try:
            num, lev, mx, my, mz = (int(x) for x in v[:5])
            fl = [float(x.replace(b"D", b"E")) for x in v[5:]]
        except ValueError:
            raise fail(at, f"garbage in the grid header {b' '.join(v)[:120]!r}") from None
        ok_size = min(mx, my, mz) >= 1 and max(mx, my, mz) <= 1 << 30
        if not (1 <= lev <= 64 and ok_size) or not np.all(np.isfinite(fl)):
            raise fail(at, f"implausible header: level {lev}, size {mx}x{my}x{mz}, {fl}")
        if min(fl[3:]) <= 0:
            raise fail(at, f"cell size {_vec(fl[3:])} is not positive")
        grid = ClawGrid(num, lev, (mx, my, mz), tuple(fl[:3]), tuple(fl[3:]))
        start = m.end()
        nxt = data.find(b"grid_number", start)
        stop = size if nxt < 0 else data.rfind(b"\n", start, nxt) + 1
        if stop <= start:  # "grid_number" on the header's own last line: garbage
            stop = start
        pos = stop
        n = mx * my * mz * meqn
        if binary:
            if data[start:stop].strip():
                raise fail(at, "values after the header, but fort.t says the frame is binary")
        elif max_level is None or lev - 1 <= max_level:
            tok = data[start:stop].split()
            if len(tok) != n:
                raise fail(
                    at,
                    f"holds {len(tok)} values, the header claims {mx}x{my}x{mz} cells x "
                    f"{meqn} components = {n} (truncated or wrong count?)",
                )
            if comp is None:
                vals = _to_float(tok, at)
                grid.data = vals.reshape((meqn, mx, my, mz), order="F")
            else:
                vals = _to_float(tok[comp::meqn], at)
                grid.data = vals.reshape((mx, my, mz), order="F")
        grids.append(grid)
    if data[pos:].strip():
        raise fail(qpath, f"data after the last of the {info.ngrids} grids fort.t announces")
    return grids


@dataclass(frozen=True)
class _BinaryFile:
    """A frame's fort.b: its reals and each grid's shape (ghosts included) and count."""

    path: Path
    dtype: np.dtype
    shapes: list[tuple[int, ...]]
    counts: list[int]


def _binary_layout(bpath: Path, info: FrameInfo, grids: list[ClawGrid]) -> _BinaryFile:
    """fort.b's layout, its size checked against the grids of fort.q."""
    dtype = np.dtype("<f4" if info.format == "binary32" else "<f8")
    g = info.nghost
    shapes = [(info.meqn, *(n + 2 * g for n in gr.n)) for gr in grids]
    counts = [math.prod(s) for s in shapes]  # Python ints: no overflow on absurd sizes
    need = sum(counts) * dtype.itemsize
    size = file_size(bpath)
    if size != need:
        raise fail(
            bpath,
            f"holds {size} bytes, but {len(grids)} grids of {info.meqn} {info.format} "
            f"values with {g} ghost cells need {need}",
        )
    return _BinaryFile(bpath, dtype, shapes, counts)


def _binary_data(
    binary: _BinaryFile,
    info: FrameInfo,
    grids: list[ClawGrid],
    comp: int | None,
    max_level: int | None,
    storage: str,
) -> Iterator[tuple[ClawGrid, np.ndarray]]:
    """Each grid up to max_level with its data, in file order, read from a memory map
    when asked for (one grid's copy at a time)."""
    g = info.nghost
    mm = np.memmap(binary.path, dtype=binary.dtype, mode="r")
    try:
        off = 0
        for gr, shape, count in zip(grids, binary.shapes, binary.counts, strict=True):
            if max_level is None or gr.level - 1 <= max_level:
                block = mm[off : off + count].reshape(shape, order="F")
                inner = block[:, g : shape[1] - g, g : shape[2] - g, g : shape[3] - g]
                sel = inner if comp is None else inner[comp]
                yield gr, np.array(as_values(sel, storage))  # a copy: the map is closed after
            off += count
    finally:
        del mm


def _frame_grids(
    path: str | os.PathLike, comp: int | None, max_level: int | None
) -> tuple[FrameInfo, list[ClawGrid], _BinaryFile | None]:
    """fort.t, the grids of fort.q (with their data for ASCII frames) and, for binary
    frames, the fort.b that holds their data (its size checked)."""
    folder, frame = frame_paths(path)
    info = read_fort_t(folder / f"fort.t{frame}")
    qpath = folder / f"fort.q{frame}"
    binary = info.format != "ascii"
    grids = _parse_q(qpath, info, comp, max_level, binary)
    if not binary:
        return info, grids, None
    bpath = folder / f"fort.b{frame}"
    if not bpath.exists():
        raise fail(bpath, f"not found (fort.t says the frame is {info.format})")
    return info, grids, _binary_layout(bpath, info, grids)


@reader
def read_amrclaw_grids(
    path: str | os.PathLike,
    comp: int | None = None,
    max_level: int | None = None,
    dtype: str = "float64",
) -> tuple[FrameInfo, list[ClawGrid]]:
    """The frame's fort.t info and its grids (all components when comp is None); binary
    float32 data stays float32 when dtype is 'float32'."""
    info, grids, binary = _frame_grids(path, comp, max_level)
    if binary is not None:
        for gr, values in _binary_data(binary, info, grids, comp, max_level, dtype):
            gr.data = values
    return info, grids


def _data_file(folder: Path, name: str) -> dict[str, list[str]]:
    """'value ... =: label' lines of a Clawpack .data file."""
    out: dict[str, list[str]] = {}
    path = folder / name
    if not path.exists():
        return out
    size = regular_size(path, "Clawpack .data file")
    if size > 1 << 24:
        raise fail(path, f"{size} bytes is far too large for a Clawpack .data file")
    for line in path.read_text(errors="replace").splitlines():
        if "=:" in line:
            vals, label = line.split("=:", 1)
            out[label.strip()] = vals.split()
    return out


def _domain(folder: Path, grids: list[ClawGrid], source: str):  # noqa: ANN202
    """(lower corner, level-0 dx, domain hi index) from claw.data or the level-1 grids."""
    g1 = [g for g in grids if g.level == 1]
    if not g1:
        raise fail(source, "no grid on AMR level 1")
    dx0 = np.array(g1[0].dx)
    for i, g in enumerate(g1):
        if not np.allclose(g.dx, dx0, rtol=1e-8, atol=0):
            raise fail(where(source, 0, i), f"cell size {_vec(g.dx)} differs from {_vec(dx0)}")
    claw = _data_file(folder, "claw.data")
    try:
        if {"lower", "upper", "num_cells"} <= claw.keys():
            lower = np.array([float(v) for v in claw["lower"][:3]])
            upper = np.array([float(v) for v in claw["upper"][:3]])
            cells = [int(v) for v in claw["num_cells"][:3]]
            if any(not 0 < c <= MAX_INDEX for c in cells):
                raise fail(folder / "claw.data", f"num_cells {cells} out of range")
            ncell = np.array(cells, dtype=np.int64)
            if lower.size == 3 and ncell.size == 3 and np.all(ncell > 0):
                if not np.allclose((upper - lower) / ncell, dx0, rtol=1e-6, atol=0):
                    raise fail(
                        folder / "claw.data",
                        f"domain cell size {_vec((upper - lower) / ncell)} does not match the "
                        f"level-1 grids' {_vec(dx0)}",
                    )
                return lower, dx0, ncell - 1
    except ValueError:
        raise fail(folder / "claw.data", "garbage in lower/upper/num_cells") from None
    lower = np.min([g.lower for g in g1], axis=0)
    upper = np.max([np.array(g.lower) + np.array(g.n) * dx0 for g in g1], axis=0)
    cells = np.rint((upper - lower) / dx0)
    if not np.all(np.isfinite(cells)) or np.any(cells > MAX_INDEX):
        raise fail(source, f"the level-1 grids span {cells} cells, beyond 2^60")
    return lower, dx0, cells.astype(np.int64) - 1


def _ratios(folder: Path, dxs: list[np.ndarray], source: str) -> list[int]:
    amr = _data_file(folder, "amr.data")
    need = len(dxs) - 1
    out = []
    given = None
    if "refinement_ratios_x" in amr:
        try:
            rx, ry, rz = (
                [int(v) for v in amr.get(f"refinement_ratios_{a}", amr["refinement_ratios_x"])]
                for a in "xyz"
            )
        except ValueError:
            raise fail(folder / "amr.data", "garbage in refinement_ratios") from None
        if rx[:need] != ry[:need] or rx[:need] != rz[:need]:
            raise fail(folder / "amr.data", f"anisotropic ratios {rx}, {ry}, {rz} not supported")
        if len(rx) < need:
            raise fail(folder / "amr.data", f"{len(rx)} ratios for {need + 1} levels")
        given = rx[:need]
    for lev in range(need):
        q = dxs[lev] / dxs[lev + 1]
        r = int(round(float(q[0]))) if given is None else given[lev]
        if r < 2 or not np.allclose(q, r, rtol=1e-6, atol=0):
            raise fail(
                source,
                f"level {lev + 1}: cell size ratio {_vec(q)} to level {lev} is not the "
                f"integer ratio {r}" + (" of amr.data" if given else ""),
            )
        out.append(r)
    return out


@reader
def read_amrclaw(
    path: str | os.PathLike,
    field: str | int | None = None,
    max_level: int | None = None,
    *,
    dtype: str = "float64",
) -> Hierarchy:
    """Load one component of an AMRClaw frame (fort.t/q/b path) up to max_level, stored
    as dtype ('float64' or 'float32')."""
    dtype = value_dtype(path, dtype)
    folder, frame = frame_paths(path)
    info = read_fort_t(folder / f"fort.t{frame}")
    names = field_names(info.meqn)
    if isinstance(field, str) and re.fullmatch(r"q\d+", field) and field not in names:
        field = int(field[1:])
    comp = choose_field(path, names, field)
    info, grids, binary = _frame_grids(path, comp, max_level)
    source = str(folder / f"fort.q{frame}")
    levels = sorted({g.level for g in grids})
    if levels != list(range(1, len(levels) + 1)):
        raise fail(source, f"AMR levels {levels} are not consecutive from 1")
    lower, dx0, dom_hi = _domain(folder, grids, source)
    dxs = [dx0]
    for lev in levels[1:]:
        dxs.append(np.array(next(g.dx for g in grids if g.level == lev)))
    ratios = _ratios(folder, dxs, source)
    boxes = []
    count: dict[int, int] = {}
    for g in grids:
        lev = g.level - 1
        b = count.get(lev, 0)
        count[lev] = b + 1
        if max_level is not None and lev > max_level:
            continue
        at = where(source, lev, b) + f" (grid_number {g.number})"
        if not np.allclose(g.dx, dxs[lev], rtol=1e-8, atol=0):
            raise fail(at, f"cell size {_vec(g.dx)} differs from the level's {_vec(dxs[lev])}")
        with np.errstate(over="ignore", invalid="ignore"):  # inf is refused just below
            idx = (np.array(g.lower) - lower) / dxs[lev]
        if not np.all(np.abs(idx) < MAX_INDEX):
            raise fail(
                at,
                f"corner {_vec(g.lower)} lies {_vec(idx)} cells from the domain's "
                "lower corner, beyond 2^60",
            )
        lo = np.rint(idx)
        if np.any(np.abs(idx - lo) > _TOL):
            raise fail(at, f"corner {_vec(g.lower)} is not on the level's cell lattice {_vec(idx)}")
        lo = lo.astype(np.int64)
        hi = lo + np.array(g.n) - 1
        boxes.append((lev, tuple(int(v) for v in lo), tuple(int(v) for v in hi), g))
    # Binary data is read as the core copies it: one grid's array alive at a time.
    data = (
        ((g, g.data) for _, _, _, g in boxes)
        if binary is None
        else _binary_data(binary, info, grids, comp, max_level, dtype)
    )
    return build(
        ((lev, lo, hi, values) for (lev, lo, hi, _), (_, values) in zip(boxes, data, strict=True)),
        origin=lower,
        dx0=dx0,
        ratios=ratios,
        domain=((0, 0, 0), dom_hi),
        source=source,
        field=names[comp],
        fields=names,
        time=info.time,
        dtype=dtype,
        num_levels=len(levels) if max_level is None else min(len(levels), max_level + 1),
        cells=sum(math.prod(g.n) for _, _, _, g in boxes),
    )


def write_amrclaw(
    grids: Sequence[ClawGrid],
    folder: str | os.PathLike,
    frame: int,
    *,
    time: float,
    format: str = "ascii",
    nghost: int = 2,
    ghost_value: float = np.nan,
) -> Path:
    """Write a frame (fort.t, fort.q and for binary fort.b) as AMRClaw 5 does.

    Each grid's data is (meqn, mx, my, mz). Binary blocks get nghost ghost layers set
    to ghost_value (readers must drop them). Used by tests to make binary frames.
    Returns the fort.q path.
    """
    if format not in ("ascii", "binary64", "binary32"):
        raise ValueError(f"format {format!r}: use ascii, binary64 or binary32")
    if not grids:
        raise ValueError("no grids")
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    meqn = grids[0].data.shape[0]
    tag = f"{int(frame):04d}"
    (out / f"fort.t{tag}").write_text(
        f"{time:18.8E}    time\n{meqn:6d}                 meqn\n"
        f"{len(grids):6d}                 ngrids\n     0                 naux\n"
        f"     3                 ndim\n{nghost:6d}                 nghost\n"
        f"  {format}                format\n\n"
    )
    dtype = np.dtype("<f4" if format == "binary32" else "<f8")
    qpath = out / f"fort.q{tag}"
    with (
        open(qpath, "w") as q,
        open(out / f"fort.b{tag}", "wb") if format != "ascii" else (open(os.devnull, "wb")) as b,
    ):
        for gr in grids:
            d = np.asarray(gr.data, dtype=np.float64)
            if d.shape[0] != meqn or d.shape[1:] != tuple(gr.n):
                raise ValueError(f"grid {gr.number}: data shape {d.shape} != {meqn}x{gr.n}")
            heads = [gr.number, gr.level, *gr.n]
            q.write(
                "".join(
                    f"{v:6d}                 {lab.decode()}\n"
                    for v, lab in zip(heads, _LABELS[:5], strict=True)
                )
            )
            q.write(
                "".join(
                    f"{v:26.16E}    {lab.decode()}\n"
                    for v, lab in zip((*gr.lower, *gr.dx), _LABELS[5:], strict=True)
                )
            )
            q.write("\n")
            if format == "ascii":
                rows = d.reshape(meqn, -1, order="F").T
                np.savetxt(q, rows, fmt="%26.16E")
                q.write("\n")
            else:
                full = np.full((meqn, *(n + 2 * nghost for n in gr.n)), ghost_value, dtype)
                full[
                    :,
                    nghost : nghost + gr.n[0],
                    nghost : nghost + gr.n[1],
                    nghost : nghost + gr.n[2],
                ] = d
                b.write(full.tobytes(order="F"))
    return qpath


__all__ = [
    "ClawGrid",
    "FrameInfo",
    "HierarchyError",
    "read_amrclaw",
    "read_amrclaw_grids",
    "write_amrclaw",
]
