"""AMReX / BoxLib plotfiles ("HyperCLaw-V1.1" native format), read and write.

A plotfile is a folder::

    Header                 text: fields, dimension, time, finest level, prob_lo/hi,
                           ref ratios, per-level domains, dx, per-level grid bounds
    Level_N/Cell_H         text (VisMF version 1): ncomp, nghost, the BoxArray in index
                           space, per box "FabOnDisk: <file> <offset>", per-box min/max
    Level_N/Cell_D_*       binary: at each offset one FAB = an ASCII line
                           FAB ((8, (64 11 52 0 1 12 0 1023)),(8, (8 7 6 5 4 3 2 1)))
                               ((lo) (hi) (type)) ncomp
                           then ncomp blocks of cells, x fastest, no separators.

The first tuple of the FAB line is the real format (64 or 32 bits), the second the byte
order (8 7 ... 1 = little-endian, 1 2 ... 8 = big-endian). Field c of a box starts
c * ncells * bytes after the FAB line. Only that block is read (the other fields and
the levels above max_level are never touched), after checking that the file really
holds the bytes the headers claim. Boxes written with ghost cells (nghost > 0, or a FAB
box larger than its Cell_H box) are cut to their valid region.

World coordinates: origin = prob_lo (shifted if the level-0 domain does not start at
index 0), dx0 = the Header's level-0 cell size; finer cell sizes follow from the ratios
and are checked against the Header's.
"""

from __future__ import annotations

import bisect
import os
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO

import numpy as np

from .._core import Hierarchy
from ._common import (
    MAX_BOXES,
    MAX_FIELDS,
    MAX_INDEX,
    MAX_LEVELS,
    Lines,
    as_values,
    box_str,
    build,
    cells_hint,
    choose_field,
    fail,
    file_size,
    reader,
    value_dtype,
    where,
)

_BOX = re.compile(
    r"\(\(\s*(-?\d+)\s*,\s*(-?\d+)\s*,\s*(-?\d+)\s*\)\s*\(\s*(-?\d+)\s*,\s*(-?\d+)\s*,"
    r"\s*(-?\d+)\s*\)\s*\(\s*(\d+)\s*,\s*(\d+)\s*,\s*(\d+)\s*\)\s*\)"
)
_FAB = re.compile(
    rb"FAB\s*\(\(\s*(\d+)\s*,\s*\(([\d\s]+)\)\s*\)\s*,\s*\(\s*(\d+)\s*,\s*\(([\d\s]+)\)\s*\)\s*\)"
    rb"\s*\(\(\s*(-?\d+)\s*,\s*(-?\d+)\s*,\s*(-?\d+)\s*\)\s*\(\s*(-?\d+)\s*,\s*(-?\d+)\s*,"
    rb"\s*(-?\d+)\s*\)\s*\(\s*(\d+)\s*,\s*(\d+)\s*,\s*(\d+)\s*\)\s*\)\s*(\d+)\s*$"
)
_FAB_LINE_MAX = 4096  # a FAB header line is ~100 bytes; never scan further


@dataclass
class PlotfileLevel:
    """What a level's Cell_H says (boxes in the level's index space, inclusive)."""

    level: int
    cell_h: Path
    ncomp: int
    nghost: int
    boxes: np.ndarray  # (n, 2, 3) int64
    files: list[str]  # data file of each box, relative to the Cell_H folder
    offsets: list[int]  # byte offset of each box's FAB
    mins: np.ndarray | None = None  # (n, ncomp) as stored, if stored
    maxs: np.ndarray | None = None


@dataclass
class PlotfileHeader:
    """What a plotfile's Header says, plus the Cell_H of each level read."""

    path: Path
    version: str
    fields: list[str]
    time: float
    finest_level: int
    prob_lo: list[float]
    prob_hi: list[float]
    ratios: list[int]  # as many as the finest level needs
    domains: list[tuple[list[int], list[int]]]
    dx: list[list[float]]
    levels: list[PlotfileLevel] = field(default_factory=list)


