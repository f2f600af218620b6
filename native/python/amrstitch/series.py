"""Time series: the numbered steps a file belongs to, and a bounded cache of loaded steps.

A series is the set of siblings of one file that differ only in their number:

- AMReX plotfiles: folders ``<prefix>NNNNN`` (each with a Header) beside each other;
- AMRClaw: ``fort.qNNNN`` frames in one folder (each with its ``fort.tNNNN``);
- amrstitch ``.npz``: files ``<prefix>NNNN.npz`` in one folder.

Discovery only lists the folder; it reads no file. ``step_time`` reads one step's time
from its header (plotfile Header, fort.t, the npz's ``time`` member). ``StepCache``
loads steps on demand, keyed by (path, field, max_level, dtype), bounded by memory, and
reloads a step whose files changed on disk (size or modification time).
"""

from __future__ import annotations

import bisect
import math
import os
import re
import threading
import zipfile
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ._core import Hierarchy, HierarchyError, Mesh
from .io import detect_format, load
from .layout import LevelGeometry

__all__ = [
    "Outline",
    "Step",
    "StepCache",
    "default_cache_bytes",
    "discover",
    "read_outline",
    "signature",
    "step_files",
    "step_for_frame",
    "step_for_time",
    "step_time",
]

_NUMBERED = re.compile(r"^(.*?)(\d+)$")
_CLAW = re.compile(r"^fort\.[tqb](\d+)$")


@dataclass(frozen=True)
class Step:
    """One step of a series: its number in the name and the path ``load`` takes."""

    number: int
    path: str


def canonical_path(path: str | os.PathLike) -> Path:
    """The path a step is known by: a plotfile's folder (not its Header), an AMRClaw
    frame's fort.q file (not fort.t or fort.b), absolute."""
    p = Path(path).absolute()
    if p.name == "Header" and p.parent.is_dir():
        p = p.parent
    m = _CLAW.match(p.name)
    if m:
        p = p.with_name(f"fort.q{m.group(1)}")
    return Path(os.path.normpath(p))


def discover(path: str | os.PathLike) -> list[Step]:
    """The series `path` belongs to, ordered by number (the file alone if unnumbered).

    Raises HierarchyError naming the path if it does not exist or is not AMR data.
    """
    p = canonical_path(path)
    kind = detect_format(p)
    folder = p.parent
    if kind == "amrclaw":
        found = _numbered(folder, _CLAW, lambda e: e.name.startswith("fort.q") and e.is_file())
        # A frame needs its fort.t: a stray fort.q is not a step.
        found = [(n, q) for n, q in found if (folder / f"fort.t{q.name[6:]}").is_file()]
    else:
        m = _NUMBERED.match(p.stem if kind == "npz" else p.name)
        if m is None:
            return [Step(0, str(p))]
        prefix = re.escape(m.group(1))
        if kind == "plotfile":
            pattern = re.compile(rf"^{prefix}(\d+)$")
            found = _numbered(folder, pattern, lambda e: (Path(e.path) / "Header").is_file())
        else:
            pattern = re.compile(rf"^{prefix}(\d+){re.escape(p.suffix)}$")
            found = _numbered(folder, pattern, lambda e: e.is_file())
    steps = [Step(n, str(q)) for n, q in sorted(found, key=lambda item: (item[0], item[1].name))]
    return steps if any(s.path == str(p) for s in steps) else [Step(0, str(p))]


def _numbered(folder: Path, pattern: re.Pattern, accept: object) -> list[tuple[int, Path]]:
    out = []
    with os.scandir(folder) as entries:
        for entry in entries:
            m = pattern.match(entry.name)
            if m and accept(entry):
                out.append((int(m.group(1)), Path(entry.path)))
    return out


def step_time(path: str | os.PathLike) -> float:
    """A step's simulation time from its header alone (no field data is read)."""
    p = canonical_path(path)
    kind = detect_format(p)
    if kind == "amrclaw":
        from .io.amrclaw import read_fort_t

        return read_fort_t(p.with_name(f"fort.t{p.name[6:]}")).time
    if kind == "plotfile":
        return _plotfile_time(p / "Header")
    try:
        with zipfile.ZipFile(p) as z, z.open("time.npy") as f:
            return float(np.lib.format.read_array(f, allow_pickle=False))
    except (KeyError, ValueError, OSError, zipfile.BadZipFile) as exc:
        raise HierarchyError(f"{p}: no readable 'time' array ({exc})") from None


def _plotfile_time(header: Path) -> float:
    """The time line of a plotfile Header: version, nfields, the names, ndim, time."""
    try:
        with open(header, encoding="ascii", errors="replace") as f:
            f.readline()
            nfields = int(f.readline())
            if not 0 < nfields < 100_000:
                raise ValueError(f"{nfields} fields")
            for _ in range(nfields + 1):  # the names, then the dimension
                f.readline()
            time = float(f.readline().split()[0])
    except (ValueError, IndexError, OSError) as exc:
        raise HierarchyError(f"{header}: cannot read the time ({exc})") from None
    if not math.isfinite(time):
        raise HierarchyError(f"{header}: time {time} is not finite")
    return time


