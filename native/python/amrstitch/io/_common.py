"""Helpers shared by the readers: error messages, a line cursor, size checks."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .._core import Hierarchy, HierarchyError

# Sanity bounds for numbers read from headers: anything larger is a corrupt file,
# and refusing early keeps a garbage header from driving a giant loop or allocation.
MAX_LEVELS = 64
MAX_FIELDS = 100_000
MAX_BOXES = 50_000_000


def fail(source: object, message: str) -> HierarchyError:
    """A HierarchyError whose message starts with the file it is about."""
    return HierarchyError(f"{source}: {message}")


def box_str(lo: Sequence[int], hi: Sequence[int]) -> str:
    """The same box notation as the C++ core: (lo)-(hi)."""
    return f"({','.join(str(int(v)) for v in lo)})-({','.join(str(int(v)) for v in hi)})"


def where(
    source: object,
    level: int,
    box: int | None = None,
    lo: Sequence[int] | None = None,
    hi: Sequence[int] | None = None,
) -> str:
    """'file: level L box B (lo)-(hi)' as in the core's messages."""
    s = f"{source}: level {level}"
    if box is not None:
        s += f" box {box}"
        if lo is not None:
            s += " " + box_str(lo, hi)
    return s


class Lines:
    """Cursor over the lines of a small text file, with errors naming file and line."""

    def __init__(self, path: Path, text: str | None = None) -> None:
        self.path = path
        if text is None:
            text = read_text(path)
        self.lines = text.splitlines()
        self.pos = 0

    def error(self, message: str) -> HierarchyError:
        return fail(self.path, f"line {self.pos}: {message}")

    def next(self, what: str) -> str:
        if self.pos >= len(self.lines):
            raise fail(self.path, f"ends early: expected {what} at line {self.pos + 1}")
        line = self.lines[self.pos]
        self.pos += 1
        return line

    def ints(self, what: str, count: int | None = None) -> list[int]:
        line = self.next(what)
        try:
            vals = [int(v) for v in line.split()]
        except ValueError:
            raise self.error(f"expected {what} (integers), found {line[:80]!r}") from None
        if count is not None and len(vals) != count:
            raise self.error(f"expected {count} integers for {what}, found {line[:80]!r}")
        return vals

    def int(self, what: str, lo: int = 0, hi: int = 2**62) -> int:
        v = self.ints(what, 1)[0]
        if not lo <= v <= hi:
            raise self.error(f"{what} = {v} is out of range [{lo}, {hi}]")
        return v

    def floats(self, what: str, count: int | None = None) -> list[float]:
        line = self.next(what)
        try:
            vals = [float(v) for v in line.replace(",", " ").split()]
        except ValueError:
            raise self.error(f"expected {what} (numbers), found {line[:80]!r}") from None
        if count is not None and len(vals) != count:
            raise self.error(f"expected {count} numbers for {what}, found {line[:80]!r}")
        if not all(np.isfinite(vals)):
            raise self.error(f"{what} is not finite: {line[:80]!r}")
        return vals


def read_text(path: Path, limit: int = 1 << 30) -> str:
    """Read a text header; refuse directories, missing files and absurd sizes."""
    try:
        size = os.path.getsize(path)
        if size > limit:
            raise fail(path, f"header file is {size} bytes, too large to be a header")
        with open(path, "rb") as f:
            data = f.read()
    except HierarchyError:
        raise
    except OSError as e:
        raise fail(path, f"cannot read: {e.strerror or e}") from None
    try:
        return data.decode("ascii")
    except UnicodeDecodeError as e:
        raise fail(path, f"not a text header (byte {e.start} is not ASCII)") from None


def file_size(path: Path) -> int:
    try:
        return os.path.getsize(path)
    except OSError as e:
        raise fail(path, f"cannot open: {e.strerror or e}") from None


def build(
    boxes: list[tuple[int, tuple[int, ...], tuple[int, ...], np.ndarray]],
    *,
    origin: Sequence[float],
    dx0: Sequence[float],
    ratios: Sequence[int],
    domain: tuple[Sequence[int], Sequence[int]],
    source: Path | str,
    field: str,
    fields: Sequence[str],
    time: float,
) -> Hierarchy:
    """Validate and build the Hierarchy (the C++ core checks everything else)."""
    nlev = 1 + max((b[0] for b in boxes), default=0)
    return Hierarchy.from_arrays(
        [float(v) for v in origin],
        [float(v) for v in dx0],
        [int(r) for r in list(ratios)[: nlev - 1]],
        boxes,
        domain=(tuple(int(v) for v in domain[0]), tuple(int(v) for v in domain[1])),
        source=str(source),
        field=field,
        fields=list(fields),
        time=float(time),
    )


def choose_field(source: object, fields: Sequence[str], field: str | int | None) -> int:
    """Index of the requested field: None = the first, a name, or an index."""
    if not fields:
        raise fail(source, "holds no fields")
    if field is None:
        return 0
    if isinstance(field, (int, np.integer)) and not isinstance(field, bool):
        if not 0 <= int(field) < len(fields):
            raise fail(source, f"field index {field} out of range ({len(fields)} fields)")
        return int(field)
    if field in fields:
        return list(fields).index(field)
    raise fail(source, f"no field {field!r}; the file holds {', '.join(fields)}")
