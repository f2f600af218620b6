"""amrstitch.legend: the colour bar shows the range it claims (no Blender)."""

import math

import numpy as np
import pytest

from amrstitch import bitmap_font, cli, colormaps, legend

CASES = [  # (field, vmin, vmax, scale, height)
    ("density", 1.0, 1.1628, "linear", 1080),
    ("density", 0.2263, 1.1146, "linear", 270),
    ("rho", 1.5e-24, 3e24, "log", 1080),
    ("temp", 298.0, 1579.9, "log", 270),
    ("x_velocity", -1.49e-13, 1.51e-13, "linear", 540),
]


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c[0]}-{c[3]}-{c[4]}")
def test_colour_bar_shows_its_range(case):
    name, vmin, vmax, scale, height = case
    rgba = np.concatenate([colormaps.colormap_rgb("viridis", 256), np.ones((256, 1))], axis=1)
    rgba[:, 3] = np.linspace(0, 1, 256)
    bar = legend.colour_bar(name, vmin, vmax, scale, rgba, height, levels=3)
    img = bar.image
    assert img.shape[0] == height
    assert img.shape[1] <= 0.25 * height * 16 / 9  # a strip at the side of a 16:9 frame
    # Ticks: inside the range, at least two, labels made from their values.
    assert len(bar.values) >= 2 and all(vmin <= v <= vmax for v in bar.values)
    assert bar.labels == [legend.tick_label(v) for v in bar.values]
    for v, text in zip(bar.values, bar.labels, strict=True):
        assert float(text) == pytest.approx(v, rel=5e-3, abs=1e-300)
    if scale == "log" and math.log10(vmax / vmin) > 2:
        assert all(math.log10(v) == pytest.approx(round(math.log10(v))) for v in bar.values)
    # Each tick's row shows its value (to a pixel) and the bar's colour there is the map's.
    c0, c1, top, bottom = bar.bar
    per_px = 1.0 / (bottom - top)
    for v, row in zip(bar.values, bar.rows, strict=True):
        f = math.log10 if scale == "log" else (lambda x: x)
        t_row = (bottom - row) / (bottom - top)
        t_val = (f(v) - f(vmin)) / (f(vmax) - f(vmin))
        assert abs(t_row - t_val) <= per_px
    rows = np.arange(top, bottom + 1)
    t = (bottom - rows) / (bottom - top)
    expect = np.stack([np.interp(t, np.linspace(0, 1, 256), rgba[:, c]) for c in range(3)], 1)
    for col in (c0, (c0 + c1) // 2, c1):
        np.testing.assert_allclose(img[top : bottom + 1, col, :3], expect, atol=1e-6)
    assert img[top, c0, :3] == pytest.approx(rgba[-1, :3], abs=1e-6)  # vmax at the top
    assert img[bottom, c0, :3] == pytest.approx(rgba[0, :3], abs=1e-6)
    # The labels are drawn where the legend says: the font's ink, nothing else there.
    for text, (r, c, h, w) in zip(bar.labels, bar.label_boxes, strict=True):
        mask = bitmap_font.text_mask(text, bar.scale)
        assert mask.shape == (h, w)
        patch = img[r : r + h, c : c + w]
        ink = np.isclose(patch[..., :3], legend._TEXT, atol=1e-6).all(axis=-1)
        np.testing.assert_array_equal(ink, mask)
    # The range's ends, written above and below the bar.
    assert bar.extra["end_labels"] == (legend.tick_label(vmax), legend.tick_label(vmin))
    for text, r in zip(bar.extra["end_labels"], bar.extra["end_rows"], strict=True):
        mask = bitmap_font.text_mask(text, bar.scale)
        patch = img[r : r + mask.shape[0], 4 * bar.scale : 4 * bar.scale + mask.shape[1]]
        ink = np.isclose(patch[..., :3], legend._TEXT, atol=1e-6).all(axis=-1)
        np.testing.assert_array_equal(ink, mask)
        assert r < top or r > bottom


def test_font_scale_reads_at_both_sizes():
    assert legend.font_scale(270) == 1 and legend.font_scale(1080) == 3
    assert bitmap_font.text_size("1.5e-24", 3) == (7 * 5 * 3 + 6 * 3, 21)
    # Every character of field names and numbers has its own glyph (not the box).
    box = bitmap_font.text_mask("\x01")
    for ch in "0123456789.-+e_()abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ":
        assert not np.array_equal(bitmap_font.text_mask(ch), box), ch


def test_composite_changes_only_the_legend_area():
    image = np.zeros((270, 480, 4), dtype=np.float32)
    image[..., 1] = image[..., 3] = 0.5
    bar = legend.colour_bar("density", 0.0, 1.0, "linear", cli.stops_rgba(), 270, levels=2)
    out = legend.composite(image, bar)
    changed = np.any(out != image, axis=-1)
    cols = np.flatnonzero(changed.any(axis=0))
    assert cols.min() >= 480 - bar.image.shape[1] - 6 and cols.max() < 480
    assert changed.any()
