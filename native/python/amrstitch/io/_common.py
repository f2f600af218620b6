"""Helpers shared by the readers: error messages, a line cursor, size checks."""

from __future__ import annotations

import functools
import os
import stat
import zlib
from collections.abc import Callable, Iterable, Iterator, Sequence
from pathlib import Path
from tokenize import TokenError
from typing import TypeVar

import numpy as np

from .._core import Hierarchy, HierarchyError

# Sanity bounds for numbers read from headers: anything larger is a corrupt file,
# and refusing early keeps a garbage header from driving a giant loop or allocation.
MAX_LEVELS = 64
MAX_FIELDS = 100_000
MAX_BOXES = 50_000_000
# Box corners beyond this are refused by the core too (kMaxIndex in hierarchy.h).
MAX_INDEX = 2**60
MAX_RATIO = 2**52
# A header's text is read whole; anything above this is not a header.
MAX_HEADER_BYTES = 256 << 20


# How a Hierarchy may store its values (Hierarchy.from_arrays' dtype).
VALUE_DTYPES = ("float64", "float32")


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

    def __init__(self, path: Path, text: str | None = None, limit: int | None = None) -> None:
        self.path = path
        if text is None:
            text = read_text(path) if limit is None else read_text(path, limit)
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


def regular_size(path: Path, what: str = "file") -> int:
    """Size of a regular file; a directory, FIFO, device or socket is refused (reading a
    FIFO would block forever)."""
    try:
        st = os.stat(path)
    except OSError as e:
        raise fail(path, f"cannot read: {e.strerror or e}") from None
    if stat.S_ISDIR(st.st_mode):
        raise fail(path, f"is a directory, expected a {what}")
    if not stat.S_ISREG(st.st_mode):
        raise fail(path, f"is not a regular file (a FIFO, device or socket?); expected a {what}")
    return st.st_size


def read_text(path: Path, limit: int = MAX_HEADER_BYTES) -> str:
    """Read a text header; refuse directories, FIFOs, missing files and sizes beyond
    `limit` (callers pass what the rest of the file set implies)."""
    size = regular_size(path, "text header")
    if size > limit:
        raise fail(path, f"header file is {size} bytes, more than the {limit} it can need")
    try:
        with open(path, "rb") as f:
            data = f.read(size + 1)  # read(n) allocates n bytes up front: ask for no more
    except OSError as e:
        raise fail(path, f"cannot read: {e.strerror or e}") from None
    if len(data) > limit:
        raise fail(path, f"header file grew beyond {limit} bytes while being read")
    try:
        return data.decode("ascii")
    except UnicodeDecodeError as e:
        raise fail(path, f"not a text header (byte {e.start} is not ASCII)") from None


def file_size(path: Path) -> int:
    return regular_size(path)


def _checked_int(source: object, what: str, v: object, lo: int, hi: int) -> int:
    try:
        i = int(v)  # numpy integers of any width, Python ints
    except (TypeError, ValueError, OverflowError):
        raise fail(source, f"{what} {v!r} is not an integer") from None
    if isinstance(v, (float, np.floating)) and float(v) != i:
        raise fail(source, f"{what} {v!r} is not an integer")
    if not lo <= i <= hi:
        raise fail(source, f"{what} {i} is out of range [{lo}, {hi}]")
    return i


def _index3(source: object, what: str, v: object) -> tuple[int, int, int]:
    try:
        items = list(v)  # type: ignore[call-overload]
    except TypeError:
        raise fail(source, f"{what} {v!r} is not three indices") from None
    if len(items) != 3:
        raise fail(source, f"{what} {v!r} is not three indices")
    return tuple(_checked_int(source, what, x, -MAX_INDEX, MAX_INDEX) for x in items)


def value_dtype(source: object, dtype: object) -> str:
    """'float64' or 'float32' from a name or numpy dtype, else a HierarchyError."""
    try:
        name = np.dtype(dtype).name  # type: ignore[call-overload]
    except TypeError:
        name = None
    if name not in VALUE_DTYPES:
        raise fail(source, f"dtype {dtype!r} is not a value storage (give 'float64' or 'float32')")
    return name


