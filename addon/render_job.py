"""A render split in two: a snapshot of the scene (main thread, bpy) and the passes
(any thread, amrstitch only; the core releases the GIL while it works)."""

from collections.abc import Iterator
from dataclasses import dataclass, field

import bpy
import numpy as np

from amrstitch.cli import slab_opacity  # shared with the batch CLI

from . import camera, dataset, transfer


@dataclass
class RenderSnapshot:
    """Everything a render needs, as plain data: safe to hand to a worker thread."""

    name: str
    path: str
    field: str | None
    max_level: int | None
    view: np.ndarray | None
    projection: np.ndarray | None
    width: int
    height: int
    rgba: np.ndarray
    vmin: float
    vmax: float
    value_scale: str
    level_opacity: list[float]
    level_saturation: list[float]
    order: str
    samples_per_cell: int
    mapping: str
    check_watertight: bool = False
    extra: dict = field(default_factory=dict)


def active_dataset(scene: bpy.types.Scene) -> bpy.types.Collection | None:
    coll = scene.amr.dataset
    return coll if coll is not None and coll.amr.is_dataset else None


def snapshot(
    scene: bpy.types.Scene, coll: bpy.types.Collection | None = None, with_camera: bool = True
) -> RenderSnapshot:
    """Read the dataset's settings and the scene camera (call on the main thread).

    with_camera=False: the transfer function and levels only (view and projection None).
    """
    coll = coll or active_dataset(scene)
    if coll is None:
        raise ValueError("No AMR dataset in the scene (File > Import > AMR Hierarchy)")
    s = coll.amr
    data_to_world = s.root.matrix_world.copy() if s.root else None
    view = projection = None
    width = height = 0
    if with_camera:
        view, projection, width, height = camera.camera_matrices(scene, data_to_world)
    # The ramp's alpha times density is extinction per world unit; the renderer wants
    # the opacity of a slab one data unit thick.
    data_unit = float(np.mean(data_to_world.to_scale())) if data_to_world else 1.0
    rgba = transfer.sample_ramp(s.ramp.color_ramp) if s.ramp else transfer_default()
    rgba[:, 3] = slab_opacity(rgba[:, 3], s.density * data_unit)
    if not s.value_min < s.value_max:
        raise ValueError("The value range needs Min below Max")
    if s.value_scale == "LOG" and (s.value_min <= 0.0 or s.value_max <= 0.0):
        raise ValueError("Log scale needs a positive value range")
    return RenderSnapshot(
        name=coll.name,
        path=coll["amr_path"],
        field=s.field or None,
        max_level=None if s.max_level < 0 else s.max_level,
        view=view,
        projection=projection,
        width=width,
        height=height,
        rgba=rgba,
        vmin=s.value_min,
        vmax=s.value_max,
        value_scale=s.value_scale.lower(),
        level_opacity=[lv.opacity for lv in s.levels],
        level_saturation=[lv.saturation for lv in s.levels],
        order=s.order.lower().replace("_", "-"),
        samples_per_cell=s.samples_per_cell,
        mapping=s.mapping.lower(),
        check_watertight=s.check_watertight,
    )


def transfer_default() -> np.ndarray:
    pos = np.linspace(0.0, 1.0, 256, dtype=np.float32)
    return np.stack([pos, pos, pos, pos], axis=1)


def passes(
    snap: RenderSnapshot, control: object, depth: np.ndarray | None = None
) -> Iterator[object]:
    """Load (cached), build the mesh (cached) and yield the renderer's passes.

    depth: (H, W) t where each ray ends (opaque scene geometry), or None.
    """
    import amrstitch

    mesh = dataset.mesh(snap.path, snap.field, snap.max_level)
    cam = amrstitch.Camera.from_matrices(snap.view, snap.projection, snap.width, snap.height)
    tf = amrstitch.TransferFunction(snap.rgba, snap.vmin, snap.vmax, snap.value_scale)
    num_levels = dataset.hierarchy(snap.path, snap.field, snap.max_level).num_levels
    yield from amrstitch.render(
        mesh,
        cam,
        tf,
        level_opacity=snap.level_opacity[:num_levels],
        level_saturation=snap.level_saturation[:num_levels],
        order=snap.order,
        samples_per_cell=snap.samples_per_cell,
        mapping=snap.mapping,
        control=control,
        check_watertight=snap.check_watertight,
        depth=depth,
    )


def watertight_report(unchained: list[int | None]) -> tuple[str, str] | None:
    """(report type, message) for the per-pass chain check, None when it was off."""
    if not unchained or any(n is None for n in unchained):
        return None
    counts = ", ".join(str(n) for n in unchained)
    if any(unchained):
        return "WARNING", f"AMR render: pixels whose ray segments do not chain, per pass: {counts}"
    return "INFO", f"AMR render: watertight, unchained pixels per pass: {counts}"