def step_for_frame(frame: float, num_steps: int, frame_start: int, frames_per_step: int) -> int:
    """The step shown at `frame`: one step every `frames_per_step` frames from
    `frame_start`; frames before the first step or after the last hold that step."""
    index = math.floor((frame - frame_start) / max(1, frames_per_step))
    return min(max(index, 0), num_steps - 1)


def step_for_time(time: float, times: list[float]) -> int:
    """The last step whose time is <= `time` (the first before it starts)."""
    scale = max(1.0, max((abs(t) for t in times), default=1.0))
    index = bisect.bisect_right(times, time + 1e-12 * scale) - 1
    return min(max(index, 0), len(times) - 1)


def step_files(path: str | os.PathLike) -> list[Path]:
    """The files whose contents make up a step (a plotfile: Header and its level folders)."""
    p = canonical_path(path)
    if p.is_dir():
        files = []
        for root, _dirs, names in os.walk(p):
            files += [Path(root) / n for n in names]
        return sorted(files)
    m = _CLAW.match(p.name)
    if m:
        number = m.group(1)
        return [q for q in (p.with_name(f"fort.{c}{number}") for c in "tqb") if q.exists()]
    return [p]


def signature(path: str | os.PathLike) -> tuple:
    """(name, size, mtime_ns) of every file of a step: changes when any is rewritten."""
    sig = []
    for f in step_files(path):
        try:
            st = f.stat()
        except OSError:
            continue  # vanished while listing: the load will report it
        sig.append((str(f), st.st_size, st.st_mtime_ns))
    return tuple(sig)


@dataclass(frozen=True)
class Outline(LevelGeometry):
    """A step's boxes and geometry without its data (what drawing the grids needs); the
    same accessors as a Hierarchy's."""

    origin: tuple[float, float, float]
    dx0: tuple[float, float, float]
    ratios: tuple[int, ...]
    level_boxes: tuple[np.ndarray, ...]  # per level: (n, 2, 3) inclusive lo/hi
    time: float


def read_outline(path: str | os.PathLike, max_level: int | None = None) -> Outline | None:
    """The step's boxes from its headers (plotfile Header and Cell_H, the npz's box
    arrays), or None for formats whose boxes need the data file read (AMRClaw)."""
    p = canonical_path(path)
    kind = detect_format(p)
    last = None if max_level is None else int(max_level)
    if kind == "plotfile":
        from .io.plotfile import read_header

        h = read_header(p, last)
        dx0 = tuple(float(v) for v in h.dx[0])
        origin = tuple(h.prob_lo[a] - h.domains[0][0][a] * dx0[a] for a in range(3))
        boxes = tuple(np.asarray(lev.boxes, dtype=np.int64) for lev in h.levels)
        return Outline(origin, dx0, tuple(h.ratios[: len(boxes) - 1]), boxes, float(h.time))
    if kind == "npz":
        try:
            with np.load(p, allow_pickle=False) as z:  # reads only the members named
                levels, boxes = np.asarray(z["levels"]), np.asarray(z["boxes"])
                origin, dx0 = np.asarray(z["origin"], float), np.asarray(z["dx0"], float)
                ratios, time = np.asarray(z["ratios"]).reshape(-1), float(z["time"])
        except (KeyError, ValueError, OSError, zipfile.BadZipFile) as exc:
            raise HierarchyError(f"{p}: cannot read the boxes ({exc})") from None
        count = int(levels.max()) + 1 if levels.size else 1
        count = count if last is None else min(count, last + 1)
        per_level = tuple(boxes[levels == lev].reshape(-1, 2, 3) for lev in range(count))
        ratio_list = tuple(int(r) for r in ratios[: count - 1])
        return Outline(tuple(origin), tuple(dx0), ratio_list, per_level, time)
    return None


def default_cache_bytes() -> int:
    """A quarter of the machine's physical memory (1 GiB where it cannot be read)."""
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") // 4
    except (ValueError, OSError, AttributeError):
        return 1 << 30


@dataclass
class _Entry:
    signature: tuple
    hierarchy: Hierarchy
    mesh: Mesh | None = None

    @property
    def nbytes(self) -> int:
        mesh = self.mesh.memory_bytes if self.mesh is not None else 0
        return int(self.hierarchy.memory_bytes) + int(mesh)


