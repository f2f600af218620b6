"""Grid boxes drawn into a render: per-level colours, line width in pixels.

The edges are sampled densely in data space (twice per pixel of their projected
length), projected with the render's own Camera and splatted as discs of the line
width; all of it is NumPy over whole arrays.

Two ways to put the lines into a render:
- ``draw_boxes``: over the volume (cheap; used for the progressive passes);
- ``line_layer`` + ``composite_at_depth``: depth-correct. The layer records, per
  pixel, the distance along the camera ray of the nearest line point; rendering the
  volume again with ``render(..., depth=that)`` gives what lies in front of the lines,
  whose transmittance dims them: out = front + T_front * line + (1 - a_line) * (full -
  front), exact under the over operator.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .colormaps import LEVEL_COLOURS

__all__ = ["box_edges", "composite_at_depth", "draw_boxes", "line_layer"]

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


def _samples(camera: object, edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points along every edge, about two per pixel of projected length: (pixel
    coordinates (S, 2), world points (S, 3))."""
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
    return camera.project(pts), pts


def _ray_distance(camera: object, pts: np.ndarray) -> np.ndarray:
    """t of world points along their camera rays (from the eye, or from the image plane
    of an orthographic camera)."""
    origin, direction, _tmin, _tmax = camera.ray(0, 0)
    origin, direction = np.asarray(origin), np.asarray(direction)
    if camera.is_orthographic:
        return (pts - origin) @ direction
    return np.linalg.norm(pts - origin, axis=1)


def line_layer(
    shape: tuple[int, int],
    camera: object,
    edges_by_level: Sequence[tuple[int, np.ndarray]],
    width: float = 1.0,
    opacity: float = 1.0,
    colours: Sequence[Sequence[float]] = LEVEL_COLOURS,
) -> tuple[np.ndarray, np.ndarray]:
    """The lines alone: (premultiplied RGBA (H, W, 4), depth (H, W)), finer levels on
    top; depth is the ray distance of the nearest line point, inf where there is none."""
    h, w = shape
    layer = np.zeros((h, w, 4), dtype=np.float32)
    depth = np.full((h, w), np.inf)
    r = max(0.5, float(width) / 2.0)
    reach = int(np.ceil(r))
    oy, ox = np.mgrid[-reach : reach + 1, -reach : reach + 1]
    disc = (ox**2 + oy**2) <= r * r + 1e-9
    offsets = np.stack([ox[disc], oy[disc]], axis=1)
    for level, edges in sorted(edges_by_level, key=lambda item: item[0]):
        if len(edges) == 0:
            continue
        px, pts = _samples(camera, np.asarray(edges, dtype=np.float64))
        ok = np.isfinite(px).all(axis=1)
        px, pts = px[ok], pts[ok]
        dist = np.repeat(_ray_distance(camera, pts), len(offsets))
        pix = (np.floor(px)[:, None, :].astype(np.int64) + offsets[None]).reshape(-1, 2)
        keep = (pix[:, 0] >= 0) & (pix[:, 0] < w) & (pix[:, 1] >= 0) & (pix[:, 1] < h)
        pix, dist = pix[keep], dist[keep]
        mask = np.zeros((h, w), dtype=bool)
        mask[pix[:, 1], pix[:, 0]] = True
        np.minimum.at(depth, (pix[:, 1], pix[:, 0]), dist)
        colour = np.array(colours[level % len(colours)][:3], dtype=np.float32)
        layer[mask] = np.append(colour * float(opacity), float(opacity))
    return layer, depth


def draw_boxes(
    image: np.ndarray,
    camera: object,
    edges_by_level: Sequence[tuple[int, np.ndarray]],
    width: float = 1.0,
    opacity: float = 1.0,
    colours: Sequence[Sequence[float]] = LEVEL_COLOURS,
) -> np.ndarray:
    """The image (H, W, 4 premultiplied) with the lines drawn over it (not dimmed by
    the volume in front of them: see composite_at_depth)."""
    layer, _depth = line_layer(image.shape[:2], camera, edges_by_level, width, opacity, colours)
    return (layer + (1.0 - layer[..., 3:4]) * np.asarray(image, dtype=np.float32)).astype(
        np.float32
    )


def composite_at_depth(full: np.ndarray, front: np.ndarray, layer: np.ndarray) -> np.ndarray:
    """Lines between the volume in front of them (`front`: rendered with the layer's
    depth) and the rest (`full` - `front`)."""
    full = np.asarray(full, dtype=np.float64)
    front = np.asarray(front, dtype=np.float64)
    line = np.asarray(layer, dtype=np.float64)
    t_front = 1.0 - front[..., 3:4]
    out = front + t_front * line + (1.0 - line[..., 3:4]) * (full - front)
    return out.astype(np.float32)
