"""Defaults from the data, one source for the add-on and both command lines.

- ``choose_field``: a physically meaningful field with a real spread (density-like
  names first; fields whose spread is below 1e-6 of their magnitude are skipped).
- ``value_defaults``: the value range from the distribution of the cells one sees
  (each level's cells not covered by a finer level, weighted by volume): median to
  99.5th percentile, log scale when the field is positive over more than 3 decades.
- ``DEFAULT_DENSITY`` and ``extinction_per_unit``: density is the optical depth of an
  average ray through the domain (its mean chord) where the ramp's alpha is 1, so a
  1 cm and a 1 pc dataset look the same.
- ``fit_distance`` / ``fit_ortho_scale``: how far a camera must stand (or how wide an
  orthographic one must be) to see every corner of the domain with a margin.

Everything here is NumPy on whole arrays; no loop runs over cells.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "DEFAULT_DENSITY",
    "DEFAULT_DIRECTION",
    "FRAME_MARGIN",
    "ValueDefaults",
    "choose_field",
    "extinction_per_unit",
    "domain_size",
    "field_order",
    "fit_distance",
    "fit_ortho_scale",
    "is_degenerate",
    "level_table",
    "value_defaults",
    "visible_cells",
    "weighted_quantiles",
]

# Optical depth of an average ray through the domain at ramp alpha 1.
DEFAULT_DENSITY = 12.0
# Camera direction (from the target towards the eye) of a new camera: front-right, above.
DEFAULT_DIRECTION = (1.0, -2.0, 0.7)
# Fraction of the frame's half-width kept free around the domain's projection.
FRAME_MARGIN = 0.04
# Quantiles of the default range.
RANGE_QUANTILES = (0.5, 0.995)
LOG_DECADES = 3.0
SPREAD_TOL = 1e-6

# Field-name classes, best first: mass density, other thermodynamic scalars, then the
# rest; vector components and geometry (volume fractions, masks) last.
_DENSITY = re.compile(r"(^|[_ ])(density|dens|rho|mass_density|gas_density)($|[_ ])", re.I)
_SCALAR = re.compile(
    r"^(temp|temperature|pressure|pres|p|energy|eint|e|ener|entropy|mach|vort\w*|"
    r"magvel|magvort|[Yy]\(.*\)|\w*_fraction|\w*frac)$"
)
_VECTOR = re.compile(r"(^|_)([xyz]_?\w*|\w*_[xyz]|[xyz]mom|mom\w*|vel\w*|[uvw])$|momentum", re.I)
_GEOMETRY = re.compile(r"^(vol_?frac|volfrac|vfrac|mask|tag\w*|level|proc\w*|\w*_id)$", re.I)


def _field_class(name: str) -> int:
    if _DENSITY.search(name) and not _VECTOR.search(name.replace("density", "")):
        return 0
    if _GEOMETRY.match(name):
        return 4
    if _VECTOR.search(name) and not _SCALAR.match(name):
        return 3
    if _SCALAR.match(name):
        return 1
    return 2


def field_order(fields: Sequence[str]) -> list[str]:
    """The fields, most likely meaningful first (stable within a class)."""
    return sorted(fields, key=_field_class)


def is_degenerate(vmin: float, vmax: float) -> bool:
    """True when a field's spread is no signal: not finite, constant, or below 1e-6 of
    its magnitude (a density of 1 +- 1e-9, say)."""
    if not (np.isfinite(vmin) and np.isfinite(vmax)) or vmax <= vmin:
        return True
    return (vmax - vmin) <= SPREAD_TOL * max(abs(vmin), abs(vmax))


def choose_field(
    fields: Sequence[str],
    ranges: Mapping[str, tuple[float, float]] | None = None,
    value_range: Callable[[str], tuple[float, float]] | None = None,
) -> str:
    """The default field: the best-named field whose range is not degenerate.

    ranges: (min, max) per field where the headers give them for free (plotfiles);
    value_range: a function that loads a field and returns its range, asked in order
    for fields without a known range until one qualifies (omit it to trust the names).
    Falls back to the best-named field when every one is degenerate.
    """
    if not fields:
        raise ValueError("the dataset holds no fields")
    ordered = field_order(fields)
    ranges = ranges or {}
    for name in ordered:
        if name in ranges:
            if not is_degenerate(*ranges[name]):
                return name
        elif value_range is None or not is_degenerate(*value_range(name)):
            return name
    return ordered[0]


# ----------------------------------------------------------------------------- cells


def _covered_mask(box: np.ndarray, finer: np.ndarray, ratio: int) -> np.ndarray:
    """Mask of the cells of `box` (2, 3) covered by the `finer` level's boxes (n, 2, 3)."""
    lo, hi = box[0], box[1]
    shape = tuple(int(v) for v in hi - lo + 1)
    mask = np.zeros(shape, dtype=bool)
    if finer.size == 0:
        return mask
    flo = finer[:, 0] // ratio  # fine boxes are aligned to coarse cells (validated)
    fhi = (finer[:, 1] + 1) // ratio - 1
    ilo, ihi = np.maximum(flo, lo), np.minimum(fhi, hi)
    for a, b in zip(ilo[np.all(ilo <= ihi, axis=1)] - lo, ihi[np.all(ilo <= ihi, axis=1)] - lo,
                    strict=True):  # fmt: skip
        mask[a[0] : b[0] + 1, a[1] : b[1] + 1, a[2] : b[2] + 1] = True
    return mask


