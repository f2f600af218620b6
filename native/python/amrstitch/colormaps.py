"""Colour maps and transfer-function styles, as small tables (no matplotlib at run time).

The perceptually uniform maps of Smith and van der Walt (viridis, inferno, magma,
plasma; CC0) and Nunez et al. (cividis), and Moreland's diverging cool-warm map, each
sampled at 65 evenly spaced points in sRGB (8 bits per channel) from their published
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
    "LEVEL_COLOURS",
    "colormap_rgb",
    "contour_alpha",
    "preset_stops",
    "ramp_alpha",
    "srgb_to_linear",
]

# 65 sRGB samples per map, 6 hex digits each, evenly spaced from 0 to 1.
_TABLES = {
    "viridis": (
        "44015446065a470d6047136548186a481d6f482374482878472d7b46327e453681443b84424086404587"
        "3f49893d4e8a3b528b39568c375a8d355e8d33638d31668e2f6a8e2e6e8e2c728e2b768e297a8e287d8e"
        "26818e25858e23898e228c8d21908c20948c1f988b1e9b8a1f9f8820a38721a68524aa8328ae802cb17e"
        "31b57b37b8773ebc7445bf704cc26c54c6675dc96365cc5d6ece5878d15282d34c8cd64696d83fa0da39"
        "abdc32b5de2bc0df24cbe11fd5e21ae0e318eae51af4e61efde725"
    ),
    "inferno": (
        "00000402010a04031207051b0b072410092d150b371a0c40210c4a270b532e0a5a3609603c0965430a68"
        "4a0c6b500e6c57106d5d126e63146e6a176e70196e761b6d7d1e6d83206b89226a9024689627669c2964"
        "a32b61a92e5faf315cb53458bb3755c13a51c63e4dcc4149d14644d64a40db4f3bdf5437e35932e75f2d"
        "eb6528ee6b23f1711ef47819f67f14f8860ff98d0afa9407fb9c06fca309fcab0ffcb217fbba1ffac228"
        "f9ca32f7d23df5d949f3e156f2e865f1ef75f3f586f6fa96fcffa4"
    ),
    "magma": (
        "00000402010903031106051a0a08220e0b2b130d33180f3d1d114622115028115a2f116336106a3d0f71"
        "430f764a107950127c57147e5d177f631980691c816f1e817621817c23828226818928818f2a81952c80"
        "9c2e7fa2307ea9327daf347bb63779bc3977c33b75c93e72cf4170d6446ddb486ae14c66e65163ea5661"
        "ee5c5ef2635df5695cf7715cf9785dfa805efb8761fc8f64fd9668fe9e6cfea571fead76feb47bfebb81"
        "fec387feca8dfed194fed99bfde0a2fde7a9fceeb0fcf6b8fcfdbf"
    ),
    "plasma": (
        "0d088719068b2206902a05933105963804993f049c46039f4c02a15302a35901a55f01a66600a76c00a8"
        "7201a87801a87e03a88405a78909a68f0da49511a29a169f9f1a9ca41e99a92396ae2792b22c8eb7308b"
        "bb3587bf3983c33e80c7427ccb4778cf4b75d25071d6546dd9596adc5e67e06263e36760e66c5ce87059"
        "eb7555ee7a52f07f4ff2844bf48a48f68f44f89441f99a3dfb9f3afca537fdab33fdb130feb72dfebd2a"
        "fdc328fdca26fcd025fbd724f9dd25f7e426f5eb27f2f227f0f921"
    ),
    "cividis": (
        "00224e00255400285b002b62002e6a0030700433711135701a386f213b6e273e6e2d416d32436d36466c"
        "3b496c3f4c6c434e6c47516c4b546c4f576c52596d565c6d5a5f6e5d626e61656f646770686a716b6d72"
        "6f70737273747576767978777c7b78807e788481798784788b87788f8a78938d789790779b93769f9676"
        "a39a75a79d74aba072afa371b3a670b7aa6ebbad6cbfb06bc3b469c8b766ccba64d0be61d4c15fd9c55c"
        "ddc958e1cc55e6d051ead44cefd748f4db42f8df3cfde334fee838"
    ),
    "coolwarm": (
        "3b4cc03f53c6445acc4961d24d68d7526edc5775e15d7be66282ea6788ee6c8ef17294f4779af77ca0f9"
        "82a5fb87aafc8db0fe93b4fe98b9ff9ebdffa3c2fea8c5feaec9fcb3ccfbb8d0f9bdd2f7c2d5f4c7d7f1"
        "ccd9eed0daead5dbe6d9dce1dddddde1dbd7e5d8d1e8d6cbecd3c5eed0bff1ccb9f3c8b3f4c4adf6c0a7"
        "f7bba0f7b69af7b194f7ab8df7a687f5a081f49a7bf29375f18d6fee8669ec7f63e8775de57058e16852"
        "de604dd95847d55042d0473dcb3e38c53334c0282fba162bb40426"
    ),
}
COLORMAPS = tuple(_TABLES)

# Per-level colours (linear RGBA) of grid boxes and legends: cool coarse levels, warm
# fine ones.
LEVEL_COLOURS = (
    (0.30, 0.45, 0.80, 1.0),
    (0.20, 0.70, 0.35, 1.0),
    (0.95, 0.65, 0.10, 1.0),
    (0.90, 0.25, 0.15, 1.0),
    (0.75, 0.25, 0.80, 1.0),
    (0.20, 0.75, 0.80, 1.0),
)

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
