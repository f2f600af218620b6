"""Progressive cell-projection rendering (thin wrapper over the native renderer).

Each pass is computed in C++ with the GIL released, so a UI thread can read
``RenderControl.progress`` and call ``RenderControl.cancel()`` while it runs. A cancelled
pass is not yielded: the iterator simply ends and ``control.cancelled`` is True.

Ray ranges (depth compositing and bricks)
-----------------------------------------
Every camera ray is ``origin + t * direction`` with a unit direction, so ``t`` is the
world distance from the ray's origin (the eye of a perspective camera, the image plane of
an orthographic one); ``Camera.ray(px, py)`` returns both. Three optional arguments limit
each ray to a range of ``t`` and can be combined (the ranges intersect):

- ``depth``: an (H, W) array of ``t`` where each pixel's ray ends (opaque scene geometry
  in front of or inside the volume); ``inf`` means no limit, NaN is rejected. Render the
  volume with it and composite the result *over* the scene (premultiplied).
- ``clip``: an axis-aligned world box ``((x0, y0, z0), (x1, y1, z1))``: each ray keeps
  only its part inside the box (a spatial brick), or an (H, W, 2) array of per-pixel
  ``[t_near, t_far]``.

The cut is exact under compositing: each Riemann sample is a constant-colour slab over
its own piece of the cell crossing, placed by the whole crossing whatever the limits are,
and only the slab a limit passes through is shortened. Two renders with complementary
ranges (``[a, t]`` and ``[t, b]``, or bricks that share a face) therefore composite with
the over operator to the unlimited image up to rounding, and a depth inside a cell cuts
that cell instead of dropping it. Without any limit the image is bit for bit the one
rendered without these arguments.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from ._core import (
    Camera,
    Faces,
    Integration,
    Mapping,
    Mesh,
    PassOrder,
    RenderControl,
    Renderer,
    RenderSettings,
    TransferFunction,
    finest_level_for_view,
    level_cell_pixels,
)

__all__ = [
    "RenderPass",
    "ViewLevels",
    "render",
    "render_image",
    "render_settings",
    "view_levels",
    "REFERENCE_SAMPLES",
]

# samples_per_cell of quality="reference": midpoint sums converge as 1/n^2, so 64 samples
# per cell crossing put the quadrature error far below the interpolation differences.
REFERENCE_SAMPLES = 64

OrderName = Literal["top-down", "bottom-up"]
MappingName = Literal["linear", "exact"]
FacesName = Literal["exact", "triangles"]
IntegrationName = Literal["samples", "preintegrated"]
ClipBox = tuple[Sequence[float], Sequence[float]]

_ORDERS = {"top-down": PassOrder.TOP_DOWN, "bottom-up": PassOrder.BOTTOM_UP}
_MAPPINGS = {"linear": Mapping.LINEAR, "exact": Mapping.EXACT}
_FACES = {"exact": Faces.EXACT, "triangles": Faces.TRIANGLES}
_INTEGRATIONS = {"samples": Integration.SAMPLES, "preintegrated": Integration.PREINTEGRATED}


@dataclass(frozen=True)
class RenderPass:
    """One progressive pass: a complete picture of the levels it contains."""

    # (H, W, 4) float32 (float64 on request), scene-linear, premultiplied alpha, row 0 on top
    image: np.ndarray
    levels: tuple[int, ...]
    stats: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class ViewLevels:
    """Per level, the largest size in pixels of its cells in a view (0: none visible, inf:
    a box reaches the eye plane), and the finest level a render keeps."""

    cell_pixels: tuple[float, ...]
    finest_level: int


def _weights(values: Sequence[float] | None, name: str) -> list[float]:
    if values is None:
        return []
    out = [float(v) for v in values]
    if any(not np.isfinite(v) or v < 0 for v in out):
        raise ValueError(f"{name} must be finite and >= 0")
    return out


def _choice(table: dict, value: str, name: str):
    try:
        return table[value]
    except (KeyError, TypeError):
        names = " or ".join(repr(k) for k in table)
        raise ValueError(f"{name} must be {names}, not {value!r}") from None


def _min_cell_pixels(value: float) -> float:
    if not math.isfinite(value) or value < 0:
        raise ValueError("min_cell_pixels must be finite and >= 0")
    return float(value)


def _pixel_array(a: Any, shape: tuple[int, int], name: str) -> np.ndarray:
    arr = np.asarray(a, dtype=np.float64)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape} (height, width), not {arr.shape}")
    if np.isnan(arr).any():
        raise ValueError(f"{name} contains NaN")
    return arr


def _ray_range(
    camera: Camera, depth: Any, clip: ClipBox | np.ndarray | None, settings: RenderSettings
) -> None:
    shape = (camera.height, camera.width)
    t_near = t_far = None
    if depth is not None:
        t_far = _pixel_array(depth, shape, "depth")
    if clip is None:
        pass
    elif isinstance(clip, np.ndarray) and clip.ndim == 3:
        if clip.shape != (*shape, 2):
            raise ValueError(f"clip array must have shape {(*shape, 2)}, not {clip.shape}")
        t_near = _pixel_array(clip[..., 0], shape, "clip t_near")
        far = _pixel_array(clip[..., 1], shape, "clip t_far")
        t_far = far if t_far is None else np.minimum(t_far, far)
    else:
        try:
            box = np.asarray(clip, dtype=np.float64)
        except (TypeError, ValueError):
            box = np.zeros(0)
        if box.shape != (2, 3) or not np.isfinite(box).all() or (box[0] > box[1]).any():
            raise ValueError("clip box must be ((x0, y0, z0), (x1, y1, z1)), finite, lo <= hi")
        settings.clip_box = (tuple(box[0]), tuple(box[1]))
    if t_near is not None or t_far is not None:
        settings.set_ray_range(t_near, t_far)


def render_settings(
    camera: Camera,
    level_opacity: Sequence[float] | None = None,
    level_saturation: Sequence[float] | None = None,
    order: OrderName = "top-down",
    samples_per_cell: int = 2,
    mapping: MappingName = "linear",
    faces: FacesName = "exact",
    integration: IntegrationName = "samples",
    quality: Literal["reference"] | None = None,
    threads: int = 0,
    background: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
    tile_size: int = 32,
    check_watertight: bool = False,
    depth: np.ndarray | None = None,
    clip: ClipBox | np.ndarray | None = None,
    image_dtype: Literal["float32", "float64"] = "float32",
    reuse_memory_mb: float = 512.0,
    max_level: int | None = None,
    min_cell_pixels: float = 0.0,
) -> RenderSettings:
    """The native RenderSettings for render()'s arguments (validated, enums resolved)."""
    if quality is not None:
        if quality != "reference":
            raise ValueError("quality must be None or 'reference'")
        samples_per_cell = REFERENCE_SAMPLES
        mapping = "exact"
        faces = "exact"
        integration = "samples"
    s = RenderSettings()
    s.level_opacity = _weights(level_opacity, "level_opacity")
    s.level_saturation = _weights(level_saturation, "level_saturation")
    s.order = _choice(_ORDERS, order, "order")
    s.mapping = _choice(_MAPPINGS, mapping, "mapping")
    s.faces = _choice(_FACES, faces, "faces")
    s.integration = _choice(_INTEGRATIONS, integration, "integration")
    s.samples_per_cell = int(samples_per_cell)
    s.threads = int(threads)
    s.tile_size = int(tile_size)
    bg = [float(v) for v in background]
    if len(bg) != 4:
        raise ValueError("background must have 4 values")
    s.background = bg
    s.check_watertight = bool(check_watertight)
    s.double_image = _choice({"float32": False, "float64": True}, image_dtype, "image_dtype")
    if not math.isfinite(reuse_memory_mb) or reuse_memory_mb < 0:
        raise ValueError("reuse_memory_mb must be finite and >= 0")
    s.reuse_bytes = int(reuse_memory_mb * 2**20)
    if max_level is not None:
        if isinstance(max_level, bool) or int(max_level) != max_level or max_level < 0:
            raise ValueError("max_level must be None or an integer >= 0")
        s.max_level = int(max_level)
    s.min_cell_pixels = _min_cell_pixels(min_cell_pixels)
    _ray_range(camera, depth, clip, s)
    return s


