"""Colour bar legends: field name, range, linear or log ticks, the level colours.

``colour_bar`` draws one with NumPy (text from the 5x7 bitmap font, scaled to the
image height so it reads at 1920x1080 and at 480x270) and returns it with what it
shows (tick values, labels and rows) so that callers and tests can check it.
``composite`` puts it into a render. Images are scene-linear, premultiplied RGBA
float32, row 0 at the top, like the renderer's.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from . import bitmap_font
from .colormaps import LEVEL_COLOURS, srgb_to_linear

__all__ = ["Legend", "colour_bar", "composite", "font_scale", "tick_label", "ticks"]

_TEXT = srgb_to_linear(np.array([0.92, 0.92, 0.92]))
_PANEL = (0.004, 0.004, 0.006, 0.82)  # premultiplied: a dark, slightly see-through panel


def tick_label(value: float) -> str:
    """A tick's text: 3 significant digits, exponent when needed (1.5e-24, 3e+24)."""
    text = f"{value:.3g}"
    return "0" if text in ("-0", "0") else text


def _linear_ticks(vmin: float, vmax: float, count: int) -> list[float]:
    raw = (vmax - vmin) / max(1, count - 1)
    base = 10.0 ** math.floor(math.log10(raw))
    step = next(m * base for m in (1, 2, 2.5, 5, 10) if m * base >= raw)
    first, last = math.ceil(vmin / step - 1e-9), math.floor(vmax / step + 1e-9)
    digits = max(0, -math.floor(math.log10(step)) + 2)
    return [round(k * step, digits) for k in range(first, last + 1)]


def ticks(vmin: float, vmax: float, scale: str = "linear", count: int = 5) -> list[float]:
    """Tick values inside [vmin, vmax]: 1-2-2.5-5 steps (linear) or decades (log, with
    2 and 5 when the range holds fewer than two decades); the ends when nothing fits."""
    if not vmin < vmax:
        return [vmin]
    if scale == "log" and vmin > 0:
        lo, hi = math.log10(vmin), math.log10(vmax)
        decades = [10.0**k for k in range(math.ceil(lo - 1e-9), math.floor(hi + 1e-9) + 1)]
        if len(decades) > count + 2:
            every = math.ceil(len(decades) / count)
            decades = decades[::every]
        if len(decades) < 2:
            decades = sorted(
                m * 10.0**k
                for k in range(math.floor(lo) - 1, math.ceil(hi) + 1)
                for m in (1, 2, 5)
                if vmin <= m * 10.0**k <= vmax
            )
        values = decades
    else:
        values = _linear_ticks(vmin, vmax, count)
    values = [v for v in values if vmin - 1e-12 * abs(vmin) <= v <= vmax + 1e-12 * abs(vmax)]
    return values if len(values) >= 2 else [vmin, vmax]


def font_scale(height: int) -> int:
    """Text scale for an image `height` pixels tall (1 at 270, 3 at 1080)."""
    return max(1, round(height / 340))


@dataclass
class Legend:
    """A drawn colour bar and what it shows."""

    image: np.ndarray  # (h, w, 4) premultiplied linear RGBA
    values: list[float]
    labels: list[str]
    rows: list[int]  # pixel row of each tick
    label_boxes: list[tuple[int, int, int, int]]  # (row, col, height, width) of each label
    bar: tuple[int, int, int, int]  # (col0, col1, row_top, row_bottom), inclusive rows
    scale: int
    title: str = ""
    extra: dict = field(default_factory=dict)

    def value_at_row(self, row: float) -> float:
        """The data value the bar shows at a pixel row."""
        c0, c1, top, bottom = self.bar
        t = (bottom - row) / (bottom - top)
        lo, hi = self.extra["ends"]
        if self.extra["log"]:
            return 10.0 ** (math.log10(lo) + t * (math.log10(hi) - math.log10(lo)))
        return lo + t * (hi - lo)


def _put(image: np.ndarray, mask: np.ndarray, row: int, col: int, colour: np.ndarray) -> None:
    h, w = mask.shape
    sub = image[row : row + h, col : col + w]
    m = mask[: sub.shape[0], : sub.shape[1]]
    sub[m] = np.append(colour, 1.0)


