"""amrstitch's own .npz hierarchy format (version 1), for scripting.

A plain numpy ``.npz`` archive (``np.savez``, optionally compressed), no pickles:

============  ===========  ==========================================================
key           dtype/shape  meaning
============  ===========  ==========================================================
format        str ()       "amrstitch-hierarchy"
version       int64 ()     1
origin        f8 (3,)      world position of level-0 index (0, 0, 0)'s lower corner
dx0           f8 (3,)      level-0 cell size
ratios        i8 (L-1,)    ratios[l] refines level l into l+1
domain        i8 (2, 3)    physical domain, inclusive lo/hi in level-0 indices
levels        i8 (n,)      level of each box (boxes sorted by level)
boxes         i8 (n, 2, 3) inclusive lo/hi of each box in its level's indices
offsets       i8 (n+1,)    box b's values are values[offsets[b]:offsets[b+1]]
values        f8 or f4     (N,) cell values of all boxes, each box x fastest (Fortran
                           order); f4 when written from a float32 hierarchy
field         str ()       the field the values are
fields        str (k,)     all fields of the file it came from
time          f8 ()        simulation time
source        str ()       where the data came from (informational)
============  ===========  ==========================================================

Cell (i, j, k) of level l spans origin + (i, j, k) * dx(l) .. origin + (i+1, j+1, k+1)
* dx(l), dx(l) = dx0 / prod(ratios[:l]). NaN means "no data"; infinities are rejected.
The reader checks every array's claimed size against the archive before reading it.
"""

from __future__ import annotations

import os
import zipfile
import zlib
from pathlib import Path
from tokenize import TokenError

import numpy as np

from .._core import Hierarchy, HierarchyError
from ._common import (
    MAX_INDEX,
    MAX_LEVELS,
    as_values,
    build,
    choose_field,
    fail,
    file_size,
    reader,
    value_dtype,
)

FORMAT = "amrstitch-hierarchy"
VERSION = 1
_DEFLATE_MAX_RATIO = 1100  # deflate cannot expand more than ~1032:1


def save_npz(hierarchy: Hierarchy, path: str | os.PathLike, *, compress: bool = False) -> Path:
    """Write a Hierarchy to the .npz format above; returns the path written."""
    h = hierarchy
    levels, boxes, chunks = [], [], []
    for lev in range(h.num_levels):
        bx = h.boxes(lev)
        for b in range(len(bx)):
            levels.append(lev)
            boxes.append(bx[b])
            chunks.append(np.asarray(h.data(lev, b)).ravel(order="F"))
    sizes = np.array([c.size for c in chunks], dtype=np.int64)
    out = dict(
        format=np.array(FORMAT),
        version=np.array(VERSION, dtype=np.int64),
        origin=np.array(h.origin, dtype=np.float64),
        dx0=np.array(h.dx(0), dtype=np.float64),
        ratios=np.array(h.ratios, dtype=np.int64).reshape(-1),
        domain=np.array(h.domain(0), dtype=np.int64),
        levels=np.array(levels, dtype=np.int64),
        boxes=np.array(boxes, dtype=np.int64).reshape(-1, 2, 3),
        offsets=np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64),
        values=np.concatenate(chunks).astype(h.dtype),  # a float32 hierarchy's stay float32
        field=np.array(h.field),
        fields=np.array(list(h.fields)),
        time=np.array(h.time, dtype=np.float64),
        source=np.array(h.source),
    )
    p = Path(path)
    with open(p, "wb") as f:  # a file object keeps numpy from appending ".npz"
        (np.savez_compressed if compress else np.savez)(f, **out)
    return p


def _read_members(path: Path) -> dict[str, np.ndarray]:
    size = file_size(path)
    if size == 0:
        raise fail(path, "empty file")
    out = {}
    try:
        with zipfile.ZipFile(path) as z:
            for info in z.infolist():
                name = info.filename.removesuffix(".npy")
                if info.header_offset + info.compress_size > size:
                    raise fail(path, f"array {name!r} lies beyond the end of the file")
                with z.open(info) as f:
                    version = np.lib.format.read_magic(f)
                    if version == (1, 0):
                        shape, fortran, dtype = np.lib.format.read_array_header_1_0(f)
                    else:
                        shape, fortran, dtype = np.lib.format.read_array_header_2_0(f)
                    if dtype.hasobject:
                        raise fail(path, f"array {name!r} holds Python objects (not allowed)")
                    nbytes = int(np.prod(shape, dtype=np.float64)) * dtype.itemsize
                    bound = info.compress_size * (
                        1 if info.compress_type == zipfile.ZIP_STORED else _DEFLATE_MAX_RATIO
                    )
                    if nbytes > info.file_size or nbytes > bound:
                        raise fail(
                            path,
                            f"array {name!r} claims {nbytes} bytes, the archive holds "
                            f"{info.compress_size}",
                        )
                    data = f.read(nbytes)
                    if len(data) != nbytes:
                        raise fail(path, f"array {name!r} is truncated")
                    arr = np.frombuffer(data, dtype=dtype)
                    out[name] = arr.reshape(shape, order="F" if fortran else "C")
    except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError) as e:
        raise fail(path, f"not a valid .npz archive ({e})") from None
    except HierarchyError:
        raise
    except (
        ValueError,
        OSError,
        zlib.error,
        NotImplementedError,
        RuntimeError,  # zipfile: an encrypted member ("password required")
        SyntaxError,
        TokenError,
        KeyError,
        TypeError,
        OverflowError,
    ) as e:
        # numpy parses the .npy header with the tokenizer and literal_eval: garbage there
        # surfaces as any of these.
        raise fail(path, f"corrupt .npz archive ({type(e).__name__}: {e})") from None
    return out


