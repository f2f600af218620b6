"""The over operator on premultiplied RGBA images and its tree reduction.

over(front, back) = front + (1 - alpha(front)) * back is associative, so the brick images
can be combined pairwise in any tree that keeps their front-to-back order. The k-d tree
of the split is such a tree: each inner node composites its two children, nearer child
in front, which is a reduction of depth log2(bricks).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from .kdtree import Layout, Node, front_low


def over(front: np.ndarray, back: np.ndarray) -> np.ndarray:
    """Premultiplied `front` over `back`, (H, W, 4) float32 each (NumPy, no pixel loop)."""
    front = np.asarray(front, dtype=np.float32)
    back = np.asarray(back, dtype=np.float32)
    if front.shape != back.shape or front.shape[-1] != 4:
        raise ValueError(f"images differ in shape: {front.shape} and {back.shape}")
    out = (np.float32(1.0) - front[..., 3:4]) * back
    out += front
    return out


def over_all(images_front_to_back: Sequence[np.ndarray]) -> np.ndarray:
    """A sequence composited front to back, left to right (the serial reference)."""
    out = np.asarray(images_front_to_back[0], dtype=np.float32)
    for img in images_front_to_back[1:]:
        out = over(out, img)
    return out


def reduce_tree(
    root: Node,
    layout: Layout,
    camera: object,
    leaf: Callable[[int], object],
    combine: Callable[[object, object], object],
) -> object:
    """Fold the k-d tree: leaf(brick) at the leaves, combine(front, back) at inner nodes
    with the child nearer the camera in front. With Dask futures as values, every inner
    node becomes one task and independent subtrees composite in parallel."""

    def walk(node: Node) -> object:
        if node.is_leaf:
            return leaf(node.brick)
        low, high = walk(node.low), walk(node.high)
        return combine(low, high) if front_low(node, layout, camera) else combine(high, low)

    return walk(root)
