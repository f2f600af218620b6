"""Generated AMR hierarchies for benchmarks: a refined spherical shell, as a blast wave
produces, clustered into small boxes the way AMR codes tag and cluster cells."""

from __future__ import annotations

import numpy as np

import amrstitch


def shell_boxes(n0: int, levels: int, block: int = 4, radius: float = 0.3, width: float = 0.08):
    """Boxes (level, lo, hi) refining blocks of `block` coarse cells near a sphere.

    A block is refined only where the level below covers it with one cell to spare, so
    the result is properly nested."""
    boxes = []
    covered = np.ones((n0,) * 3, bool)  # level-l cells that exist
    for level in range(levels - 1):
        n = n0 * 2**level
        nb = n // block
        c = (np.arange(nb) + 0.5) / nb
        x, y, z = np.meshgrid(c, c, c, indexing="ij")
        r = np.sqrt((x - 0.5) ** 2 + (y - 0.5) ** 2 + (z - 0.5) ** 2)
        tagged = np.abs(r - radius) < width / (1.2**level)
        # Keep blocks whose one-cell neighbourhood exists on this level.
        grown = np.pad(covered, 1, constant_values=True)
        ok = np.zeros_like(tagged)
        for i, j, k in np.argwhere(tagged):
            s = grown[
                i * block : (i + 1) * block + 2,
                j * block : (j + 1) * block + 2,
                k * block : (k + 1) * block + 2,
            ]
            ok[i, j, k] = s.all()
        fine = np.zeros((2 * n,) * 3, bool)
        for i, j, k in np.argwhere(ok):
            lo = np.array([i, j, k]) * block * 2
            boxes.append(
                (level + 1, tuple(int(v) for v in lo), tuple(int(v) for v in lo + 2 * block - 1))
            )
            fine[
                lo[0] : lo[0] + 2 * block, lo[1] : lo[1] + 2 * block, lo[2] : lo[2] + 2 * block
            ] = True
        covered = fine
    return boxes


def blast_field(x, y, z):
    r = np.sqrt((x - 0.5) ** 2 + (y - 0.5) ** 2 + (z - 0.5) ** 2)
    return 1.0 + 4.0 * np.exp(-(((r - 0.3) / 0.03) ** 2))


def shell_hierarchy(n0: int = 32, levels: int = 3, field=blast_field) -> amrstitch.Hierarchy:
    """Unit cube, n0^3 base cells, ratio 2 per level."""
    dx0 = 1.0 / n0
    arrays = []
    for level, lo, hi in [(0, (0, 0, 0), (n0 - 1,) * 3), *shell_boxes(n0, levels)]:
        dx = dx0 / 2**level
        axes = [(np.arange(lo[a], hi[a] + 1) + 0.5) * dx for a in range(3)]
        arrays.append((level, lo, hi, field(*np.meshgrid(*axes, indexing="ij"))))
    ratios = [2] * (levels - 1)
    return amrstitch.Hierarchy.from_arrays((0, 0, 0), dx0, ratios, arrays, source="<shell>")
