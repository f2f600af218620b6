"""Generated AMR hierarchies for benchmarks: a refined spherical shell, as a blast wave
produces, clustered into small boxes the way AMR codes tag and cluster cells."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

import amrstitch


def shell_boxes(
    n0: int,
    levels: int,
    block: int | Sequence[int] = 4,
    radius: float = 0.3,
    width: float | Sequence[float] = 0.08,
    ratios: Sequence[int] | None = None,
):
    """Boxes (level, lo, hi) refining blocks of `block` coarse cells near a sphere.

    block and width may be given per refined level (level 1 first); a single width
    shrinks by 1.2 per level. ratios: refinement ratio of each level (default 2).
    A block is refined only where the level below covers it with one cell to spare, so
    the result is properly nested."""
    ratios = list(ratios) if ratios is not None else [2] * (levels - 1)
    blocks = [block] * (levels - 1) if isinstance(block, int) else list(block)
    if isinstance(width, (int, float)):
        widths = [width / 1.2**lv for lv in range(levels - 1)]
    else:
        widths = list(width)
    boxes = []
    covered = np.ones((n0,) * 3, bool)  # level-l cells that exist
    n = n0
    for level in range(levels - 1):
        b, r = blocks[level], ratios[level]
        nb = n // b
        c = (np.arange(nb) + 0.5) / nb
        x, y, z = np.meshgrid(c, c, c, indexing="ij")
        dist = np.sqrt((x - 0.5) ** 2 + (y - 0.5) ** 2 + (z - 0.5) ** 2)
        tagged = np.abs(dist - radius) < widths[level]
        # Keep blocks whose one-cell neighbourhood exists on this level.
        grown = np.pad(covered, 1, constant_values=True)
        ok = np.zeros_like(tagged)
        for i, j, k in np.argwhere(tagged):
            s = grown[i * b : (i + 1) * b + 2, j * b : (j + 1) * b + 2, k * b : (k + 1) * b + 2]
            ok[i, j, k] = s.all()
        fine = np.zeros((r * n,) * 3, bool)
        side = r * b
        for i, j, k in np.argwhere(ok):
            lo = np.array([i, j, k]) * side
            boxes.append(
                (level + 1, tuple(int(v) for v in lo), tuple(int(v) for v in lo + side - 1))
            )
            fine[lo[0] : lo[0] + side, lo[1] : lo[1] + side, lo[2] : lo[2] + side] = True
        covered = fine
        n *= r
    return boxes


def blast_field(x, y, z):
    r = np.sqrt((x - 0.5) ** 2 + (y - 0.5) ** 2 + (z - 0.5) ** 2)
    return 1.0 + 4.0 * np.exp(-(((r - 0.3) / 0.03) ** 2))


def shell_hierarchy(
    n0: int = 32,
    levels: int = 3,
    field: Callable = blast_field,
    ratios: Sequence[int] | None = None,
    **layout,
) -> amrstitch.Hierarchy:
    """Unit cube, n0^3 base cells, ratio 2 per level unless `ratios` says otherwise;
    `layout` goes to shell_boxes (block, radius, width)."""
    ratios = list(ratios) if ratios is not None else [2] * (levels - 1)
    dx0 = 1.0 / n0
    scale = np.cumprod([1, *ratios])
    arrays = []
    boxes = [(0, (0, 0, 0), (n0 - 1,) * 3), *shell_boxes(n0, levels, ratios=ratios, **layout)]
    for level, lo, hi in boxes:
        dx = dx0 / scale[level]
        axes = [(np.arange(lo[a], hi[a] + 1) + 0.5) * dx for a in range(3)]
        arrays.append((level, lo, hi, field(*np.meshgrid(*axes, indexing="ij"))))
    return amrstitch.Hierarchy.from_arrays((0, 0, 0), dx0, ratios, arrays, source="<shell>")


# Production shape (issue 16): ratios 2 then 4, boxes of 16^3 cells on both refined
# levels, and a field with structure at every level: a broad off-centre blob that level 0
# resolves, the blast shell (level 1 holds its envelope) and ripples on the shell with a
# wavelength of 0.025 (1.6 level-0 cells, 12.8 level-2 cells at n0 = 64) that only the
# finest level resolves.
RIPPLE = 2.0 * np.pi / 0.025


def production_field(x, y, z):
    r = np.sqrt((x - 0.5) ** 2 + (y - 0.5) ** 2 + (z - 0.5) ** 2)
    blob = np.exp(-((x - 0.3) ** 2 + (y - 0.65) ** 2 + (z - 0.55) ** 2) / 0.02)
    ripple = np.sin(RIPPLE * x) * np.sin(RIPPLE * y) * np.sin(RIPPLE * z)
    return 1.0 + 2.5 * blob + 4.0 * np.exp(-(((r - 0.3) / 0.03) ** 2)) * (1.0 + 0.25 * ripple)


# name: (n0, blocks and widths of the tagged band per refined level); 3.67M cells in 833
# boxes, 40.0M cells in 9,257 boxes, and a small one for smoke runs.
PRODUCTION = {
    "gen_3.7M": (64, (8, 4), (0.06, 0.035)),
    "gen_40M": (128, (8, 4), (0.05, 0.02)),
    "gen_small": (32, (4, 2), (0.06, 0.035)),
}


def production_hierarchy(name: str) -> amrstitch.Hierarchy:
    n0, blocks, widths = PRODUCTION[name]
    return shell_hierarchy(n0, 3, production_field, ratios=(2, 4), block=blocks, width=widths)
