"""Load only the part of a hierarchy a brick needs: the boxes (of every level) that meet
a region of level-0 cells, each cut to the region.

The region is the brick grown by its ghost layer. The returned Hierarchy keeps the whole
hierarchy's origin and cell size, so every cell centre in it is bit for bit the whole
hierarchy's, and its domain is the region, so boxes cut at the region's faces are at the
domain boundary (where proper nesting needs no coarse buffer).

For AMReX plotfiles only the needed bytes are read: the Cell_H headers give each box's
file and offset, and each box's field is memory-mapped and sliced, so only the pages
holding the region's rows are read. Other formats are loaded whole and cut
(`crop_hierarchy`), which suits files small enough for one machine.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np

from .._core import Hierarchy
from ..io import detect_format, load
from ..io._common import (
    as_values,
    build,
    cells_hint,
    choose_field,
    fail,
    file_size,
    value_dtype,
    where,
)
from ..io.plotfile import (
    PlotfileHeader,
    PlotfileLevel,
    _check_geometry,
    read_fab_header,
    read_header,
)
from .kdtree import Brick, Layout


def _scale(ratios: Sequence[int], levels: int) -> list[int]:
    out = [1]
    for r in list(ratios)[: levels - 1]:
        out.append(out[-1] * int(r))
    return out


def _cut(boxes: np.ndarray, region: Brick, s: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Indices of the boxes meeting the region (refined by s), and their cut lo/hi."""
    rlo = np.array(region.lo, dtype=np.int64) * s
    rhi = (np.array(region.hi, dtype=np.int64) + 1) * s - 1
    lo = np.maximum(boxes[:, 0], rlo)
    hi = np.minimum(boxes[:, 1], rhi)
    keep = np.flatnonzero(np.all(hi >= lo, axis=1))
    return keep, lo[keep], hi[keep]


def crop_hierarchy(h: Hierarchy, region: Brick) -> Hierarchy | None:
    """The part of an in-memory hierarchy inside `region` (None if nothing is there)."""
    nlev = h.num_levels
    scale = _scale(h.ratios, nlev)
    items = []
    for lev in range(nlev):
        keep, lo, hi = _cut(np.asarray(h.boxes(lev)), region, scale[lev])
        if len(keep) == 0:
            break
        origins = h.boxes(lev)[keep, 0]
        for b, blo, bhi, o in zip(keep, lo, hi, origins, strict=True):
            s = tuple(slice(int(blo[a] - o[a]), int(bhi[a] - o[a]) + 1) for a in range(3))
            part = np.asarray(h.data(lev, int(b)))[s]
            items.append((lev, tuple(int(v) for v in blo), tuple(int(v) for v in bhi), part))
    if not items:
        return None
    return Hierarchy.from_arrays(
        h.origin,
        h.dx(0),
        list(h.ratios),
        items,
        domain=(region.lo, region.hi),
        frame_corner=tuple(h.domain(0)[0]),  # the whole's frame: bit-identical geometry
        source=h.source,
        field=h.field,
        fields=list(h.fields),
        time=h.time,
        dtype=h.dtype,  # the whole's storage
    )


# ------------------------------------------------------------------------ plotfiles


def plotfile_layout(header: PlotfileHeader) -> Layout:
    """The k-d split's view of a plotfile, from its headers."""
    dx0 = header.dx[0]
    dom_lo, dom_hi = header.domains[0]
    origin = [header.prob_lo[a] - dom_lo[a] * dx0[a] for a in range(3)]
    return Layout(
        tuple(lev.boxes for lev in header.levels),
        tuple(int(r) for r in header.ratios),
        (tuple(int(v) for v in dom_lo), tuple(int(v) for v in dom_hi)),
        tuple(float(v) for v in origin),
        tuple(float(v) for v in dx0),
    )


def header_value_range(header: PlotfileHeader, comp: int) -> tuple[float, float] | None:
    """(min, max) of a field from the Cell_H min/max blocks, or None where absent."""
    mins, maxs = [], []
    for lev in header.levels:
        if lev.mins is None or lev.maxs is None:
            return None
        mins.append(np.nanmin(lev.mins[:, comp]))
        maxs.append(np.nanmax(lev.maxs[:, comp]))
    return float(min(mins)), float(max(maxs))


