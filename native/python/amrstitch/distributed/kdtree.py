"""A k-d split of the domain into bricks balanced by cell count, and their view order.

Bricks are boxes of level-0 cells (inclusive index bounds); their faces are level-0 cell
faces, which are cell faces of every level, so no cell of any level straddles a brick
face unevenly and the world planes are exact lattice planes. The tree is split at the
plane that best divides the cells (all levels counted: each is loaded and meshed) in
proportion to the number of bricks on each side, along the region's longest axis.

The layout comes from box lists only (plotfile Cell_H headers, or a Hierarchy's boxes):
no field data is needed to plan.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Layout:
    """What the split needs to know about a hierarchy: its boxes, no data."""

    boxes: tuple[np.ndarray, ...]  # per level: (n, 2, 3) int64 inclusive lo/hi
    ratios: tuple[int, ...]  # ratio from level l to l + 1
    domain: tuple[tuple[int, int, int], tuple[int, int, int]]  # level-0 inclusive bounds
    origin: tuple[float, float, float]  # world position of level-0 index 0
    dx0: tuple[float, float, float]

    @property
    def scale(self) -> list[int]:
        """Refinement of each level relative to level 0."""
        out = [1]
        for r in self.ratios[: len(self.boxes) - 1]:
            out.append(out[-1] * int(r))
        return out

    def world(self, box: Brick) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """The world bounds of a brick, by the same expression as a level-0 cell corner."""
        o, d = self.origin, self.dx0
        lo = tuple(o[a] + box.lo[a] * d[a] for a in range(3))
        hi = tuple(o[a] + (box.hi[a] + 1) * d[a] for a in range(3))
        return lo, hi

    @property
    def num_cells(self) -> int:
        return int(sum(np.prod(b[:, 1] - b[:, 0] + 1, axis=1).sum() for b in self.boxes))


def layout_of_hierarchy(h: object) -> Layout:
    boxes = tuple(np.asarray(h.boxes(lev), dtype=np.int64) for lev in range(h.num_levels))
    dom = h.domain(0)
    return Layout(
        boxes,
        tuple(int(r) for r in h.ratios),
        (tuple(int(v) for v in dom[0]), tuple(int(v) for v in dom[1])),
        tuple(float(v) for v in h.origin),
        tuple(float(v) for v in h.dx(0)),
    )


@dataclass(frozen=True)
class Brick:
    """A box of level-0 cells, inclusive."""

    lo: tuple[int, int, int]
    hi: tuple[int, int, int]

    def grown(self, g: int, within: Brick) -> Brick:
        lo = tuple(max(self.lo[a] - g, within.lo[a]) for a in range(3))
        hi = tuple(min(self.hi[a] + g, within.hi[a]) for a in range(3))
        return Brick(lo, hi)


@dataclass(frozen=True)
class Node:
    """A k-d tree node: a leaf holds a brick index; an inner node splits `axis` at the
    level-0 plane `plane` (cells < plane go to `low`)."""

    region: Brick
    brick: int = -1
    axis: int = -1
    plane: int = 0
    low: Node | None = None
    high: Node | None = None

    @property
    def is_leaf(self) -> bool:
        return self.brick >= 0


def _slab_counts(layout: Layout, region: Brick, axis: int) -> np.ndarray:
    """Cells of every level inside `region`, per level-0 slab along `axis`."""
    n = region.hi[axis] - region.lo[axis] + 1
    total = np.zeros(n, dtype=np.float64)
    other = [a for a in range(3) if a != axis]
    for level, boxes in enumerate(layout.boxes):
        if len(boxes) == 0:
            continue
        s = layout.scale[level]
        rlo = np.array(region.lo, dtype=np.int64) * s
        rhi = (np.array(region.hi, dtype=np.int64) + 1) * s - 1
        lo = np.maximum(boxes[:, 0], rlo)
        hi = np.minimum(boxes[:, 1], rhi)
        keep = np.all(hi >= lo, axis=1)
        lo, hi = lo[keep], hi[keep]
        if len(lo) == 0:
            continue
        area = (hi[:, other[0]] - lo[:, other[0]] + 1) * (hi[:, other[1]] - lo[:, other[1]] + 1)
        # A difference array over this level's planes, then planes summed into slabs.
        diff = np.zeros(n * s + 1, dtype=np.float64)
        np.add.at(diff, lo[:, axis] - rlo[axis], area)
        np.add.at(diff, hi[:, axis] - rlo[axis] + 1, -area)
        total += np.cumsum(diff[:-1]).reshape(n, s).sum(axis=1)
    return total


def split(layout: Layout, count: int) -> tuple[list[Brick], Node]:
    """`count` bricks tiling the level-0 domain, and the k-d tree over them."""
    if count < 1:
        raise ValueError(f"brick count {count} must be >= 1")
    bricks: list[Brick] = []

    def build(region: Brick, n: int) -> Node:
        extent = [region.hi[a] - region.lo[a] + 1 for a in range(3)]
        if n == 1 or max(extent) < 2:
            if n > 1:
                raise ValueError(f"the domain is too small for {count} bricks")
            bricks.append(region)
            return Node(region, brick=len(bricks) - 1)
        n_low = n // 2
        best = None
        for axis in sorted(range(3), key=lambda a: -extent[a]):
            if extent[axis] < 2:
                continue
            counts = _slab_counts(layout, region, axis)
            cum = np.cumsum(counts)
            want = cum[-1] * n_low / n
            # Planes between slabs i and i + 1 (i = 0 .. extent - 2).
            k = int(np.argmin(np.abs(cum[:-1] - want)))
            err = abs(cum[k] - want) / max(cum[-1], 1.0)
            # Prefer the longest axis unless another divides the cells clearly better.
            if best is None or err < best[0] - 0.05:
                best = (err, axis, region.lo[axis] + k + 1)
        _, axis, plane = best
        lo_hi = list(region.hi)
        lo_hi[axis] = plane - 1
        hi_lo = list(region.lo)
        hi_lo[axis] = plane
        low = build(Brick(region.lo, tuple(lo_hi)), n_low)
        high = build(Brick(tuple(hi_lo), region.hi), n - n_low)
        return Node(region, axis=axis, plane=plane, low=low, high=high)

    root = build(Brick(*layout.domain), count)
    return bricks, root


def eye_and_direction(camera: object) -> tuple[np.ndarray, np.ndarray, bool]:
    """World eye position and view direction of a camera, and whether it is orthographic."""
    inv = np.linalg.inv(np.asarray(camera.world_to_camera, dtype=np.float64))
    eye = inv[:3, 3]
    direction = -inv[:3, 2]
    return eye, direction / np.linalg.norm(direction), bool(camera.is_orthographic)


def front_low(node: Node, layout: Layout, camera: object) -> bool:
    """Whether the low side of an inner node is in front for every ray of the camera."""
    eye, direction, ortho = eye_and_direction(camera)
    a = node.axis
    if ortho:
        return direction[a] >= 0  # rays run towards +axis: the low side is met first
    plane = layout.origin[a] + node.plane * layout.dx0[a]
    return eye[a] < plane


def view_order(root: Node, layout: Layout, camera: object) -> list[int]:
    """Brick indices front to back for the camera (a perspective camera's eye decides
    per split plane, an orthographic camera's direction)."""
    out: list[int] = []

    def walk(node: Node) -> None:
        if node.is_leaf:
            out.append(node.brick)
            return
        near_low = front_low(node, layout, camera)
        walk(node.low if near_low else node.high)
        walk(node.high if near_low else node.low)

    walk(root)
    return out


def brick_cells(layout: Layout, brick: Brick) -> int:
    """Cells of every level inside a brick (what its split balanced)."""
    return int(_slab_counts(layout, brick, 0).sum())


def bricks_of(root: Node) -> Sequence[Brick]:
    out: list[tuple[int, Brick]] = []

    def walk(node: Node) -> None:
        if node.is_leaf:
            out.append((node.brick, node.region))
        else:
            walk(node.low)
            walk(node.high)

    walk(root)
    return [b for _, b in sorted(out, key=lambda t: t[0])]