def _parse_box(lines: Lines, text: str, what: str) -> tuple[list[int], list[int]]:
    m = _BOX.fullmatch(text.strip())
    if not m:
        raise lines.error(f"expected {what} like ((0,0,0) (7,7,7) (0,0,0)), found {text[:80]!r}")
    v = [int(x) for x in m.groups()]
    if any(abs(x) > MAX_INDEX for x in v):
        raise lines.error(f"{what} has indices beyond 2^60: {text[:80]!r}")
    if any(v[6:9]):
        raise lines.error(f"{what} is not cell-centred (type {tuple(v[6:9])})")
    return v[0:3], v[3:6]


def _parse_boxes_fast(lines: Lines, n: int) -> np.ndarray | None:
    """The next n box lines as (n, 2, 3), all at once (20,000 boxes in milliseconds);
    None, with the cursor unmoved, when any line is not a plain cell-centred box."""
    block = lines.lines[lines.pos : lines.pos + n]
    text = "\n".join(block)
    if text.count("((") != n or text.count("))") != n or text.count("(") != 4 * n:
        return None
    tokens = text.translate(_BOX_PUNCT).split()
    if not "".join(tokens).replace("-", "").isdigit():
        return None
    try:
        vals = np.array(list(map(int, tokens)), dtype=np.int64)
    except (ValueError, OverflowError):
        return None
    if vals.size != 9 * n:
        return None
    vals = vals.reshape(n, 9)
    if np.any(vals[:, 6:9]) or np.any(np.abs(vals) > MAX_INDEX):
        return None
    lines.pos += n
    return vals[:, :6].reshape(n, 2, 3)


_BOX_PUNCT = str.maketrans("(),", "   ")


def _fab_lines_fast(lines: Lines, n: int) -> tuple[list[str], list[int]]:
    """The next n 'FabOnDisk: <file> <offset>' lines at once; ([], []) with the cursor
    unmoved when any line is not exactly that (plain file name, decimal offset)."""
    tokens = " ".join(lines.lines[lines.pos : lines.pos + n]).split()
    if len(tokens) != 3 * n or set(tokens[0::3]) != {"FabOnDisk:"}:
        return [], []
    files, offsets = tokens[1::3], tokens[2::3]
    names = set(files)
    if any("/" in f or "\\" in f or f in (".", "..") for f in names):
        return [], []
    if not "".join(offsets).isdigit():
        return [], []
    lines.pos += n
    return files, [int(o) for o in offsets]


def _parse_ratios(lines: Lines, need: int) -> list[int]:
    line = lines.next("refinement ratios")
    groups = re.findall(r"\(([^)]*)\)", line)
    try:
        if groups:  # IntVect form (2,2,2) per level
            vecs = [[int(x) for x in g.split(",")] for g in groups]
            if any(len(set(v)) != 1 for v in vecs[:need]):
                raise lines.error(f"anisotropic refinement ratios {line.strip()!r} not supported")
            vals = [v[0] for v in vecs]
        else:
            vals = [int(x) for x in line.split()]
    except ValueError:
        raise lines.error(f"expected refinement ratios (integers), found {line[:80]!r}") from None
    if len(vals) < need:
        raise lines.error(f"{len(vals)} refinement ratios for {need + 1} levels: {line[:80]!r}")
    for i, r in enumerate(vals[:need]):
        if r < 2:
            raise lines.error(f"refinement ratio {r} of level {i} is not an integer >= 2")
    return vals[:need]  # AMReX may list one more than the finest level needs