def _get(path: Path, m: dict, key: str, kind: str, ndim: int) -> np.ndarray:
    if key not in m:
        raise fail(path, f"missing array {key!r} (not an amrstitch .npz file?)")
    a = m[key]
    if a.dtype.kind not in kind or a.ndim != ndim:
        raise fail(path, f"array {key!r} has dtype {a.dtype} and {a.ndim} dimensions")
    return a


def _ints(path: Path, key: str, a: np.ndarray, lo: int, hi: int) -> np.ndarray:
    """An integer array as int64 after checking every entry lies in [lo, hi] (uint64
    entries above 2^63 would otherwise wrap)."""
    if a.size:
        amin, amax = int(a.min()), int(a.max())  # Python ints: exact for uint64 too
        if amin < lo or amax > hi:
            bad = amin if amin < lo else amax
            at = np.unravel_index(int(np.argmin(a) if amin < lo else np.argmax(a)), a.shape)
            raise fail(
                path,
                f"array {key!r} entry {tuple(int(i) for i in at)} = {bad} is out "
                f"of range [{lo}, {hi}]",
            )
    return a.astype(np.int64)


@reader
def read_npz(
    path: str | os.PathLike,
    field: str | int | None = None,
    max_level: int | None = None,
    *,
    dtype: str = "float64",
) -> Hierarchy:
    """Load an amrstitch .npz (see the module docstring) up to max_level, stored as dtype
    ('float64' or 'float32')."""
    p = Path(path)
    dtype = value_dtype(p, dtype)
    m = _read_members(p)
    fmt = str(_get(p, m, "format", "U", 0))
    if fmt != FORMAT:
        raise fail(p, f"format {fmt!r} is not {FORMAT!r}")
    version = int(_get(p, m, "version", "iu", 0))
    if version != VERSION:
        raise fail(p, f"format version {version} not supported (only {VERSION})")
    origin = _get(p, m, "origin", "f", 1)
    dx0 = _get(p, m, "dx0", "f", 1)
    ratios = _get(p, m, "ratios", "iu", 1)
    domain = _get(p, m, "domain", "iu", 2)
    levels = _get(p, m, "levels", "iu", 1)
    boxes = _get(p, m, "boxes", "iu", 3)
    offsets = _get(p, m, "offsets", "iu", 1)
    values = _get(p, m, "values", "f", 1)
    name = str(_get(p, m, "field", "U", 0))
    fields = [str(f) for f in _get(p, m, "fields", "U", 1)] or [name]
    time = float(_get(p, m, "time", "f", 0))
    levels = _ints(p, "levels", levels, 0, MAX_LEVELS - 1)
    boxes = _ints(p, "boxes", boxes, -MAX_INDEX, MAX_INDEX)
    domain = _ints(p, "domain", domain, -MAX_INDEX, MAX_INDEX)
    ratios = _ints(p, "ratios", ratios, 2, 2**52)
    offsets = _ints(p, "offsets", offsets, 0, 2**62)
    n = len(levels)
    if origin.shape != (3,) or dx0.shape != (3,) or domain.shape != (2, 3):
        raise fail(p, "origin and dx0 need 3 values, domain (2, 3)")
    if boxes.shape != (n, 2, 3) or offsets.shape != (n + 1,):
        raise fail(p, f"{n} levels entries but boxes {boxes.shape}, offsets {offsets.shape}")
    choose_field(p, [name], field)  # the file holds one field: it must be the one asked
    ext = boxes[:, 1] - boxes[:, 0] + 1
    if n and (np.any(ext < 1) or np.any(ext > 1 << 21) or offsets[0] != 0):
        raise fail(p, "empty or implausibly large box, or offsets not starting at 0")
    cells = np.prod(ext, axis=1) if n else np.zeros(0, np.int64)
    if np.any(np.diff(offsets) != cells) or offsets[-1] != values.size:
        bad = np.flatnonzero(np.diff(offsets) != cells)
        b = int(bad[0]) if bad.size else n - 1
        raise fail(p, f"box {b}: offsets do not match the box sizes / values array")
    if n and np.any(np.diff(levels) < 0):
        raise fail(p, "boxes are not sorted by level")
    keep = levels <= (np.iinfo(np.int64).max if max_level is None else int(max_level))
    out = []
    for b in np.flatnonzero(keep):
        lev = int(levels[b])
        lo, hi = boxes[b, 0], boxes[b, 1]
        shape = tuple(int(v) for v in hi - lo + 1)
        arr = as_values(values[offsets[b] : offsets[b + 1]], dtype).reshape(shape, order="F")
        out.append((lev, tuple(int(v) for v in lo), tuple(int(v) for v in hi), arr))
    return build(
        out,
        origin=origin,
        dx0=dx0,
        ratios=ratios,
        domain=(domain[0], domain[1]),
        source=str(p),
        field=name,
        fields=fields,
        time=time,
        dtype=dtype,
    )
