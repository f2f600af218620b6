"""A dataset's layout from its headers only: fields, levels, boxes, geometry.

``read_layout(path)`` reads what a wireframe, a level table and a camera need without
converting any field data: for a plotfile the Header and the Cell_H files (which also
store every box's minimum and maximum of every field), for an AMRClaw frame the grid
headers of fort.q (the values between them are skipped, not parsed), for an amrstitch
.npz only the small arrays. A Layout answers ``boxes``, ``dx``, ``domain``, ``origin``
and ``num_levels`` like a Hierarchy, with the same box indices the reader will produce.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .io import detect_format
from .io._common import fail
from .io.amrclaw import _TOL, _domain, _ratios, field_names, frame_paths, read_amrclaw_grids
from .io.plotfile import _check_geometry, read_header

__all__ = ["Layout", "LevelGeometry", "read_layout"]


class LevelGeometry:
    """A Hierarchy's box and spacing accessors over the fields `level_boxes` (per level:
    (n, 2, 3) inclusive lo/hi), `ratios` and `dx0` of a header-only description."""

    level_boxes: Sequence[np.ndarray]
    ratios: Sequence[int]
    dx0: tuple[float, float, float]

    @property
    def num_levels(self) -> int:
        return len(self.level_boxes)

    def boxes(self, level: int) -> np.ndarray:
        return self.level_boxes[level]

    def num_boxes(self, level: int) -> int:
        return len(self.level_boxes[level])

    def refinement(self, level: int) -> int:
        """Product of the ratios from level 0 to `level`."""
        return int(np.prod(self.ratios[:level], dtype=np.int64)) if level else 1

    def dx(self, level: int) -> tuple[float, float, float]:
        r = self.refinement(level)
        return tuple(float(d) / r for d in self.dx0)  # type: ignore[return-value]


@dataclass(frozen=True)
class Layout(LevelGeometry):
    """Levels, boxes and geometry of a dataset (no field values)."""

    source: str
    format: str
    fields: list[str]
    time: float
    origin: tuple[float, float, float]
    dx0: tuple[float, float, float]
    ratios: list[int]
    domain0: tuple[tuple[int, int, int], tuple[int, int, int]]
    level_boxes: list[np.ndarray]  # per level: (n, 2, 3) int64 inclusive lo/hi
    # Per field (min, max) over all boxes where the headers store it (plotfiles).
    field_ranges: dict[str, tuple[float, float]] = field(default_factory=dict)

    def domain(self, level: int) -> tuple[tuple[int, ...], tuple[int, ...]]:
        r = self.refinement(level)
        lo, hi = np.array(self.domain0[0]), np.array(self.domain0[1])
        return tuple(int(v) for v in lo * r), tuple(int(v) for v in (hi + 1) * r - 1)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Physical lower and upper corners of the domain."""
        lo, hi = (np.asarray(v, dtype=np.float64) for v in self.domain0)
        dx, origin = np.asarray(self.dx0), np.asarray(self.origin)
        return origin + lo * dx, origin + (hi + 1) * dx


def _plotfile(path: str | os.PathLike, max_level: int | None) -> Layout:
    header = read_header(path, max_level)
    source = str(header.path)
    _check_geometry(header, source)
    dom_lo, dom_hi = header.domains[0]
    dx0 = header.dx[0]
    origin = tuple(header.prob_lo[a] - dom_lo[a] * dx0[a] for a in range(3))
    ranges: dict[str, tuple[float, float]] = {}
    levels = header.levels
    if levels and all(lev.mins is not None and lev.maxs is not None for lev in levels):
        mins = np.concatenate([lev.mins for lev in levels]).min(axis=0)
        maxs = np.concatenate([lev.maxs for lev in levels]).max(axis=0)
        ranges = {
            f: (float(a), float(b)) for f, a, b in zip(header.fields, mins, maxs, strict=True)
        }
    return Layout(
        source=source,
        format="plotfile",
        fields=list(header.fields),
        time=float(header.time),
        origin=origin,  # type: ignore[arg-type]
        dx0=tuple(float(d) for d in dx0),  # type: ignore[arg-type]
        ratios=list(header.ratios[: max(0, len(levels) - 1)]),
        domain0=(tuple(dom_lo), tuple(dom_hi)),  # type: ignore[arg-type]
        level_boxes=[lev.boxes for lev in levels],
        field_ranges=ranges,
    )