@reader
def read_header(path: str | os.PathLike, max_level: int | None = None) -> PlotfileHeader:
    """Parse Header and the Cell_H of levels <= max_level; no data is read."""
    folder = Path(path)
    if folder.name == "Header" and folder.is_file():
        folder = folder.parent
    lines = Lines(folder / "Header")
    version = lines.next("version string").strip()
    if not version or " " in version or len(version) > 64:
        raise lines.error(f"not a plotfile version string: {version[:80]!r}")
    nvars = lines.int("number of fields", 1, MAX_FIELDS)
    fields = [lines.next(f"name of field {i}").strip() for i in range(nvars)]
    if any(not f for f in fields) or len(set(fields)) != len(fields):
        raise lines.error(f"field names empty or repeated: {fields[:20]}")
    ndim = lines.int("dimension", 1, 3)
    if ndim != 3:
        raise lines.error(f"{ndim}-dimensional plotfile; only 3D is supported")
    time = lines.floats("time", 1)[0]
    finest = lines.int("finest level", 0, MAX_LEVELS - 1)
    prob_lo = lines.floats("prob_lo", 3)
    prob_hi = lines.floats("prob_hi", 3)
    ratios = _parse_ratios(lines, finest)
    dom_line = lines.next("level domains")
    doms = [_parse_box(lines, m.group(0), "domain") for m in _BOX.finditer(dom_line)]
    if len(doms) < finest + 1:
        raise lines.error(f"{len(doms)} level domains for {finest + 1} levels")
    lines.next("level steps")
    dx = [lines.floats(f"cell size of level {lev}", 3) for lev in range(finest + 1)]
    if any(d <= 0 for row in dx for d in row):
        raise lines.error("cell sizes must be positive")
    coord = lines.int("coordinate system", 0, 2)
    if coord != 0:
        raise lines.error(f"coordinate system {coord} (not Cartesian) is not supported")
    lines.int("boundary width", 0, 1000)
    header = PlotfileHeader(
        folder, version, fields, time, finest, prob_lo, prob_hi, ratios, doms[: finest + 1], dx
    )
    last = finest if max_level is None else min(finest, max(0, int(max_level)))
    for lev in range(last + 1):
        head = lines.next(f"level {lev} header (level, grids, time)").split()
        try:
            lev_in, ngrids = int(head[0]), int(head[1])
        except (ValueError, IndexError):
            raise lines.error(f"expected 'level ngrids time' for level {lev}") from None
        if lev_in != lev or not 1 <= ngrids <= MAX_BOXES:
            raise lines.error(f"expected level {lev} with 1..{MAX_BOXES} grids, found {head}")
        lines.next(f"level {lev} step")
        if lines.pos + 3 * ngrids > len(lines.lines):
            raise fail(lines.path, f"level {lev}: ends early ({ngrids} grids claimed)")
        lines.pos += 3 * ngrids  # physical grid bounds; Cell_H holds the exact indices
        rel = lines.next(f"level {lev} data path").strip()
        cell_h = (folder / (rel + "_H")).resolve()
        if folder.resolve() not in cell_h.parents:
            raise lines.error(f"level {lev} data path {rel!r} leaves the plotfile folder")
        level = read_cell_h(cell_h, lev, len(fields), ngrids)
        if len(level.boxes) != ngrids:
            raise fail(
                cell_h, f"level {lev}: {len(level.boxes)} boxes, but the Header says {ngrids}"
            )
        header.levels.append(level)
    return header


def _minmax_block(lines: Lines, n: int, ncomp: int, what: str) -> np.ndarray | None:
    while lines.pos < len(lines.lines) and not lines.lines[lines.pos].strip():
        lines.pos += 1
    if lines.pos >= len(lines.lines):
        return None
    head = lines.next(f"{what} count").replace(",", " ").split()
    if head != [str(n), str(ncomp)]:
        raise lines.error(f"{what} block should start with '{n},{ncomp}', found {head}")
    if lines.pos + n > len(lines.lines):
        raise fail(lines.path, f"ends early inside the {what} block")
    text = " ".join(lines.lines[lines.pos : lines.pos + n]).replace(",", " ")
    lines.pos += n
    try:
        vals = np.array(text.split(), dtype=np.float64)
    except ValueError:
        raise lines.error(f"{what} block holds non-numbers") from None
    if vals.size != n * ncomp:
        raise lines.error(f"{what} block holds {vals.size} numbers, expected {n * ncomp}")
    return vals.reshape(n, ncomp)


def cell_h_limit(ngrids: int, ncomp: int) -> int:
    """Most bytes a Cell_H of ngrids boxes and ncomp components can need: a box line and a
    FabOnDisk line (each well under 200 bytes with 2^60 indices) and a min and a max line
    of ncomp numbers (at most 30 characters each) per box, plus the short head."""
    return 4096 + ngrids * (400 + 2 * 32 * ncomp)


