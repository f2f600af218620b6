"""Generated AMR hierarchies for tests: every kind of level transition the mesh must handle.

Each case is a list of (level, lo, hi) boxes plus ratios; the field is sampled at cell
centres from a function of position, so tests know the exact answer.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

import amrstitch

Field = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]


def linear_field(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    return 1.0 + 2.0 * x - 3.0 * y + 0.5 * z


def smooth_field(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    return np.sin(3.0 * x) * np.cos(2.0 * y) + z * z


def build(
    boxes: list[tuple[int, tuple, tuple]],
    ratios: list[int],
    n0: int = 16,
    dx0: float = 0.1,
    origin: tuple = (0.0, 0.0, 0.0),
    field: Field = linear_field,
) -> amrstitch.Hierarchy:
    """Level 0 covers [0, n0)^3; `boxes` lists the finer boxes."""
    dxs = [dx0]
    for r in ratios:
        dxs.append(dxs[-1] / r)
    arrays = []
    for level, lo, hi in [(0, (0, 0, 0), (n0 - 1,) * 3), *boxes]:
        axes = [origin[a] + (np.arange(lo[a], hi[a] + 1) + 0.5) * dxs[level] for a in range(3)]
        x, y, z = np.meshgrid(*axes, indexing="ij")
        arrays.append((level, lo, hi, field(x, y, z)))
    return amrstitch.Hierarchy.from_arrays(origin, dx0, ratios, arrays, source="<generated>")


def scaled(r: int, lo: tuple, hi: tuple) -> tuple:
    """A box given in level-0 cells, refined by r (inclusive hi)."""
    return tuple(v * r for v in lo), tuple((v + 1) * r - 1 for v in hi)


def case_boxes(name: str) -> tuple[list, list[int]]:
    """Box layouts by name: (boxes, ratios)."""
    if name.startswith("lshape_r"):
        r = int(name[len("lshape_r") :])
        return [
            (1, *scaled(r, (4, 4, 4), (9, 7, 8))),
            (1, *scaled(r, (4, 8, 4), (6, 11, 8))),
        ], [r]
    if name == "mixed_2_4":
        return [
            (1, *scaled(2, (3, 3, 3), (12, 11, 10))),
            (2, *scaled(8, (5, 5, 5), (8, 9, 7))),
        ], [2, 4]
    if name == "touching":
        # Level-1 boxes meeting along faces, edges and at a single corner.
        return [
            (1, *scaled(2, (3, 3, 3), (6, 6, 6))),
            (1, *scaled(2, (7, 3, 3), (9, 6, 6))),  # face neighbour
            (1, *scaled(2, (3, 7, 7), (6, 9, 9))),  # edge neighbour
            (1, *scaled(2, (7, 7, 7), (10, 10, 10))),  # corner neighbour of the first
        ], [2]
    if name == "boundary":
        # Fine boxes touching the domain boundary on the low and the high side.
        return [
            (1, *scaled(2, (0, 0, 0), (5, 6, 4))),
            (1, *scaled(2, (10, 9, 11), (15, 15, 15))),
        ], [2]
    if name == "deep":
        boxes = []
        lo, hi = 3, 12
        for level in range(1, 5):
            lo, hi = 2 * (lo + 1), 2 * (hi - 1) + 1
            boxes.append((level, (lo,) * 3, (hi,) * 3))
        return boxes, [2, 2, 2, 2]
    raise KeyError(name)


CASES = ["lshape_r2", "lshape_r3", "lshape_r4", "mixed_2_4", "touching", "boundary", "deep"]


def case(name: str, field: Field = linear_field) -> amrstitch.Hierarchy:
    boxes, ratios = case_boxes(name)
    return build(boxes, ratios, field=field)


def dual_domain(h: amrstitch.Hierarchy) -> tuple[np.ndarray, np.ndarray]:
    """The box between the outermost level-0 cell centres."""
    (lo, hi) = h.domain(0)
    dx = np.array(h.dx(0))
    o = np.array(h.origin)
    return o + (np.array(lo) + 0.5) * dx, o + (np.array(hi) + 0.5) * dx