def colour_bar(
    field_name: str,
    vmin: float,
    vmax: float,
    scale: str,
    rgba: np.ndarray,
    height: int,
    levels: int = 0,
    level_colours: Sequence[Sequence[float]] = LEVEL_COLOURS,
    text_scale: int | None = None,
) -> Legend:
    """A vertical colour bar `height` pixels tall.

    rgba: (K, 4) straight linear RGBA over [0, 1] of the range (the base transfer
    function: colour in the bar, alpha as the opacity profile beside it). levels: how
    many level swatches to draw (0: none).
    """
    u = text_scale or font_scale(height)
    pad, gap = 4 * u, 3 * u
    log = scale == "log" and vmin > 0
    title = f"{field_name} (log)" if log else field_name
    values = ticks(vmin, vmax, "log" if log else "linear")
    labels = [tick_label(v) for v in values]
    glyph_h = bitmap_font.GLYPH_H * u
    label_w = max(bitmap_font.text_size(t, u)[0] for t in labels)
    swatch_rows = levels
    level_h = swatch_rows * (glyph_h + gap) + (gap if levels else 0)
    bar_w, strip_w, tick_w = 8 * u, 5 * u, 3 * u
    ends = (tick_label(vmax), tick_label(vmin))  # the range itself, above and below the bar
    top = pad + 2 * glyph_h + 3 * gap + glyph_h // 2
    bottom = height - pad - level_h - 2 * gap - glyph_h - glyph_h // 2 - 1
    if bottom - top < 8:
        if levels:  # a short image: the bar matters more than the swatches
            return colour_bar(field_name, vmin, vmax, scale, rgba, height, 0, level_colours, u)
        raise ValueError(f"a legend {height} px tall has no room for the bar")
    title_w = max(bitmap_font.text_size(t, u)[0] for t in (title, *ends))
    width = max(pad + bar_w + strip_w + tick_w + gap + label_w + pad, 2 * pad + title_w)
    image = np.zeros((height, width, 4), dtype=np.float32)
    image[:] = _PANEL
    # Title and range.
    _put(image, bitmap_font.text_mask(title, u), pad, pad, _TEXT)
    end_rows = (pad + glyph_h + gap, bottom + glyph_h // 2 + 2 * gap)
    for text, row in zip(ends, end_rows, strict=True):
        _put(image, bitmap_font.text_mask(text, u), row, pad, _TEXT)
    # The bar: row r shows the colour at t = (bottom - r) / (bottom - top).
    rows = np.arange(top, bottom + 1)
    t = (bottom - rows) / (bottom - top)
    grid = np.linspace(0.0, 1.0, len(rgba))
    colour = np.stack([np.interp(t, grid, rgba[:, c]) for c in range(4)], axis=1)
    c0, c1 = pad, pad + bar_w - 1
    image[top : bottom + 1, c0 : c1 + 1, :3] = colour[:, None, :3]
    image[top : bottom + 1, c0 : c1 + 1, 3] = 1.0
    # Opacity profile: a filled strip as wide as the ramp's alpha.
    s0 = c1 + 1 + u
    filled = np.arange(strip_w - u)[None, :] < (colour[:, 3:4] * (strip_w - u))
    strip = image[top : bottom + 1, s0 : s0 + strip_w - u]
    strip[filled] = np.array([0.45, 0.45, 0.45, 1.0], dtype=np.float32)
    # Ticks and labels.
    f = (lambda v: math.log10(v)) if log else (lambda v: v)
    span = f(vmax) - f(vmin)
    tick_rows, boxes = [], []
    x_tick = s0 + strip_w
    for v, text in zip(values, labels, strict=True):
        r = int(round(bottom - (f(v) - f(vmin)) / span * (bottom - top)))
        tick_rows.append(r)
        image[r : r + u, x_tick - strip_w - bar_w - u : x_tick + tick_w, :] = np.append(_TEXT, 1.0)
        mask = bitmap_font.text_mask(text, u)
        row0 = min(max(0, r - glyph_h // 2), height - glyph_h)
        col0 = x_tick + tick_w + gap
        _put(image, mask, row0, col0, _TEXT)
        boxes.append((row0, col0, mask.shape[0], mask.shape[1]))
    # The bar's own rows stay exact colours: redraw them over the tick lines.
    image[top : bottom + 1, c0 : c1 + 1, :3] = colour[:, None, :3]
    # Level swatches: a square in the level's colour, then "L<n>".
    for lev in range(levels):
        row0 = height - pad - level_h + gap + lev * (glyph_h + gap)
        sw = np.array(level_colours[lev % len(level_colours)][:3], dtype=np.float32)
        image[row0 : row0 + glyph_h, pad : pad + glyph_h, :3] = sw
        image[row0 : row0 + glyph_h, pad : pad + glyph_h, 3] = 1.0
        _put(image, bitmap_font.text_mask(f"L{lev}", u), row0, pad + glyph_h + gap, _TEXT)
    return Legend(
        image=image,
        values=values,
        labels=labels,
        rows=tick_rows,
        label_boxes=boxes,
        bar=(c0, c1, top, bottom),
        scale=u,
        title=title,
        extra={
            "ends": (vmin, vmax),
            "log": log,
            "colours": colour,
            "end_labels": ends,
            "end_rows": end_rows,
        },
    )


def composite(image: np.ndarray, legend: Legend, margin: int | None = None) -> np.ndarray:
    """The render with the legend over its right edge, vertically centred."""
    out = np.array(image, dtype=np.float32, copy=True)
    h, w = out.shape[:2]
    lh, lw = legend.image.shape[:2]
    margin = legend.scale * 6 if margin is None else margin
    row, col = max(0, (h - lh) // 2), max(0, w - lw - margin)
    sub = out[row : row + lh, col : col + lw]
    over = legend.image[: sub.shape[0], : sub.shape[1]]
    sub[:] = over + (1.0 - over[..., 3:4]) * sub
    return out