def read_cell_h(path: Path, level: int, nfields: int, ngrids: int | None = None) -> PlotfileLevel:
    """Parse one Level_N/Cell_H (VisMF header version 1); with ngrids (the Header's box
    count) the file is refused if it is larger than such a Cell_H can be."""
    limit = cell_h_limit(ngrids, nfields) if ngrids is not None else None
    lines = Lines(path, limit=limit)
    version = lines.int("VisMF version", 0, 100)
    if version != 1:
        raise lines.error(f"VisMF header version {version} not supported (plotfiles use 1)")
    lines.int("'how' flag", 0, 100)
    ncomp = lines.int("number of components", 1, MAX_FIELDS)
    if ncomp != nfields:
        raise lines.error(f"{ncomp} components, but the Header lists {nfields} fields")
    nghost = lines.int("number of ghost cells", 0, 1000)
    head = lines.next("BoxArray start '(n 0'").strip()
    m = re.fullmatch(r"\(\s*(\d+)\s+\d+", head)
    if not m:
        raise lines.error(f"expected BoxArray start like '(8 0', found {head[:80]!r}")
    n = int(m.group(1))
    if not 1 <= n <= MAX_BOXES or lines.pos + n > len(lines.lines):
        raise fail(path, f"level {level}: claims {n} boxes, the file cannot hold them")
    boxes = _parse_boxes_fast(lines, n)
    if boxes is None:  # something is off: the line-by-line parse names the bad box
        boxes = [_parse_box(lines, lines.next("box"), f"box {i}") for i in range(n)]
    if lines.next("')' after the boxes").strip() != ")":
        raise lines.error("expected ')' after the boxes")
    nfab = lines.int("number of FABs", 0, MAX_BOXES)
    if nfab != n:
        raise lines.error(f"{nfab} FabOnDisk entries for {n} boxes")
    if lines.pos + n > len(lines.lines):
        raise fail(path, f"ends early: {n} FabOnDisk lines claimed")
    files, offsets = _fab_lines_fast(lines, n)
    for i in range(n if not files else 0):  # line by line only to name a bad line
        parts = lines.next("FabOnDisk").split()
        if len(parts) != 3 or parts[0] != "FabOnDisk:" or not parts[2].isdigit():
            raise lines.error(f"box {i}: expected 'FabOnDisk: <file> <offset>', found {parts}")
        if "/" in parts[1] or "\\" in parts[1] or parts[1] in (".", ".."):
            raise lines.error(f"box {i}: data file name {parts[1]!r} is not a plain name")
        files.append(parts[1])
        offsets.append(int(parts[2]))
    arr = np.array(boxes, dtype=np.int64).reshape(n, 2, 3)
    if np.any(arr[:, 1] < arr[:, 0]):
        bad = int(np.argmax(np.any(arr[:, 1] < arr[:, 0], axis=1)))
        raise fail(path, f"level {level} box {bad}: empty box (hi < lo)")
    mins = _minmax_block(lines, n, ncomp, "minima")
    maxs = _minmax_block(lines, n, ncomp, "maxima") if mins is not None else None
    return PlotfileLevel(level, path, ncomp, nghost, arr, files, offsets, mins, maxs)


def _fab_dtype(src: str, m: re.Match) -> np.dtype:
    nfmt = [int(x) for x in m.group(2).split()]
    nbytes = int(m.group(3))
    order = [int(x) for x in m.group(4).split()]
    if int(m.group(1)) != 8 or len(nfmt) != 8 or nbytes not in (4, 8) or len(order) != nbytes:
        raise fail(src, f"unsupported real descriptor {m.group(0)[:60]!r}")
    if nfmt[0] != 8 * nbytes or (nbytes == 8 and nfmt[:3] != [64, 11, 52]):
        raise fail(src, f"real format {nfmt} is not IEEE float{8 * nbytes}")
    if nbytes == 4 and nfmt[:3] != [32, 8, 23]:
        raise fail(src, f"real format {nfmt} is not IEEE float32")
    if order == list(range(nbytes, 0, -1)):
        return np.dtype(f"<f{nbytes}")
    if order == list(range(1, nbytes + 1)):
        return np.dtype(f">f{nbytes}")
    raise fail(src, f"byte order {order} is neither little- nor big-endian")


