"""A render split in two: a snapshot of the scene (main thread, bpy) and the passes
(any thread, amrstitch only; the core releases the GIL while it works)."""

from collections.abc import Iterator
from dataclasses import dataclass, field

import bpy
import numpy as np

from . import auto_defaults, camera, dataset, look, series_steps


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
    integration: str = "samples"
    dtype: str = "float64"  # the value storage (amrstitch.load's dtype)
    min_cell_pixels: float = 0.0
    check_watertight: bool = False
    background: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)  # premultiplied
    frame: float = 0.0
    step: int = 0
    num_steps: int = 1
    extra: dict = field(default_factory=dict)


NO_DATASET = "No AMR dataset in the scene (File > Import > AMR Hierarchy)"


def active_dataset(scene: bpy.types.Scene) -> bpy.types.Collection | None:
    coll = scene.amr.dataset
    return coll if coll is not None and coll.amr.is_dataset else None


def poll_dataset(cls: type, context: bpy.types.Context) -> bool:
    """An operator's poll: True with an active dataset; otherwise tell the user why not."""
    if context.scene is not None and active_dataset(context.scene) is not None:
        return True
    cls.poll_message_set(NO_DATASET)
    return False


class DatasetOperator:
    """Mixin of operators on the active dataset: greyed out, with the reason, without one."""

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        return poll_dataset(cls, context)


def snapshot(
    scene: bpy.types.Scene,
    coll: bpy.types.Collection | None = None,
    depsgraph: bpy.types.Depsgraph | None = None,
    camera_object: bpy.types.Object | None = None,
    frame: float | None = None,
    view_override: tuple | None = None,
    with_camera: bool = True,
) -> RenderSnapshot:
    """Read the dataset's settings and the scene camera (call on the main thread, or on
    a render engine's thread with its depsgraph). The step is the one of `frame`
    (default: the scene's current frame). view_override: (world_to_view, projection,
    width, height) instead of the scene camera (a 3D View's own view). with_camera=False:
    the transfer function and levels only (view and projection None)."""
    coll = coll or active_dataset(scene)
    if coll is None:
        raise ValueError(NO_DATASET)
    # Range and scale from the data, once (stored when the context allows writing).
    vmin, vmax, value_scale = auto_defaults.ensure_defaults(scene, coll)
    s = coll.amr
    frame = float(scene.frame_current if frame is None else frame)
    step = series_steps.step_index(coll, frame)
    path = series_steps.resolve_step(coll, step)
    depsgraph = depsgraph or bpy.context.evaluated_depsgraph_get()
    root = s.root.evaluated_get(depsgraph) if s.root else None
    data_to_world = root.matrix_world.copy() if root else None
    view = projection = None
    width = height = 0
    if not with_camera:
        pass
    elif view_override is not None:
        world_to_view, proj, width, height = view_override
        view = world_to_view @ data_to_world if data_to_world else world_to_view
        view, projection = np.array(view, dtype=np.float64), np.array(proj, dtype=np.float64)
    else:
        view, projection, width, height = camera.camera_matrices(
            scene, data_to_world, depsgraph, camera_object
        )
    rgba = look.transfer_rgba(coll)  # density is relative to the domain: no world scale
    if not vmin < vmax:
        raise ValueError("The value range needs Min below Max")
    if value_scale == "LOG" and (vmin <= 0.0 or vmax <= 0.0):
        raise ValueError("Log scale needs a positive value range")
    return RenderSnapshot(
        name=coll.name,
        path=path,
        field=s.field or None,
        max_level=None if s.max_level < 0 else s.max_level,
        view=view,
        projection=projection,
        width=width,
        height=height,
        rgba=rgba,
        vmin=vmin,
        vmax=vmax,
        value_scale=value_scale.lower(),
        level_opacity=[lv.opacity for lv in s.levels],
        level_saturation=[lv.saturation for lv in s.levels],
        order=s.order.lower().replace("_", "-"),
        samples_per_cell=s.samples_per_cell,
        mapping=s.mapping.lower(),
        integration=s.integration.lower(),
        dtype=s.value_storage.lower(),
        min_cell_pixels=s.min_cell_pixels,
        check_watertight=s.check_watertight,
        frame=frame,
        step=step,
        num_steps=len(series_steps.step_paths(coll)),
        extra={
            "png_background": look.png_background(coll),
            "tf_unit": look.transfer_unit(coll),
            "legend": look.legend_request(coll),
            "boxes": look.boxes_request(coll),
        },
    )


def transfer_default() -> np.ndarray:
    pos = np.linspace(0.0, 1.0, 256, dtype=np.float32)
    return np.stack([pos, pos, pos, pos], axis=1)


def passes(snap: RenderSnapshot, control: object, **limits: object) -> Iterator[object]:
    """Load (cached), build the mesh (cached) and yield the renderer's passes.

    limits: more amrstitch.render arguments (depth=..., progressive=False), e.g. for
    the depth-correct box overlay."""
    import amrstitch

    mesh = dataset.mesh(snap.path, snap.field, snap.max_level, snap.dtype)
    cam = amrstitch.Camera.from_matrices(snap.view, snap.projection, snap.width, snap.height)
    unit = snap.extra.get("tf_unit", 1.0)  # the slab thickness the table's alpha is for
    tf = amrstitch.TransferFunction(snap.rgba, snap.vmin, snap.vmax, snap.value_scale, unit)
    num_levels = dataset.hierarchy(snap.path, snap.field, snap.max_level, snap.dtype).num_levels
    yield from amrstitch.render(
        mesh,
        cam,
        tf,
        level_opacity=snap.level_opacity[:num_levels],
        level_saturation=snap.level_saturation[:num_levels],
        order=snap.order,
        samples_per_cell=snap.samples_per_cell,
        mapping=snap.mapping,
        integration=snap.integration,
        min_cell_pixels=snap.min_cell_pixels,
        control=control,
        check_watertight=snap.check_watertight,
        background=snap.background,
        **limits,
    )


def watertight_report(unchained: list[int | None]) -> tuple[str, str] | None:
    """(report type, message) for the per-pass chain check, None when it was off."""
    if not unchained or any(n is None for n in unchained):
        return None
    counts = ", ".join(str(n) for n in unchained)
    if any(unchained):
        return "WARNING", f"AMR render: pixels whose ray segments do not chain, per pass: {counts}"
    return "INFO", f"AMR render: watertight, unchained pixels per pass: {counts}"
