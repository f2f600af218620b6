"""A small generated plotfile series for the Blender tests: a blob moving along x, its
refined boxes following it (step 1 has two level-1 boxes, step 2 a level 2)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import amrstitch

N0 = 16
DX0 = 1.0 / N0


def _blob(level_dx: float, lo: tuple, hi: tuple, centre: float) -> np.ndarray:
    axes = [(np.arange(lo[a], hi[a] + 1) + 0.5) * level_dx for a in range(3)]
    x, y, z = np.meshgrid(*axes, indexing="ij")
    r2 = (x - centre) ** 2 + (y - 0.5) ** 2 + (z - 0.5) ** 2
    return 1.0 + 4.0 * np.exp(-r2 / (2 * 0.12**2))


def step_boxes(step: int) -> list[tuple[int, tuple, tuple]]:
    x0 = 3 + 2 * step
    if step == 1:  # two boxes side by side in y
        level1 = [(1, (2 * x0, 8, 8), (2 * x0 + 11, 15, 23)),
                  (1, (2 * x0, 16, 8), (2 * x0 + 11, 23, 23))]  # fmt: skip
    else:
        level1 = [(1, (2 * x0, 8, 8), (2 * x0 + 11, 23, 23))]
    level2 = [(2, (4 * x0 + 4, 20, 20), (4 * x0 + 19, 43, 43))] if step == 2 else []
    return [(0, (0, 0, 0), (N0 - 1,) * 3), *level1, *level2]


def write_series(folder: Path, steps: int = 3, prefix: str = "plt") -> list[Path]:
    """Write `steps` plotfiles <prefix>00000... into folder; time 0.1 per step."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for step in range(steps):
        centre = 0.35 + 0.15 * step
        items = []
        for level, lo, hi in step_boxes(step):
            items.append((level, lo, hi, _blob(DX0 / 2**level, lo, hi, centre)))
        levels = max(item[0] for item in items) + 1
        path = folder / f"{prefix}{step:05d}"
        amrstitch.write_plotfile(
            items, path, fields=["density"], origin=0.0, dx0=DX0, ratios=[2] * (levels - 1),
            domain=((0, 0, 0), (N0 - 1,) * 3), time=0.1 * step,
        )  # fmt: skip
        paths.append(path)
    return paths


def boxes_per_level(path: Path) -> list[int]:
    h = amrstitch.load(path)
    return [h.num_boxes(level) for level in range(h.num_levels)]