def read_fab_header(
    f: BinaryIO,
    size: int,
    offset: int,
    ncomp_expected: int,
    lo: Sequence[int],
    hi: Sequence[int],
    at: str,
    path: Path,
) -> tuple[np.dtype, np.ndarray, np.ndarray, int, int]:
    """Parse and check the FAB header at `offset` of the open data file `f` (`size`
    bytes) for box lo..hi: (dtype, FAB lo, FAB hi, components, offset of its data)."""
    if offset >= size:
        raise fail(at, f"offset {offset} is beyond the end of {path.name} ({size} bytes)")
    f.seek(offset)
    head = f.read(min(_FAB_LINE_MAX, size - offset))
    nl = head.find(b"\n")
    m = _FAB.match(head[:nl].rstrip(b"\r")) if nl >= 0 else None
    if m is None:
        raise fail(at, f"no FAB header at offset {offset} of {path.name}: {head[:40]!r}")
    dtype = _fab_dtype(f"{at}: {path.name}", m)
    g = [int(x) for x in m.groups()[4:]]
    flo, fhi, ncomp = np.array(g[0:3]), np.array(g[3:6]), g[9]
    if any(g[6:9]):
        raise fail(at, f"FAB in {path.name} is not cell-centred")
    if ncomp != ncomp_expected:
        raise fail(at, f"FAB in {path.name} has {ncomp} components, Cell_H says {ncomp_expected}")
    if any(abs(v) > MAX_INDEX for v in g[:6]):
        raise fail(at, f"FAB box in {path.name} has indices beyond 2^60")
    if np.any(flo > np.asarray(lo)) or np.any(fhi < np.asarray(hi)):
        raise fail(at, f"FAB box {box_str(flo, fhi)} in {path.name} does not hold the box")
    return dtype, flo, fhi, ncomp, offset + nl + 1


class _FabReader:
    """Reads one field of one box; keeps data files open while a level is read."""

    def __init__(self) -> None:
        self.handles: dict[Path, object] = {}
        self.sizes: dict[Path, int] = {}
        self.starts: dict[Path, list[int]] = {}  # sorted FAB offsets in each data file

    def _next_start(self, lev: PlotfileLevel, path: Path, offset: int, size: int) -> int:
        """Where the next FAB after `offset` starts in the file (its size if none)."""
        if path not in self.starts:
            self.starts[path] = sorted(
                o for f, o in zip(lev.files, lev.offsets, strict=True) if f == path.name
            )
        starts = self.starts[path]
        i = bisect.bisect_right(starts, offset)
        return starts[i] if i < len(starts) else size

    def close(self) -> None:
        for f in self.handles.values():
            f.close()
        self.handles.clear()

    def _open(self, path: Path):  # noqa: ANN202
        if path not in self.handles:
            self.sizes[path] = file_size(path)
            try:
                self.handles[path] = open(path, "rb")  # noqa: SIM115
            except OSError as e:
                raise fail(path, f"cannot open: {e.strerror or e}") from None
        return self.handles[path], self.sizes[path]

    def read(
        self, lev: PlotfileLevel, b: int, comp: int, source: str, storage: str = "float64"
    ) -> np.ndarray:
        lo, hi = lev.boxes[b]
        at = where(source, lev.level, b, lo, hi)
        path = lev.cell_h.parent / lev.files[b]
        if not path.exists():
            raise fail(at, f"data file {path} does not exist")
        f, size = self._open(path)
        offset = lev.offsets[b]
        dtype, flo, fhi, ncomp, start = read_fab_header(
            f, size, offset, lev.ncomp, lo, hi, at, path
        )
        shape = tuple(int(v) for v in fhi - flo + 1)
        ncells = shape[0] * shape[1] * shape[2]
        need = start + ncomp * ncells * dtype.itemsize
        if need > size:
            raise fail(
                at,
                f"{path.name} is truncated: the FAB needs bytes up to {need}, the file has {size}",
            )
        nxt = self._next_start(lev, path, offset, size)
        if need > nxt:
            raise fail(
                at,
                f"the FAB in {path.name} claims {dtype.itemsize}-byte reals, so its data would "
                f"end at byte {need}, past the next FAB (or the file's end) at {nxt}",
            )
        if dtype.itemsize == 4 and nxt - start == 2 * (need - start):
            raise fail(
                at,
                f"the FAB header in {path.name} claims float32, but the space up to the next "
                f"FAB (or the file's end) holds exactly twice that: the data is float64",
            )
        f.seek(start + comp * ncells * dtype.itemsize)
        raw = np.fromfile(f, dtype=dtype, count=ncells)
        if raw.size != ncells:
            raise fail(at, f"{path.name}: short read ({raw.size} of {ncells} values)")
        block = raw.reshape(shape, order="F")
        s = tuple(slice(int(a), int(b) + 1) for a, b in zip(lo - flo, hi - flo, strict=True))
        out = as_values(block[s], storage)
        exact_box = lev.nghost == 0 and np.array_equal(flo, lo) and np.array_equal(fhi, hi)
        if exact_box and lev.mins is not None and lev.maxs is not None:
            _check_min_max(at, path.name, out, lev.mins[b, comp], lev.maxs[b, comp])
        return out


