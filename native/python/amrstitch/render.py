"""Progressive cell-projection rendering (thin wrapper over the native renderer).

Each pass is computed in C++ with the GIL released, so a UI thread can read
``RenderControl.progress`` and call ``RenderControl.cancel()`` while it runs. A cancelled
pass is not yielded: the iterator simply ends and ``control.cancelled`` is True.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

import numpy as np

from ._core import Camera, Mesh, RenderControl, Renderer, TransferFunction

__all__ = ["RenderPass", "render", "render_image", "REFERENCE_SAMPLES"]

# samples_per_cell of quality="reference": midpoint sums converge as 1/n^2, so 64 samples
# per cell crossing put the quadrature error far below the interpolation differences.
REFERENCE_SAMPLES = 64


@dataclass(frozen=True)
class RenderPass:
    """One progressive pass: a complete picture of the levels it contains."""

    image: np.ndarray  # (H, W, 4) float32, scene-linear, premultiplied alpha, row 0 on top
    levels: tuple[int, ...]
    stats: dict = field(default_factory=dict)


def _weights(values: Sequence[float] | None, name: str) -> list[float]:
    if values is None:
        return []
    out = [float(v) for v in values]
    if any(not np.isfinite(v) or v < 0 for v in out):
        raise ValueError(f"{name} must be finite and >= 0")
    return out


def render(
    mesh: Mesh,
    camera: Camera,
    tf: TransferFunction,
    level_opacity: Sequence[float] | None = None,
    level_saturation: Sequence[float] | None = None,
    order: str = "top-down",
    samples_per_cell: int = 2,
    mapping: str = "linear",
    quality: str | None = None,
    threads: int = 0,
    control: RenderControl | None = None,
    background: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
    tile_size: int = 32,
    progressive: bool = True,
    check_watertight: bool = False,
) -> Iterator[RenderPass]:
    """Render the mesh level by level; returns an iterator of RenderPass.

    order="top-down": pass k shows levels 0..k (coarse first, each finer level replacing
    the cells it refines). order="bottom-up": pass j shows the complete mesh's cells of
    the finest j+1 levels. The last pass of both orders is the complete image.
    level_opacity / level_saturation: per-level weights on the base transfer function
    (missing levels: 1). mapping: "linear" (paper) or "exact" (inverse trilinear map).
    quality="reference" means samples_per_cell=REFERENCE_SAMPLES and mapping="exact".
    threads=0 uses every core. background: premultiplied RGBA behind the volume.
    progressive=False computes only the last (complete) pass.
    check_watertight=True also projects the cells that are transparent under ``tf`` and
    checks that every pixel's ray segments chain into one: ``stats["unchained_pixels"]``
    counts the pixels that do not (it is None when unchecked). The image is the same bit
    for bit either way; the check costs time (1.1-1.4x on the shared datasets at 512x512
    in bench/common.py's view and transfer function).
    """
    if quality is not None:
        if quality != "reference":
            raise ValueError("quality must be None or 'reference'")
        samples_per_cell = REFERENCE_SAMPLES
        mapping = "exact"
    bg = [float(v) for v in background]
    renderer = Renderer(
        mesh,
        camera,
        tf,
        level_opacity=_weights(level_opacity, "level_opacity"),
        level_saturation=_weights(level_saturation, "level_saturation"),
        order=order,
        samples_per_cell=int(samples_per_cell),
        mapping=mapping,
        threads=int(threads),
        tile_size=int(tile_size),
        background=bg,
        check_watertight=bool(check_watertight),
    )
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


def render_image(mesh: Mesh, camera: Camera, tf: TransferFunction, **kwargs) -> RenderPass:
    """The complete image only (the last pass); raises RuntimeError if cancelled."""
    last = None
    kwargs.setdefault("progressive", False)
    for p in render(mesh, camera, tf, **kwargs):
        last = p
    if last is None:
        raise RuntimeError("render was cancelled")
    return last