class StepCache:
    """Loaded steps (hierarchy and, once asked for, its mesh), least recently used
    dropped first when their memory passes `max_bytes`; the step asked for last is
    always kept. Thread-safe: a render thread and the UI thread may share it.

    Every access compares the step's files (size, mtime) with those it was loaded
    from and reloads if they differ, so a file rewritten on disk is picked up.
    """

    def __init__(self, max_bytes: int | None = None) -> None:
        self._max_bytes = default_cache_bytes() if max_bytes is None else int(max_bytes)
        self._entries: OrderedDict[tuple, _Entry] = OrderedDict()
        self._outlines: OrderedDict[tuple, tuple] = OrderedDict()  # headers only: tiny
        self._lock = threading.RLock()
        self.loads = 0  # how many times a step was read from disk (for tests and stats)

    @property
    def max_bytes(self) -> int:
        return self._max_bytes

    @max_bytes.setter
    def max_bytes(self, value: int) -> None:
        with self._lock:
            self._max_bytes = int(value)
            self._evict()

    @property
    def used_bytes(self) -> int:
        with self._lock:
            return sum(e.nbytes for e in {id(e): e for e in self._entries.values()}.values())

    def hierarchy(
        self,
        path: str | os.PathLike,
        field: str | None = None,
        max_level: int | None = None,
        dtype: str = "float64",
    ) -> Hierarchy:
        """The step's Hierarchy stored as dtype (load()'s), loaded on first use or when
        its files changed."""
        return self._entry(path, field, max_level, dtype).hierarchy

    def mesh(
        self,
        path: str | os.PathLike,
        field: str | None = None,
        max_level: int | None = None,
        dtype: str = "float64",
    ) -> Mesh:
        """The step's Mesh (built once per loaded hierarchy)."""
        with self._lock:
            entry = self._entry(path, field, max_level, dtype)
            if entry.mesh is None:
                entry.mesh = Mesh(entry.hierarchy)
                self._evict()
            return entry.mesh

    def outline(self, path: str | os.PathLike, max_level: int | None = None) -> object:
        """The step's boxes: a cached Hierarchy of it if there is one, else its headers
        (kept, checked against the files like the steps), else it is loaded."""
        p = str(canonical_path(path))
        level = None if max_level is None else int(max_level)
        with self._lock:
            for (kp, _field, kl, _dtype), entry in self._entries.items():
                if kp == p and kl == level and entry.signature == signature(p):
                    return entry.hierarchy
            sig = signature(p)
            known = self._outlines.get((p, level))
            if known is not None and known[0] == sig:
                return known[1]
        outline = read_outline(p, level)
        if outline is None:
            return self.hierarchy(p, None, level)
        with self._lock:
            self._outlines[(p, level)] = (sig, outline)
            while len(self._outlines) > 1024:
                self._outlines.popitem(last=False)
        return outline

    def keys(self) -> dict[tuple, bool]:
        """{(path, field, max_level, dtype): mesh built} for every cached step, oldest
        first."""
        with self._lock:
            return {k: e.mesh is not None for k, e in self._entries.items()}

    def invalidate(self, path: str | os.PathLike | None = None) -> int:
        """Forget one step (every field, max_level and dtype of it) or, without a path, all.
        Returns the number of keys dropped."""
        with self._lock:
            if path is None:
                count = len(self._entries)
                self._entries.clear()
                self._outlines.clear()
                return count
            target = str(canonical_path(path))
            for k in [k for k in self._outlines if k[0] == target]:
                del self._outlines[k]
            drop = [k for k in self._entries if k[0] == target]
            for k in drop:
                del self._entries[k]
            return len(drop)

    def _entry(
        self, path: str | os.PathLike, field: str | None, max_level: int | None, dtype: str
    ) -> _Entry:
        p = str(canonical_path(path))
        key = (p, field or None, None if max_level is None else int(max_level), dtype)
        with self._lock:
            sig = signature(p)
            entry = self._entries.get(key)
            if entry is not None and entry.signature != sig:
                self.invalidate(p)  # rewritten on disk: every field of it is stale
                entry = None
            if entry is None:
                if not sig:
                    raise HierarchyError(f"{p}: no such file or folder")
                entry = _Entry(sig, load(p, field=key[1], max_level=key[2], dtype=dtype))
                self.loads += 1
                self._entries[key] = entry
                # The default field answers for that field by name too (one entry).
                self._entries.setdefault((p, entry.hierarchy.field, key[2], dtype), entry)
            self._entries.move_to_end(key)
            self._evict(keep=entry)
            return entry

    def _evict(self, keep: _Entry | None = None) -> None:
        keep = keep or (next(reversed(self._entries.values())) if self._entries else None)
        while self.used_bytes > self._max_bytes:
            victim = next((k for k, e in self._entries.items() if e is not keep), None)
            if victim is None:
                return
            dropped = self._entries.pop(victim)
            for k in [k for k, e in self._entries.items() if e is dropped]:
                del self._entries[k]