def _check_min_max(at: str, name: str, data: np.ndarray, lo: float, hi: float) -> None:
    """The values must span what Cell_H records for the box: a wrong real format or
    byte order in the FAB header would otherwise load garbage without a word."""
    finite = data[np.isfinite(data)]
    if finite.size == 0 or not (np.isfinite(lo) and np.isfinite(hi)):
        return
    dmin, dmax = float(finite.min()), float(finite.max())
    # Cell_H prints 17 digits (older writers fewer): allow 1e-5 of the box's magnitude.
    tol = 1e-5 * max(abs(lo), abs(hi), abs(dmin), abs(dmax)) + 1e-300
    if abs(dmin - lo) > tol or abs(dmax - hi) > tol:
        raise fail(
            at,
            f"values in {name} span [{dmin:.6g}, {dmax:.6g}], but Cell_H records "
            f"[{lo:.6g}, {hi:.6g}] for this box: the FAB header's real format or byte order "
            "does not match its data",
        )


def _check_geometry(header: PlotfileHeader, source: str) -> None:
    """prob_lo/hi, the level domains and dx must tell the same story."""
    lo, hi = np.array(header.domains[0][0]), np.array(header.domains[0][1])
    if np.any(hi < lo):
        raise fail(source, f"level-0 domain {box_str(lo, hi)} is empty")
    extent = np.array(header.prob_hi) - np.array(header.prob_lo)
    if not np.allclose(extent / (hi - lo + 1), header.dx[0], rtol=1e-6, atol=0):
        raise fail(
            source,
            f"level-0 cell size {header.dx[0]} does not match prob_lo {header.prob_lo}, "
            f"prob_hi {header.prob_hi} and the domain {box_str(lo, hi)}",
        )
    r = 1
    for lev in range(1, len(header.levels)):
        r *= header.ratios[lev - 1]
        want_lo, want_hi = lo * r, (hi + 1) * r - 1
        got_lo, got_hi = header.domains[lev]
        if list(want_lo) != list(got_lo) or list(want_hi) != list(got_hi):
            raise fail(
                source,
                f"level {lev}: domain {box_str(got_lo, got_hi)} is not the level-0 domain "
                f"refined by {r} ({box_str(want_lo, want_hi)})",
            )


@reader
def read_plotfile(
    path: str | os.PathLike,
    field: str | int | None = None,
    max_level: int | None = None,
    *,
    dtype: str = "float64",
) -> Hierarchy:
    """Load one field of a plotfile (folder or its Header) up to max_level, stored as
    dtype ('float64' or 'float32'; a float32 plotfile's values are then kept as they are)."""
    header = read_header(path, max_level)
    source = str(header.path)
    dtype = value_dtype(source, dtype)
    comp = choose_field(source, header.fields, field)
    dx0 = header.dx[0]
    _check_geometry(header, source)
    for lev in range(1, len(header.levels)):
        want = np.array(header.dx[lev - 1]) / header.ratios[lev - 1]
        if not np.allclose(header.dx[lev], want, rtol=1e-6, atol=0):
            raise fail(
                source,
                f"level {lev}: cell size {header.dx[lev]} does not match ratio "
                f"{header.ratios[lev - 1]} of level {lev - 1}",
            )
    dom_lo, dom_hi = header.domains[0]
    origin = [header.prob_lo[a] - dom_lo[a] * dx0[a] for a in range(3)]
    reader = _FabReader()

    def boxes() -> Iterator[tuple]:  # read as the core copies them: one box alive at a time
        for lev in header.levels:
            for b in range(len(lev.boxes)):
                data = reader.read(lev, b, comp, source, dtype)
                yield (lev.level, tuple(lev.boxes[b, 0]), tuple(lev.boxes[b, 1]), data)

    try:
        return build(
            boxes(),
            origin=origin,
            dx0=dx0,
            ratios=header.ratios,
            domain=(dom_lo, dom_hi),
            source=source,
            field=header.fields[comp],
            fields=header.fields,
            time=header.time,
            dtype=dtype,
            num_levels=len(header.levels),
            cells=cells_hint([lev.boxes for lev in header.levels]),
        )
    finally:
        reader.close()