def visible_cells(hierarchy: object) -> tuple[np.ndarray, np.ndarray]:
    """(values, volumes) of every cell not covered by a finer level, NaNs dropped.

    The loop runs over boxes (and, for coverage, the finer boxes each one meets); the
    cells are handled as whole arrays.
    """
    h = hierarchy
    values, volumes = [], []
    for lev in range(h.num_levels):
        boxes = np.asarray(h.boxes(lev))
        finer = np.asarray(h.boxes(lev + 1)) if lev + 1 < h.num_levels else np.zeros((0, 2, 3))
        ratio = int(h.ratios[lev]) if lev + 1 < h.num_levels else 1
        volume = float(np.prod(h.dx(lev)))
        for b in range(len(boxes)):
            data = np.asarray(h.data(lev, b))
            keep = ~_covered_mask(boxes[b], finer.astype(np.int64), ratio) & np.isfinite(data)
            v = data[keep]
            values.append(v)
            volumes.append(np.full(v.size, volume))
    if not values:
        return np.zeros(0), np.zeros(0)
    return np.concatenate(values), np.concatenate(volumes)


def weighted_quantiles(
    values: np.ndarray, weights: np.ndarray, quantiles: Sequence[float]
) -> np.ndarray:
    """Quantiles of values where each value counts with its weight (its cell volume)."""
    order = np.argsort(values, kind="stable")
    v, w = values[order], weights[order]
    cum = np.cumsum(w)
    total = cum[-1]
    centre = (cum - 0.5 * w) / total  # each value sits at the middle of its weight
    return np.interp(np.asarray(quantiles, dtype=np.float64), centre, v)


@dataclass(frozen=True)
class ValueDefaults:
    """The default value range of a field and the distribution it came from."""

    vmin: float
    vmax: float
    scale: str  # "linear" or "log"
    data_min: float
    data_max: float


def _padded(vmin: float, vmax: float) -> tuple[float, float]:
    pad = 0.5 * abs(vmin) or 0.5
    return vmin - pad, vmax + pad


def value_defaults(
    hierarchy: object, quantiles: Sequence[float] = RANGE_QUANTILES
) -> ValueDefaults:
    """The default range (volume-weighted quantiles of the visible cells) and scale."""
    values, volumes = visible_cells(hierarchy)
    if values.size == 0:  # all NaN: any valid range will do
        return ValueDefaults(0.0, 1.0, "linear", 0.0, 1.0)
    data_min, data_max = float(values.min()), float(values.max())
    if data_max <= data_min:
        lo, hi = _padded(data_min, data_max)
        return ValueDefaults(lo, hi, "linear", data_min, data_max)
    log = data_min > 0 and np.log10(data_max / data_min) > LOG_DECADES
    q_lo, q_hi = (float(v) for v in weighted_quantiles(values, volumes, quantiles))
    # Most cells share one value (an ambient state): widen towards the extremes.
    if is_degenerate(q_lo, q_hi):
        q_lo, q_hi = (float(v) for v in weighted_quantiles(values, volumes, (0.005, 0.995)))
    if is_degenerate(q_lo, q_hi):
        q_lo, q_hi = data_min, data_max
    return ValueDefaults(q_lo, q_hi, "log" if log else "linear", data_min, data_max)


# ----------------------------------------------------------------------------- sizes


def domain_size(lo: Sequence[float], hi: Sequence[float]) -> float:
    """The length density is relative to: the mean chord of the domain box, 4 V / S
    (Cauchy: the average length of a random line through it), so an average ray
    through a thin slab and through a cube meet the same optical depth."""
    side = np.asarray(hi, dtype=np.float64) - np.asarray(lo, dtype=np.float64)
    area = 2.0 * (side[0] * side[1] + side[1] * side[2] + side[0] * side[2])
    return float(4.0 * np.prod(side) / area) if area > 0 else 0.0


