"""Send to Volume: the stitched interpolant as an OpenVDB Volume object for Cycles/EEVEE."""

import os
import shutil

import bpy
import numpy as np
from bpy.props import BoolProperty, FloatProperty, IntProperty, StringProperty

from . import dataset, render_job, series_steps, volume_material


def volume_folder(scene: bpy.types.Scene, folder: str) -> str:
    """`//` folders resolve next to the saved .blend; an unsaved file uses the temp folder."""
    if folder.startswith("//") and not bpy.data.filepath:
        return os.path.join(bpy.app.tempdir or "/tmp", folder[2:])
    return bpy.path.abspath(folder)


def _link_or_copy(src: str, dst: str) -> None:
    """dst names the same file as src (a hard link where the file system allows)."""
    if os.path.lexists(dst):
        os.remove(dst)
    try:
        os.link(src, dst)
    except OSError:
        shutil.copyfile(src, dst)


def _export_steps(coll, snap, tf, folder, export) -> tuple[str, int, int, list]:  # noqa: ANN001
    """One .vdb per step of a series and one numbered file per frame of its frame range
    (frames of one step share its file), as Blender's VDB sequences want them."""
    first, last = series_steps.frame_range(coll)
    reports = {}
    stem = os.path.join(folder, coll.name)
    for frame in range(first, last + 1):
        step = series_steps.step_index(coll, frame)
        if step not in reports:
            path = series_steps.resolve_step(coll, step)
            h = dataset.hierarchy(path, snap.field, snap.max_level, snap.dtype)
            reports[step] = export(h, tf, f"{stem}_step{step:04d}.vdb", path)
        _link_or_copy(str(reports[step].path), f"{stem}_{frame:04d}.vdb")
    return f"{stem}_{first:04d}.vdb", first, last, list(reports.values())


def send_to_volume(
    scene: bpy.types.Scene,
    coll: bpy.types.Collection,
    folder: str,
    voxel_size: float | None,
    memory_budget: int,
    emission: float = 1.0,
    sequence: bool = True,
) -> tuple[bpy.types.Object, list]:
    """Export the dataset's interpolant and make (or update) its Volume object.

    A series (with `sequence`) becomes a Blender VDB sequence over its frame range; the
    ends hold the first and last step, as the AMR renderer does.
    """
    import amrstitch
    from amrstitch import volume_export

    snap = render_job.snapshot(scene, coll, with_camera=False)
    unit = snap.extra.get("tf_unit", 1.0)
    tf = amrstitch.TransferFunction(snap.rgba, snap.vmin, snap.vmax, snap.value_scale, unit)
    folder = volume_folder(scene, folder)
    weights = snap.level_opacity

    def export(h, tf, path, data_path):  # noqa: ANN001, ANN202
        mesh = dataset.mesh(data_path, snap.field, snap.max_level, snap.dtype)
        return volume_export.export_vdb(
            h, tf, path, mesh=mesh, voxel_size=voxel_size, memory_budget=memory_budget,
            level_opacity=weights[: h.num_levels],
        )  # fmt: skip

    name = f"{coll.name} Volume"
    vol = bpy.data.volumes.get(name) or bpy.data.volumes.new(name)
    h = dataset.hierarchy(snap.path, snap.field, snap.max_level, snap.dtype)
    if sequence and len(series_steps.step_paths(coll)) > 1:
        path, first, last, reports = _export_steps(coll, snap, tf, folder, export)
        vol.is_sequence = True
        vol.frame_start = first
        vol.frame_duration = last - first + 1
        vol.sequence_mode = "EXTEND"
    else:
        path = os.path.join(folder, f"{coll.name}.vdb")
        reports = [export(h, tf, path, snap.path)]
        vol.is_sequence = False
    vol.filepath = bpy.path.relpath(path) if bpy.data.filepath else path
    vol.grids.load()
    obj = bpy.data.objects.get(name)
    if obj is None:
        obj = bpy.data.objects.new(name, vol)
        coll.objects.link(obj)
    root = coll.amr.root
    if root is not None:
        obj.parent = root
    data_unit = float(np.mean(root.matrix_world.to_scale())) if root else 1.0
    threshold = 0.5 * (volume_export.background_value(tf, volume_export.data_min(h)) + snap.vmin)
    mat = volume_material.build_material(name, coll.amr, data_unit, unit, threshold, emission)
    vol.materials.clear()
    vol.materials.append(mat)
    return obj, reports


class AMR_OT_to_volume(render_job.DatasetOperator, bpy.types.Operator):
    """Sample the dataset onto a sparse OpenVDB grid and add it as a Volume object, so
    Cycles and EEVEE light it, shadow it and move it with the scene (an approximation
    of the AMR renderer's image: the voxel size is its knob)"""

    bl_idname = "amr.to_volume"
    bl_label = "Send to Volume (OpenVDB)"
    bl_options = {"REGISTER", "UNDO"}

    voxel_size: FloatProperty(
        name="Voxel Size",
        description="Voxel edge in data units; 0 picks the finest level's cell size when "
        "that fits the memory budget, coarser otherwise (the choice is reported)",
        default=0.0,
        min=0.0,
        precision=6,
    )
    memory_budget_mb: IntProperty(
        name="Memory Budget (MiB)",
        description="Largest dense grid the automatic voxel size may plan for",
        default=1024,
        min=16,
    )
    emission: FloatProperty(
        name="Emission",
        description="Emission strength relative to the AMR renderer's (1: same glow; "
        "0: lit by the scene's lights only)",
        default=1.0,
        min=0.0,
        soft_max=4.0,
    )
    sequence: BoolProperty(
        name="Series as Sequence",
        description="For a time series, one .vdb per step as a Blender VDB sequence over "
        "the series' frame range",
        default=True,
    )
    folder: StringProperty(
        name="Folder",
        description="Where the .vdb is written (// is next to the saved .blend)",
        default="//amr_volumes/",
        subtype="DIR_PATH",
    )

    def execute(self, context: bpy.types.Context) -> set[str]:
        coll = render_job.active_dataset(context.scene)
        try:
            obj, reports = send_to_volume(
                context.scene,
                coll,
                self.folder,
                self.voxel_size or None,
                self.memory_budget_mb * 2**20,
                self.emission,
                self.sequence,
            )
        except (ValueError, OSError, ImportError, RuntimeError) as exc:
            self.report({"ERROR"}, f"Send to Volume: {exc}")
            return {"CANCELLED"}
        first = reports[0]
        steps = f", {len(reports)} steps as a VDB sequence" if len(reports) > 1 else ""
        self.report(
            {"INFO"},
            f"{obj.name}: {first.plan.reason}; {first.active_voxels} active voxels in "
            f"{first.leaves_kept}/{first.leaves_total} leaves, "
            f"{sum(r.seconds for r in reports):.1f} s{steps}, {first.path}",
        )
        if coll.amr.look.style == "CONTOURS":
            self.report({"WARNING"}, "The volume material uses the ramp's own alpha: the "
                        "contours style is drawn by the AMR renderer only")  # fmt: skip
        return {"FINISHED"}


_CLASSES = (AMR_OT_to_volume,)


register, unregister = bpy.utils.register_classes_factory(_CLASSES)