# --------------------------------------------------------------------------- writing


def _fab_descriptor(dtype: np.dtype) -> str:
    n = dtype.itemsize
    fmt = "(64 11 52 0 1 12 0 1023)" if n == 8 else "(32 8 23 0 1 9 0 127)"
    big = dtype.byteorder == ">" or (dtype.byteorder == "=" and np.little_endian is False)
    order = range(1, n + 1) if big else range(n, 0, -1)
    return f"((8, {fmt}),({n}, ({' '.join(str(i) for i in order)})))"


def _ivec(v: Sequence[int]) -> str:
    return "(" + ",".join(str(int(x)) for x in v) + ")"


def _as_components(arrays: object, names: list[str] | None, where_: str):  # noqa: ANN202
    """One box's data as a list of (nx, ny, nz) arrays, one per field, and the names."""
    if isinstance(arrays, Mapping):
        keys = list(arrays.keys()) if names is None else names
        return [np.asarray(arrays[k], dtype=np.float64) for k in keys], keys
    a = np.asarray(arrays, dtype=np.float64)
    if a.ndim == 3:
        return [a], names or ["value"]
    if a.ndim == 4:
        return [a[..., c] for c in range(a.shape[3])], names or [
            f"value{c}" for c in range(a.shape[3])
        ]
    raise ValueError(f"{where_}: data must be (nx, ny, nz) or (nx, ny, nz, ncomp)")


def write_plotfile(
    data: Hierarchy | Sequence,
    path: str | os.PathLike,
    *,
    fields: Sequence[str] | None = None,
    origin: Sequence[float] | float = 0.0,
    dx0: Sequence[float] | float = 1.0,
    ratios: Sequence[int] = (),
    domain: tuple[Sequence[int], Sequence[int]] | None = None,
    time: float | None = None,
    dtype: str | np.dtype = "<f8",
    boxes_per_file: int | None = None,
    validate: bool = True,
) -> Path:
    """Write an AMReX plotfile folder (readable by AMReX tools, yt and amrstitch).

    data is a Hierarchy (its one field; origin, dx0, ratios, domain and time come from
    it) or a list of (level, lo, hi, arrays) with inclusive lo/hi in the level's
    indices and arrays either one (nx, ny, nz) array, an (nx, ny, nz, ncomp) array or a
    mapping name -> (nx, ny, nz) array (all boxes the same fields). dtype chooses the
    stored reals ('<f8' default, '>f8', '<f4', '>f4'); boxes_per_file spreads a level
    over several Cell_D files. With validate (default) the hierarchy is checked with
    amrstitch's rules first. Returns the folder path.
    """
    dt = np.dtype(dtype)
    if dt.kind != "f" or dt.itemsize not in (4, 8):
        raise ValueError(f"dtype {dtype} is not float32 or float64")
    if isinstance(data, Hierarchy):
        h = data
        origin, dx0, ratios = h.origin, h.dx(0), list(h.ratios)
        domain = h.domain(0)
        time = h.time if time is None else time
        names = [h.field] if fields is None else list(fields)
        items = []
        for lev in range(h.num_levels):
            bx = h.boxes(lev)
            for b in range(len(bx)):
                items.append((lev, bx[b, 0], bx[b, 1], [np.asarray(h.data(lev, b))]))
    else:
        items, names = [], None if fields is None else list(fields)
        for i, (lev, lo, hi, arrays) in enumerate(data):
            comps, names = _as_components(arrays, names, f"box {i}")
            items.append((int(lev), np.asarray(lo), np.asarray(hi), comps))
        if not items:
            raise ValueError("no boxes to write")
        names = list(names)
    origin = np.broadcast_to(np.asarray(origin, dtype=np.float64), (3,))
    dx0 = np.broadcast_to(np.asarray(dx0, dtype=np.float64), (3,))
    time = 0.0 if time is None else float(time)
    finest = max(it[0] for it in items)
    ratios = [int(r) for r in ratios][:finest]
    if len(ratios) < finest:
        raise ValueError(f"{finest + 1} levels need {finest} ratios, got {len(ratios)}")
    for i, (_lev, lo, hi, comps) in enumerate(items):
        if len(comps) != len(names):
            raise ValueError(f"box {i}: {len(comps)} components for {len(names)} fields")
        for c in comps:
            if c.shape != tuple(int(v) for v in hi - lo + 1):
                raise ValueError(f"box {i}: array shape {c.shape} does not match the box")
    if domain is None:
        l0 = np.array([[it[1], it[2]] for it in items if it[0] == 0])
        domain = (l0[:, 0].min(axis=0), l0[:, 1].max(axis=0))
    dlo, dhi = np.asarray(domain[0], dtype=np.int64), np.asarray(domain[1], dtype=np.int64)
    if validate and not isinstance(data, Hierarchy):
        build(
            [(lev, tuple(lo), tuple(hi), comps[0]) for lev, lo, hi, comps in items],
            origin=origin,
            dx0=dx0,
            ratios=ratios,
            domain=(dlo, dhi),
            source=str(path),
            field=names[0],
            fields=names,
            time=time,
        )
    folder = Path(path)
    folder.mkdir(parents=True, exist_ok=True)
    cum = np.cumprod([1] + ratios)
    dxs = [dx0 / cum[lev] for lev in range(finest + 1)]
    prob_lo = origin + dlo * dx0
    prob_hi = origin + (dhi + 1) * dx0
    r = repr
    out = ["HyperCLaw-V1.1", str(len(names)), *names, "3", r(time), str(finest)]
    out.append(" ".join(r(float(v)) for v in prob_lo))
    out.append(" ".join(r(float(v)) for v in prob_hi))
    out.append(" ".join(str(v) for v in ratios))
    out.append(
        " ".join(
            f"({_ivec(dlo * cum[lev])} {_ivec((dhi + 1) * cum[lev] - 1)} (0,0,0))"
            for lev in range(finest + 1)
        )
    )
    out.append(" ".join("0" for _ in range(finest + 1)))
    out += [" ".join(r(float(v)) for v in dxs[lev]) for lev in range(finest + 1)]
    out += ["0", "0"]
    for lev in range(finest + 1):
        mine = [it for it in items if it[0] == lev]
        out.append(f"{lev} {len(mine)} {r(time)}")
        out.append("0")
        for _, lo, hi, _ in mine:
            for a in range(3):
                x0 = origin[a] + lo[a] * dxs[lev][a]
                x1 = origin[a] + (hi[a] + 1) * dxs[lev][a]
                out.append(f"{r(float(x0))} {r(float(x1))}")
        out.append(f"Level_{lev}/Cell")
        _write_level(folder / f"Level_{lev}", mine, len(names), dt, boxes_per_file)
    (folder / "Header").write_text("\n".join(out) + "\n")
    return folder