def extinction_per_unit(density: float, size: float) -> float:
    """Extinction per data unit at ramp alpha 1 for a relative density (the optical
    depth of an average ray through a domain whose mean chord is `size` data units)."""
    if not size > 0:
        raise ValueError(f"domain size {size} is not positive")
    return float(density) / float(size)


def level_table(layout: object) -> list[dict]:
    """Per level: boxes, cells, dx, ratio to the coarser level, fraction of the domain
    covered (by volume). `layout` is a Layout or a Hierarchy."""
    rows = []
    lo0, hi0 = (np.asarray(v, dtype=np.int64) for v in layout.domain(0))
    domain_cells0 = float(np.prod(hi0 - lo0 + 1))
    for lev in range(layout.num_levels):
        boxes = np.asarray(layout.boxes(lev), dtype=np.int64)
        cells = int(np.prod(boxes[:, 1] - boxes[:, 0] + 1, axis=1).sum()) if boxes.size else 0
        r_total = float(np.prod(layout.ratios[:lev])) if lev else 1.0
        rows.append(
            dict(
                level=lev,
                boxes=len(boxes),
                cells=cells,
                dx=tuple(float(d) for d in layout.dx(lev)),
                ratio=int(layout.ratios[lev - 1]) if lev else 1,
                coverage=cells / (domain_cells0 * r_total**3),
            )
        )
    return rows


# ----------------------------------------------------------------------------- camera


def box_corners(lo: Sequence[float], hi: Sequence[float]) -> np.ndarray:
    """The 8 corners (8, 3) of an axis-aligned box."""
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    bits = (np.arange(8)[:, None] >> np.arange(3)[None, :]) & 1
    return np.where(bits == 1, hi, lo)


def _bounds_fit(coord: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Smallest s with lo*s <= coord <= hi*s for each coordinate (lo < 0 < hi)."""
    return np.where(coord >= 0, coord / hi, coord / lo)


def fit_distance(
    points: np.ndarray,
    target: Sequence[float],
    right: Sequence[float],
    up: Sequence[float],
    forward: Sequence[float],
    tan_x: tuple[float, float],
    tan_y: tuple[float, float],
    margin: float = FRAME_MARGIN,
) -> float:
    """Distance from `target` (backwards along `forward`) at which a perspective camera
    sees every point inside its frame, `margin` of each half-frame kept free.

    tan_x, tan_y: the frame's edges as tangents (left < 0 < right, bottom < 0 < top;
    unequal with a lens shift). right, up, forward: the camera's unit axes in world
    space.
    """
    q = np.asarray(points, dtype=np.float64) - np.asarray(target, dtype=np.float64)
    x, y, z = q @ np.asarray(right), q @ np.asarray(up), q @ np.asarray(forward)
    keep = 1.0 - margin
    # A point at depth d + z is in frame when tan_lo * depth <= x <= tan_hi * depth.
    need_x = _bounds_fit(x, tan_x[0] * keep, tan_x[1] * keep) - z
    need_y = _bounds_fit(y, tan_y[0] * keep, tan_y[1] * keep) - z
    # Never closer than just in front of the nearest point.
    nearest = float(np.max(z)) + 1e-3 * float(np.ptp(q, axis=0).max() or 1.0)
    return float(max(np.max(need_x), np.max(need_y), nearest))


def fit_ortho_scale(
    points: np.ndarray,
    target: Sequence[float],
    right: Sequence[float],
    up: Sequence[float],
    half_x: tuple[float, float],
    half_y: tuple[float, float],
    margin: float = FRAME_MARGIN,
) -> float:
    """Smallest scale s of an orthographic frame [s*half_x] x [s*half_y] (in world
    units per unit scale, around `target`) that holds every point with the margin."""
    q = np.asarray(points, dtype=np.float64) - np.asarray(target, dtype=np.float64)
    x, y = q @ np.asarray(right), q @ np.asarray(up)
    keep = 1.0 - margin
    sx = _bounds_fit(x, half_x[0] * keep, half_x[1] * keep)
    sy = _bounds_fit(y, half_y[0] * keep, half_y[1] * keep)
    return float(max(np.max(sx), np.max(sy), 1e-300))


def look_axes(
    direction: Sequence[float], up: Sequence[float] = (0.0, 0.0, 1.0)
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(right, up, forward) of a camera looking along -direction with `up` roughly up."""
    forward = -np.asarray(direction, dtype=np.float64)
    forward /= np.linalg.norm(forward)
    world_up = np.asarray(up, dtype=np.float64)
    right = np.cross(forward, world_up)
    if np.linalg.norm(right) < 1e-9:  # looking straight up or down
        right = np.cross(forward, (0.0, 1.0, 0.0))
    right /= np.linalg.norm(right)
    return right, np.cross(right, forward), forward