def _amrclaw(path: str | os.PathLike, max_level: int | None) -> Layout:
    folder, frame = frame_paths(path)
    # max_level=-1 makes the parser read every grid header and skip every value block.
    info, grids = read_amrclaw_grids(path, comp=0, max_level=-1)
    source = str(folder / f"fort.q{frame}")
    levels = sorted({g.level for g in grids})
    if levels != list(range(1, len(levels) + 1)):
        raise fail(source, f"AMR levels {levels} are not consecutive from 1")
    lower, dx0, dom_hi = _domain(folder, grids, source)
    dxs = [dx0] + [np.array(next(g.dx for g in grids if g.level == lev)) for lev in levels[1:]]
    ratios = _ratios(folder, dxs, source)
    last = len(levels) - 1 if max_level is None else min(len(levels) - 1, int(max_level))
    level_boxes = []
    for lev in range(last + 1):
        sel = [g for g in grids if g.level == lev + 1]
        corner = np.array([g.lower for g in sel], dtype=np.float64)
        size = np.array([g.n for g in sel], dtype=np.int64)
        idx = (corner - lower) / dxs[lev]
        lo = np.rint(idx)
        if np.any(np.abs(idx - lo) > _TOL):
            b = int(np.argmax(np.any(np.abs(idx - lo) > _TOL, axis=1)))
            raise fail(f"{source}: level {lev} box {b}", "corner is not on the level's lattice")
        lo = lo.astype(np.int64)
        level_boxes.append(np.stack([lo, lo + size - 1], axis=1))
    return Layout(
        source=source,
        format="amrclaw",
        fields=field_names(info.meqn),
        time=float(info.time),
        origin=tuple(float(v) for v in lower),  # type: ignore[arg-type]
        dx0=tuple(float(v) for v in dx0),  # type: ignore[arg-type]
        ratios=list(ratios[:last]),
        domain0=((0, 0, 0), tuple(int(v) for v in dom_hi)),  # type: ignore[arg-type]
        level_boxes=level_boxes,
    )


def _npz(path: str | os.PathLike, max_level: int | None) -> Layout:
    p = Path(path)
    try:  # an NpzFile reads a member only when asked: the values stay on disk
        with np.load(p, allow_pickle=False) as m:
            small = {k: m[k] for k in ("origin", "dx0", "ratios", "domain", "levels", "boxes",
                                       "field", "time") if k in m.files}  # fmt: skip
    except (OSError, ValueError, EOFError) as e:
        raise fail(p, f"not a valid .npz archive ({e})") from None
    missing = {"origin", "dx0", "ratios", "domain", "levels", "boxes", "field"} - small.keys()
    if missing:
        raise fail(p, f"missing array {sorted(missing)[0]!r} (not an amrstitch .npz file?)")
    levels = np.asarray(small["levels"], dtype=np.int64)
    boxes = np.asarray(small["boxes"], dtype=np.int64).reshape(-1, 2, 3)
    nlev = int(levels.max()) + 1 if levels.size else 0
    last = nlev - 1 if max_level is None else min(nlev - 1, int(max_level))
    domain = np.asarray(small["domain"], dtype=np.int64).reshape(2, 3)
    return Layout(
        source=str(p),
        format="npz",
        fields=[str(small["field"])],  # an .npz holds one field
        time=float(small.get("time", 0.0)),
        origin=tuple(float(v) for v in small["origin"]),  # type: ignore[arg-type]
        dx0=tuple(float(v) for v in small["dx0"]),  # type: ignore[arg-type]
        ratios=[int(r) for r in np.asarray(small["ratios"])[:last]],
        domain0=(tuple(int(v) for v in domain[0]), tuple(int(v) for v in domain[1])),  # type: ignore[arg-type]
        level_boxes=[boxes[levels == lev] for lev in range(last + 1)],
    )


def read_layout(path: str | os.PathLike, max_level: int | None = None) -> Layout:
    """The layout of a plotfile, AMRClaw frame or .npz, from headers only."""
    if max_level is not None and int(max_level) < 0:
        raise fail(path, f"max_level {max_level} is negative")
    kind = detect_format(path)
    if kind == "plotfile":
        return _plotfile(path, max_level)
    if kind == "amrclaw":
        return _amrclaw(path, max_level)
    return _npz(path, max_level)