class _PartReader:
    """Reads the part of one box's field that a region needs, after checking its FAB."""

    def __init__(self) -> None:
        self.handles: dict[Path, tuple[object, int]] = {}
        self.bytes_read = 0

    def close(self) -> None:
        for f, _ in self.handles.values():
            f.close()
        self.handles.clear()

    def _open(self, path: Path, at: str) -> tuple[object, int]:
        if path not in self.handles:
            if not path.is_file():
                raise fail(at, f"data file {path} does not exist")
            size = file_size(path)
            try:
                self.handles[path] = (open(path, "rb"), size)  # noqa: SIM115
            except OSError as e:
                raise fail(path, f"cannot open: {e.strerror or e}") from None
        return self.handles[path]

    def read(
        self,
        lev: PlotfileLevel,
        b: int,
        comp: int,
        lo: np.ndarray,
        hi: np.ndarray,
        source: str,
        storage: str = "float64",
    ) -> np.ndarray:
        blo, bhi = lev.boxes[b]
        at = where(source, lev.level, b, blo, bhi)
        path = lev.cell_h.parent / lev.files[b]
        f, size = self._open(path, at)
        dtype, flo, fhi, ncomp, start = read_fab_header(
            f, size, lev.offsets[b], lev.ncomp, blo, bhi, at, path
        )
        nx, ny, nz = (int(v) for v in fhi - flo + 1)
        need = start + ncomp * nx * ny * nz * dtype.itemsize
        if need > size:
            raise fail(
                at,
                f"{path.name} is truncated: the FAB needs bytes up to {need}, the file has {size}",
            )
        # A read-only map of this field of the box: slicing it touches only the pages
        # that hold the region's rows (x runs fastest), the copy is all that stays.
        x, y, z = (slice(int(lo[a] - flo[a]), int(hi[a] - flo[a]) + 1) for a in range(3))
        try:
            field = np.memmap(
                path,
                dtype=dtype,
                mode="r",
                offset=start + comp * nx * ny * nz * dtype.itemsize,
                shape=(nx, ny, nz),
                order="F",
            )
            part = np.array(as_values(field[x, y, z], storage))
        except OSError as e:
            raise fail(at, f"cannot read {path.name}: {e.strerror or e}") from None
        del field
        self.bytes_read += part.size * dtype.itemsize
        return part


def read_plotfile_region(
    path: str | os.PathLike,
    region: Brick,
    field: str | int | None = None,
    max_level: int | None = None,
    header: PlotfileHeader | None = None,
    dtype: str = "float64",
) -> tuple[Hierarchy | None, int]:
    """The boxes of a plotfile meeting `region` (level-0 cells), cut to it, and the
    number of data bytes read. None when no box meets the region. dtype: the storage."""
    header = header or read_header(path, max_level)
    source = str(header.path)
    dtype = value_dtype(source, dtype)
    comp = choose_field(source, header.fields, field)
    _check_geometry(header, source)
    layout = plotfile_layout(header)
    scale = _scale(header.ratios, len(header.levels))
    parts = []  # per level meeting the region: (level, kept boxes, their cut lo and hi)
    for lev in header.levels:
        keep, lo, hi = _cut(lev.boxes, region, scale[lev.level])
        if len(keep) == 0:
            break  # properly nested: no finer box can meet the region either
        parts.append((lev, keep, lo, hi))
    reader = _PartReader()
    if not parts:
        return None, reader.bytes_read

    def items() -> Iterator[tuple]:  # read as the core copies them: one part alive at a time
        for lev, keep, lo, hi in parts:
            for b, blo, bhi in zip(keep, lo, hi, strict=True):
                data = reader.read(lev, int(b), comp, blo, bhi, source, dtype)
                yield (lev.level, tuple(int(v) for v in blo), tuple(int(v) for v in bhi), data)

    try:
        h = build(
            items(),
            origin=layout.origin,
            dx0=layout.dx0,
            ratios=header.ratios,
            domain=(region.lo, region.hi),
            frame_corner=tuple(layout.domain[0]),  # the whole's frame: bit-identical geometry
            source=source,
            field=header.fields[comp],
            fields=header.fields,
            time=header.time,
            dtype=dtype,
            num_levels=len(parts),
            cells=cells_hint([np.stack([lo, hi], axis=1) for _, _, lo, hi in parts]),
        )
    finally:
        reader.close()
    return h, reader.bytes_read


def load_region(
    path: str | os.PathLike,
    region: Brick,
    field: str | int | None = None,
    max_level: int | None = None,
    dtype: str = "float64",
) -> Hierarchy | None:
    """The part of any supported file inside `region`: plotfiles read only that part,
    other formats are loaded whole and cut. dtype: the storage (Hierarchy.from_arrays)."""
    if detect_format(path) == "plotfile":
        return read_plotfile_region(path, region, field, max_level, dtype=dtype)[0]
    return crop_hierarchy(load(path, field=field, max_level=max_level, dtype=dtype), region)
