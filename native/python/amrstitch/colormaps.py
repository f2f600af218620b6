"""Colour maps and transfer-function styles, as small tables (no matplotlib at run time).

The perceptually uniform maps of Smith and van der Walt (viridis, inferno, magma,
plasma; CC0) and Nunez et al. (cividis), and Moreland's diverging cool-warm map, each
sampled at 33 evenly spaced points in sRGB (8 bits per channel) from their published
definitions (the tables were taken from matplotlib 3 at development time; the tests
compare them with it). ``colormap_rgb`` interpolates them in sRGB and returns
scene-linear colours, which is what the renderer and Blender's colour ramps hold.

Styles turn colours into a transfer function (RGBA over [0, 1]):
- ``ramp_alpha`` is the default opacity profile (transparent at the low end, rising
  towards opaque at the top), the same as the default transfer function's;
- ``contour_alpha`` puts N narrow Gaussian bands across the range (yt's "layers").
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = [
    "COLORMAPS",
    "DEFAULT_ALPHA",
    "colormap_rgb",
    "contour_alpha",
    "preset_stops",
    "ramp_alpha",
    "srgb_to_linear",
]

# 33 sRGB samples per map, 6 hex digits each, evenly spaced from 0 to 1.
_TABLES = {
    "viridis": (
        "440154470d6048186a482374472d7b4537814240863e49893b528b375b8d33638d"
        "2f6b8e2c728e297a8e26828e23898e21918c1f988b1fa08822a78528ae8032b67a"
        "3fbc734ec36b5ec96270cf5784d44b98d83eaddc30c2df23d8e219ece51bfde725"
    ),
    "inferno": (
        "0000040403120b0724150b37210c4a2f0a5b3d09654a0c6b57106e64156e71196e"
        "7d1e6d8a226a972766a32c61b0315bbc3754c73e4cd24644db503be45a31eb6628"
        "f1731df68013f98e09fb9d07fcac11fbbc21f9cb35f5db4cf2ea69f3f68afcffa4"
    ),
    "magma": (
        "0000040303120a0822130d341d114729115a36106b440f7651127c5d177f6a1c81"
        "762181832681902a819c2e7faa337db73779c43c75d0416fdc4869e75263ef5d5e"
        "f56b5cf9795dfc8961fd9869fea772feb67cfec488fed395fde2a3fcf0b2fcfdbf"
    ),
    "plasma": (
        "0d08872206903105973f049c4c02a15901a56600a77201a87e03a88a09a59511a1"
        "a01a9caa2395b32c8ebc3587c43e7fcc4778d35171da5a6ae06363e66c5ceb7655"
        "f0804ef58b47f89540fba139fdac33feb82cfdc527fcd225f8df25f4ed27f0f921"
    ),
    "cividis": (
        "00224e00285b002e6a0533711a386f273e6e32436d3b496c434e6c4b546c535a6d"
        "5a5f6e61656f686a716f70737676767d7c788482798c8878938e789b9476a39a74"
        "aba072b4a76fbcae6cc4b468cdbb63d5c25edec958e7d150f0d846f9e03afee838"
    ),
    "coolwarm": (
        "3b4cc0445acc4e68d85875e16282ea6c8ff1779af782a6fb8db0fe98b9ffa3c2fe"
        "aec9fcb9d0f9c3d5f4ccd9edd5dbe5dddcdce5d8d1ecd3c5f1ccb8f5c4acf7ba9f"
        "f7b093f6a586f4987af08b6eeb7d62e46e56dd5f4bd44e41ca3b37be242eb40426"
    ),
}
COLORMAPS = tuple(_TABLES)

# (position, alpha) of the default opacity profile (that of cli.DEFAULT_STOPS).
DEFAULT_ALPHA = ((0.0, 0.05), (0.3, 0.08), (0.6, 0.3), (0.85, 0.65), (1.0, 1.0))


def srgb_to_linear(srgb: np.ndarray) -> np.ndarray:
    s = np.clip(np.asarray(srgb, dtype=np.float64), 0.0, 1.0)
    return np.where(s <= 0.04045, s / 12.92, ((s + 0.055) / 1.055) ** 2.4)


def _table(name: str) -> np.ndarray:
    if name not in _TABLES:
        raise ValueError(f"unknown colour map {name!r}; choose from {', '.join(COLORMAPS)}")
    h = "".join(_TABLES[name])
    return np.frombuffer(bytes.fromhex(h), dtype=np.uint8).reshape(-1, 3) / 255.0


def colormap_rgb(name: str, positions: Sequence[float] | np.ndarray | int = 256) -> np.ndarray:
    """Scene-linear RGB (n, 3) of a map at positions in [0, 1] (or n evenly spaced)."""
    t = np.linspace(0.0, 1.0, positions) if isinstance(positions, int) else np.asarray(positions)
    table = _table(name)
    grid = np.linspace(0.0, 1.0, len(table))
    srgb = np.stack([np.interp(np.clip(t, 0, 1), grid, table[:, c]) for c in range(3)], axis=-1)
    return srgb_to_linear(srgb)


def ramp_alpha(positions: Sequence[float] | np.ndarray) -> np.ndarray:
    """The default opacity profile at positions in [0, 1]."""
    pos, alpha = zip(*DEFAULT_ALPHA, strict=True)
    return np.interp(np.asarray(positions, dtype=np.float64), pos, alpha)


def preset_stops(name: str, alpha: Sequence[float] | None = None, count: int = 17) -> tuple:
    """Colour-ramp stops ((position, (r, g, b, a)), ...) of a map: `count` evenly spaced
    stops (Blender's ramps hold at most 32), alpha from the given values at those
    positions (the ramp being replaced) or the default profile."""
    pos = np.linspace(0.0, 1.0, count)
    rgb = colormap_rgb(name, pos)
    a = ramp_alpha(pos) if alpha is None else np.asarray(alpha, dtype=np.float64)
    return tuple(
        (float(p), (float(c[0]), float(c[1]), float(c[2]), float(v)))
        for p, c, v in zip(pos, rgb, a, strict=True)
    )


def contour_alpha(
    positions: np.ndarray, bands: int, width: float = 0.12, peak: float = 1.0
) -> np.ndarray:
    """Opacity with `bands` Gaussian bands centred at (k + 0.5) / bands, each of
    standard deviation `width` times the spacing of the bands."""
    if bands < 1:
        raise ValueError("contours need at least one band")
    t = np.asarray(positions, dtype=np.float64)
    centres = (np.arange(bands) + 0.5) / bands
    sigma = max(float(width), 1e-3) / bands
    g = np.exp(-0.5 * ((t[..., None] - centres) / sigma) ** 2)
    return peak * g.max(axis=-1)