def as_values(data: np.ndarray, dtype: str) -> np.ndarray:
    """A box's data as the core takes it for this storage: float32 data for float32
    storage as it is (no copy); anything else as float64 (for float32 storage the core
    then rounds each value and refuses one beyond float32's range)."""
    if dtype == "float32" and data.dtype == np.float32:
        return data
    return np.asarray(data, dtype=np.float64)


def cells_hint(boxes: Iterable[np.ndarray]) -> int | None:
    """The cells of (n, 2, 3) inclusive lo/hi box arrays, for build()'s cells; None when
    absurd (the core refuses such boxes with a message naming them)."""
    total = sum(float(np.prod(b[:, 1] - b[:, 0] + 1.0, axis=1).sum()) for b in boxes)
    return int(total) if 0 <= total < 2.0**40 else None


F = TypeVar("F", bound=Callable)


def reader(fn: F) -> F:
    """Reader entry point (first argument: the path): any failure a corrupt file can
    cause inside numpy, zipfile or the standard library becomes a HierarchyError that
    names the file, instead of an OverflowError, TokenError, IsADirectoryError, ..."""

    @functools.wraps(fn)
    def wrapper(path, *args, **kwargs):  # noqa: ANN001, ANN202
        try:
            return fn(path, *args, **kwargs)
        except HierarchyError:
            raise
        except (
            OverflowError,
            MemoryError,
            OSError,
            EOFError,
            ValueError,
            TypeError,
            KeyError,
            IndexError,
            NotImplementedError,
            SyntaxError,
            TokenError,
            UnicodeError,
            zlib.error,
        ) as e:
            raise fail(path, f"unreadable or corrupt ({type(e).__name__}: {e})") from e

    return wrapper  # type: ignore[return-value]


def build(
    boxes: Iterable[tuple[int, tuple[int, ...], tuple[int, ...], np.ndarray]],
    *,
    origin: Sequence[float],
    dx0: Sequence[float],
    ratios: Sequence[int],
    domain: tuple[Sequence[int], Sequence[int]],
    source: Path | str,
    field: str,
    fields: Sequence[str],
    time: float,
    frame_corner: Sequence[int] | None = None,
    dtype: str = "float64",
    num_levels: int | None = None,
    cells: int | None = None,
) -> Hierarchy:
    """Validate and build the Hierarchy (the C++ core checks everything else).

    boxes: a list; or, given num_levels (how many levels they span), any iterable, such
    as a generator that reads each box when the core asks for it, so one box's array is
    alive at a time instead of all of them beside the hierarchy. cells: their total
    number of cells, when known, so the values are allocated once.
    frame_corner: see Hierarchy.from_arrays (a brick of a larger hierarchy).
    dtype: the value storage, 'float64' or 'float32' (see Hierarchy.from_arrays).

    Numbers are range-checked here, so a corrupt header gives a HierarchyError naming
    the file, level and box rather than an OverflowError or a pybind11 cast error."""

    def checked_boxes() -> Iterator[tuple]:
        for b, (lev, lo, hi, arr) in enumerate(boxes):
            level = _checked_int(source, f"box {b}: level", lev, 0, MAX_LEVELS - 1)
            at = where(source, level, b)
            yield (level, _index3(at, "lo", lo), _index3(at, "hi", hi), arr)

    if num_levels is None:
        checked: Iterable[tuple] = list(checked_boxes())
        nlev = 1 + max((b[0] for b in checked), default=0)
    else:
        checked, nlev = checked_boxes(), int(num_levels)
    rat = [
        _checked_int(source, f"level {i}: refinement ratio", r, 2, MAX_RATIO)
        for i, r in enumerate(list(ratios)[: nlev - 1])
    ]
    try:
        org = [float(v) for v in origin]
        dx = [float(v) for v in dx0]
    except (TypeError, ValueError, OverflowError):
        raise fail(source, f"origin {origin!r} or dx0 {dx0!r} is not numeric") from None
    return Hierarchy.from_arrays(
        org,
        dx,
        rat,
        checked,
        domain=(_index3(source, "domain lo", domain[0]), _index3(source, "domain hi", domain[1])),
        source=str(source),
        field=field,
        fields=list(fields),
        time=float(time),
        frame_corner=None
        if frame_corner is None
        else _index3(source, "frame corner", frame_corner),
        dtype=value_dtype(source, dtype),
        cells=None if cells is None else int(cells),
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