def _write_level(
    folder: Path, items: list, ncomp: int, dt: np.dtype, boxes_per_file: int | None
) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    per = len(items) if not boxes_per_file else max(1, int(boxes_per_file))
    desc = _fab_descriptor(dt)
    fab_lines, mins, maxs = [], [], []
    handle, name = None, None
    try:
        for i, (_, lo, hi, comps) in enumerate(items):
            if i % per == 0:
                if handle:
                    handle.close()
                name = f"Cell_D_{i // per:05d}"
                handle = open(folder / name, "wb")  # noqa: SIM115
            fab_lines.append(f"FabOnDisk: {name} {handle.tell()}")
            handle.write(f"FAB {desc}({_ivec(lo)} {_ivec(hi)} (0,0,0)) {ncomp}\n".encode())
            stored = [np.asarray(c, dtype=dt) for c in comps]
            for c in stored:
                handle.write(c.tobytes(order="F"))
            comps = stored  # min/max of what is stored, as AMReX does
            mins.append(",".join(f"{float(np.nanmin(c)):.16e}" for c in comps) + ",")
            maxs.append(",".join(f"{float(np.nanmax(c)):.16e}" for c in comps) + ",")
    finally:
        if handle:
            handle.close()
    n = len(items)
    h = ["1", "1", str(ncomp), "0", f"({n} 0"]
    h += [f"({_ivec(lo)} {_ivec(hi)} (0,0,0))" for _, lo, hi, _ in items]
    h += [")", str(n), *fab_lines, "", f"{n},{ncomp}", *mins, "", f"{n},{ncomp}", *maxs]
    (folder / "Cell_H").write_text("\n".join(h) + "\n")