def render(
    mesh: Mesh,
    camera: Camera,
    tf: TransferFunction,
    level_opacity: Sequence[float] | None = None,
    level_saturation: Sequence[float] | None = None,
    order: OrderName = "top-down",
    samples_per_cell: int = 2,
    mapping: MappingName = "linear",
    faces: FacesName = "exact",
    integration: IntegrationName = "samples",
    quality: Literal["reference"] | None = None,
    threads: int = 0,
    control: RenderControl | None = None,
    background: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
    tile_size: int = 32,
    progressive: bool = True,
    check_watertight: bool = False,
    depth: np.ndarray | None = None,
    clip: ClipBox | np.ndarray | None = None,
    image_dtype: Literal["float32", "float64"] = "float32",
    reuse_memory_mb: float = 512.0,
    max_level: int | None = None,
    min_cell_pixels: float = 0.0,
) -> Iterator[RenderPass]:
    """Render the mesh level by level; returns an iterator of RenderPass.

    order="top-down": pass k shows levels 0..k (coarse first, each finer level replacing
    the cells it refines). order="bottom-up": pass j shows the complete mesh's cells of
    the finest j+1 levels. The last pass of both orders is the complete image.
    level_opacity / level_saturation: per-level weights on the base transfer function
    (missing levels: 1). mapping: "linear" (paper) or "exact" (inverse trilinear map).
    faces: "exact" (default) meets stitch and border cells at the bilinear patches the
    interpolant has, so the image is the interpolant's; "triangles" splits each face
    into two triangles (the paper's approximation: a few per cent faster, off by the
    slivers between patch and triangles; bench/TRADEOFF.md has the cost and error of
    both). With "triangles", check_watertight also reports the pixels whose rays meet
    those slivers at the mesh's outer boundary (there the split leaves gaps or overhangs).
    integration: "samples" (default) integrates each cell crossing with samples_per_cell
    midpoint Riemann-sum samples (the paper); "preintegrated" cuts it into
    samples_per_cell pieces, takes the value as linear along each and integrates the
    transfer function over it from tabulated integrals (Engel et al. 2001: one lookup per
    piece; its cost and error against the samples are in bench/TRADEOFF.md).
    quality="reference" means samples_per_cell=REFERENCE_SAMPLES, mapping="exact",
    faces="exact" and integration="samples".
    threads=0 uses every core. background: premultiplied RGBA behind the volume.
    progressive=False computes only the last (complete) pass.
    check_watertight=True also projects the cells that are transparent under ``tf`` and
    checks that every pixel's ray segments chain into one: ``stats["unchained_pixels"]``
    counts the pixels that do not (it is None when unchecked): a gap, or a chain end that
    is not the ray's own limit, inside the pass's mesh (its outer boundary included). The
    image is the same bit for bit either way; the check costs time (about 3x for all
    passes of a 2.2M-cell generated shell at 512x512: it locates both ends of every chain
    in the mesh and builds the mesh of each top-down partial pass).
    depth: (H, W) distances along each camera ray where the ray ends (inf: no limit).
    clip: a world box ((x0, y0, z0), (x1, y1, z1)) or an (H, W, 2) array of per-pixel
    [t_near, t_far]; see the module docstring for how cut cells composite exactly.
    image_dtype="float64" keeps the images in double, for compositing several renders
    (bricks, depth layers) without float32 rounding in between.
    reuse_memory_mb: memory each pass may use to keep its ray segments for the next, so
    that pass k+1 computes only what level k+1 changes (the images are the same bit for
    bit); tiles beyond it are rendered from scratch, and 0 renders every pass from
    scratch. ``stats["reuse_bytes"]`` is what a pass kept, ``stats["reused_segments"]``
    how many of its segments it took from the pass before. What a pass keeps grows with
    the pixels and the cells they see: 74 MB for a 3.7M-cell hierarchy at 512x512 and
    345 MB at 1920x1080 (bench/bench_reuse_memory.py); progressive=False keeps nothing.
    max_level: render levels 0..max_level only (None: all). min_cell_pixels: per-view
    level choice, a level-of-detail knob: a level whose cells all appear smaller than this
    many pixels in this view (view_levels(): the longest cell edge at the box corner
    nearest the camera, over the visible boxes) is left out, with every finer level;
    level 0 always stays and 0 keeps every level. Either way the image is exactly that of
    the mesh of the levels kept (``Mesh(h, max_level=L)``), and the passes stop at L;
    what leaving levels out costs in error and saves in time is in bench/LEVELS.md.
    """
    settings = render_settings(
        camera,
        level_opacity=level_opacity,
        level_saturation=level_saturation,
        order=order,
        samples_per_cell=samples_per_cell,
        mapping=mapping,
        faces=faces,
        integration=integration,
        quality=quality,
        threads=threads,
        background=background,
        tile_size=tile_size,
        check_watertight=check_watertight,
        depth=depth,
        clip=clip,
        image_dtype=image_dtype,
        reuse_memory_mb=reuse_memory_mb,
        max_level=max_level,
        min_cell_pixels=min_cell_pixels,
    )
    renderer = Renderer(mesh, camera, tf, settings)
    first = 0 if progressive else renderer.num_passes - 1
    return _passes(renderer, mesh, control, first)


def _passes(
    renderer: Renderer, mesh: Mesh, control: RenderControl | None, first: int
) -> Iterator[RenderPass]:
    del mesh  # held by the generator so the mesh outlives the renderer
    for k in range(first, renderer.num_passes):
        if control is not None and control.cancelled:
            return
        out = renderer.render_pass(k, control)
        if out is None:
            return
        image, levels, stats = out
        yield RenderPass(image=image, levels=tuple(levels), stats=stats)


def view_levels(mesh: Mesh, camera: Camera, min_cell_pixels: float = 0.0) -> ViewLevels:
    """How large each level's cells appear in this view, and the finest level render()
    keeps with this min_cell_pixels (see render())."""
    pixels = level_cell_pixels(mesh, camera)
    return ViewLevels(
        tuple(pixels), finest_level_for_view(pixels, _min_cell_pixels(min_cell_pixels))
    )


def render_image(mesh: Mesh, camera: Camera, tf: TransferFunction, **kwargs: Any) -> RenderPass:
    """The complete image only (the last pass); raises RuntimeError if cancelled."""
    last = None
    kwargs.setdefault("progressive", False)
    for p in render(mesh, camera, tf, **kwargs):
        last = p
    if last is None:
        raise RuntimeError("render was cancelled")
    return last
