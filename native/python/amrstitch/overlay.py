"""Grid boxes drawn into a render: per-level colours, line width in pixels.

The edges are sampled densely in data space (twice per pixel of their projected
length), projected with the render's own Camera and splatted as discs of the line
width; all of it is NumPy over whole arrays. Lines are composited over the volume:
a line behind dense volume is not yet dimmed by the volume in front of it (that needs
the renderer's per-pixel ray end, `render(..., depth=...)`, which is not available).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .colormaps import LEVEL_COLOURS

__all__ = ["box_edges", "draw_boxes"]

_CORNER_BITS = (np.arange(8)[:, None] >> np.arange(3)[None, :]) & 1
_EDGES = np.array([(c, c | (1 << a)) for c in range(8) for a in range(3) if not c & (1 << a)])
_MAX_SAMPLES = 4_000_000  # bounds memory on huge hierarchies seen close up


def box_edges(hierarchy: object, level: int) -> np.ndarray:
    """(12 n, 2, 3) end points, in data coordinates, of the edges of a level's boxes."""
    boxes = np.asarray(hierarchy.boxes(level), dtype=np.float64)
    if boxes.size == 0:
        return np.zeros((0, 2, 3))
    dx, origin = np.asarray(hierarchy.dx(level)), np.asarray(hierarchy.origin)
    lo, hi = origin + boxes[:, 0] * dx, origin + (boxes[:, 1] + 1) * dx
    corners = np.where(_CORNER_BITS[None] == 1, hi[:, None, :], lo[:, None, :])  # (n, 8, 3)
    return corners[:, _EDGES].reshape(-1, 2, 3)


def _samples(camera: object, edges: np.ndarray) -> np.ndarray:
    """Points along every edge, about two per pixel of projected length."""
    ends = camera.project(edges.reshape(-1, 3)).reshape(-1, 2, 2)
    length = np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1)
    count = np.where(np.isfinite(length), np.ceil(2 * length) + 1, 65).astype(np.int64)
    count = np.clip(count, 2, 8192)
    if count.sum() > _MAX_SAMPLES:
        count = np.maximum(2, (count * (_MAX_SAMPLES / count.sum())).astype(np.int64))
    edge = np.repeat(np.arange(len(edges)), count)
    start = np.cumsum(count) - count
    t = (np.arange(count.sum()) - start[edge]) / (count[edge] - 1)
    pts = edges[edge, 0] + t[:, None] * (edges[edge, 1] - edges[edge, 0])
    return camera.project(pts)


def draw_boxes(
    image: np.ndarray,
    camera: object,
    edges_by_level: Sequence[tuple[int, np.ndarray]],
    width: float = 1.0,
    opacity: float = 1.0,
    colours: Sequence[Sequence[float]] = LEVEL_COLOURS,
) -> np.ndarray:
    """The image (H, W, 4 premultiplied) with the edges drawn over it, finer levels on
    top. edges_by_level: (level, (E, 2, 3) end points) in the camera's coordinates."""
    out = np.array(image, dtype=np.float32, copy=True)
    h, w = out.shape[:2]
    r = max(0.5, float(width) / 2.0)
    reach = int(np.ceil(r))
    oy, ox = np.mgrid[-reach : reach + 1, -reach : reach + 1]
    disc = (ox**2 + oy**2) <= r * r + 1e-9
    offsets = np.stack([ox[disc], oy[disc]], axis=1)
    for level, edges in sorted(edges_by_level, key=lambda item: item[0]):
        if len(edges) == 0:
            continue
        pts = _samples(camera, np.asarray(edges, dtype=np.float64))
        pts = pts[np.isfinite(pts).all(axis=1)]
        pix = np.floor(pts)[:, None, :].astype(np.int64) + offsets[None]
        pix = pix.reshape(-1, 2)
        keep = (pix[:, 0] >= 0) & (pix[:, 0] < w) & (pix[:, 1] >= 0) & (pix[:, 1] < h)
        mask = np.zeros((h, w), dtype=bool)
        mask[pix[keep, 1], pix[keep, 0]] = True
        colour = np.array(colours[level % len(colours)][:3], dtype=np.float32)
        a = float(opacity)
        line = np.append(colour * a, a).astype(np.float32)
        out[mask] = line + (1.0 - a) * out[mask]
    return out
