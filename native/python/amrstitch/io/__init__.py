"""Readers and writers for AMR files; ``load`` picks the format from the path.

Formats:
- AMReX / BoxLib plotfile: the folder, or its ``Header`` file (module ``plotfile``).
- AMRClaw frame: ``fort.tNNNN``, ``fort.qNNNN`` or ``fort.bNNNN`` (module ``amrclaw``).
- amrstitch ``.npz`` (module ``npz``; format documented there).

Every reader reads only the chosen field (default: the file's first field; for AMRClaw
component 0, which is density in the Euler examples) and only levels <= max_level, and
raises amrstitch.HierarchyError naming the file (and level and box) on bad input. The
returned Hierarchy reports what it holds in ``memory_bytes``. ``dtype="float32"`` stores
the values in half the memory (see ``load``). Plotfiles and binary AMRClaw frames are read
box by box as the core copies them, so only one box's array is alive beside the
hierarchy.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

from .._core import Hierarchy
from ._common import fail, reader, regular_size, value_dtype
from .amrclaw import field_names, read_amrclaw, read_amrclaw_grids, write_amrclaw
from .npz import read_npz, save_npz
from .plotfile import read_header, read_plotfile, write_plotfile

_CLAW = re.compile(r"fort\.[tqb]\d+")


@reader
def detect_format(path: str | os.PathLike) -> str:
    """'plotfile', 'amrclaw' or 'npz' for a path, or HierarchyError."""
    p = Path(path)
    if not p.exists():
        raise fail(p, "no such file or folder")
    if _CLAW.fullmatch(p.name):  # even when it is not a file: the reader says what is wrong
        return "amrclaw"
    if p.is_dir():
        if (p / "Header").exists():  # whether it is readable, read_header says
            return "plotfile"
        raise fail(p, "folder without a plotfile Header (give a plotfile folder or a file)")
    if p.name == "Header":
        return "plotfile"
    if _CLAW.fullmatch(p.name):
        return "amrclaw"
    if p.suffix.lower() == ".npz":
        return "npz"
    regular_size(p)  # reading the magic of a FIFO would block
    with open(p, "rb") as f:
        magic = f.read(4)
    if magic.startswith(b"PK"):
        return "npz"
    raise fail(p, "unknown format (expected a plotfile, fort.t/q/bNNNN or .npz)")


@reader
def describe(path: str | os.PathLike) -> dict:
    """What a file holds, from its headers only (no field data is converted).

    Returns {"format", "source", "fields", "time", "num_levels", "boxes_per_level",
    "ratios"}; useful to offer a field choice before loading.
    """
    kind = detect_format(path)
    if kind == "plotfile":
        h = read_header(path)
        boxes = [len(lev.boxes) for lev in h.levels]
        return dict(
            format=kind,
            source=str(h.path),
            fields=list(h.fields),
            time=h.time,
            num_levels=len(boxes),
            boxes_per_level=boxes,
            ratios=list(h.ratios),
        )
    if kind == "amrclaw":
        info, grids = read_amrclaw_grids(path, comp=0, max_level=-1)
        nlev = max(g.level for g in grids)
        boxes = [sum(1 for g in grids if g.level == lev + 1) for lev in range(nlev)]
        empty = [lev for lev in range(nlev) if boxes[lev] == 0]
        if empty:  # as load() says it: a level without grids between levels with grids
            raise fail(path, f"AMR level {empty[0] + 1} has no grids, but level {nlev} has some")
        dx = [next(g.dx[0] for g in grids if g.level == lev + 1) for lev in range(nlev)]
        return dict(
            format=kind,
            source=str(path),
            fields=field_names(info.meqn),
            time=info.time,
            num_levels=nlev,
            boxes_per_level=boxes,
            ratios=[int(round(dx[i] / dx[i + 1])) for i in range(nlev - 1)],
        )
    h = read_npz(path)
    return dict(
        format=kind,
        source=str(path),
        fields=list(h.fields),
        time=h.time,
        num_levels=h.num_levels,
        boxes_per_level=[h.num_boxes(lev) for lev in range(h.num_levels)],
        ratios=list(h.ratios),
    )


@reader
def load(
    path: str | os.PathLike,
    field: str | int | None = None,
    max_level: int | None = None,
    *,
    dtype: str = "float64",
) -> Hierarchy:
    """Load one field of an AMR file into a validated Hierarchy.

    path: plotfile folder or its Header, AMRClaw fort.t/q/bNNNN, or an amrstitch .npz.
    field: a name from the file (see ``Hierarchy.fields``), a component index, or None
    for the first field. max_level: highest level to read (None = all); finer levels
    are not read at all. dtype: how the values are stored, 'float64' (default) or
    'float32': half the values' memory; float64 data is rounded to float32 (a value
    beyond float32's range is an error naming its box), float32 data is kept exactly.
    Rendering computes in double either way: the image is that of the stored values.
    """
    if max_level is not None and int(max_level) < 0:
        raise fail(path, f"max_level {max_level} is negative")
    dtype = value_dtype(path, dtype)
    kind = detect_format(path)
    if kind == "plotfile":
        return read_plotfile(path, field, max_level, dtype=dtype)
    if kind == "amrclaw":
        return read_amrclaw(path, field, max_level, dtype=dtype)
    return read_npz(path, field, max_level, dtype=dtype)


__all__ = [
    "describe",
    "detect_format",
    "load",
    "read_amrclaw",
    "read_header",
    "read_npz",
    "read_plotfile",
    "save_npz",
    "write_amrclaw",
    "write_plotfile",
]
