"""Send to Volume: the stitched interpolant as an OpenVDB Volume object for Cycles/EEVEE."""

import os

import bpy
import numpy as np
from bpy.props import FloatProperty, IntProperty, StringProperty

from . import dataset, render_job, volume_material


def volume_folder(scene: bpy.types.Scene, folder: str) -> str:
    """`//` folders resolve next to the saved .blend; an unsaved file uses the temp folder."""
    if folder.startswith("//") and not bpy.data.filepath:
        return os.path.join(bpy.app.tempdir or "/tmp", folder[2:])
    return bpy.path.abspath(folder)


def send_to_volume(
    scene: bpy.types.Scene,
    coll: bpy.types.Collection,
    folder: str,
    voxel_size: float | None,
    memory_budget: int,
    emission: float = 1.0,
) -> tuple[bpy.types.Object, object]:
    """Export the dataset's interpolant and make (or update) its Volume object."""
    import amrstitch
    from amrstitch import volume_export

    snap = render_job.snapshot(scene, coll, with_camera=False)
    h = dataset.hierarchy(snap.path, snap.field, snap.max_level)
    mesh = dataset.mesh(snap.path, snap.field, snap.max_level)
    tf = amrstitch.TransferFunction(snap.rgba, snap.vmin, snap.vmax, snap.value_scale)
    path = os.path.join(volume_folder(scene, folder), f"{coll.name}.vdb")
    report = volume_export.export_vdb(
        h,
        tf,
        path,
        mesh=mesh,
        voxel_size=voxel_size,
        memory_budget=memory_budget,
        level_opacity=snap.level_opacity[: h.num_levels],
    )
    name = f"{coll.name} Volume"
    vol = bpy.data.volumes.get(name) or bpy.data.volumes.new(name)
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
    mat = volume_material.build_material(name, coll.amr, data_unit, threshold, emission)
    vol.materials.clear()
    vol.materials.append(mat)
    return obj, report


class AMR_OT_to_volume(bpy.types.Operator):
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
    folder: StringProperty(
        name="Folder",
        description="Where the .vdb is written (// is next to the saved .blend)",
        default="//amr_volumes/",
        subtype="DIR_PATH",
    )

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        if render_job.active_dataset(context.scene) is None:
            cls.poll_message_set("Import an AMR dataset first (File > Import > AMR Hierarchy)")
            return False
        return True

    def execute(self, context: bpy.types.Context) -> set[str]:
        coll = render_job.active_dataset(context.scene)
        try:
            obj, report = send_to_volume(
                context.scene,
                coll,
                self.folder,
                self.voxel_size or None,
                self.memory_budget_mb * 2**20,
                self.emission,
            )
        except (ValueError, OSError, ImportError, RuntimeError) as exc:
            self.report({"ERROR"}, f"Send to Volume: {exc}")
            return {"CANCELLED"}
        plan = report.plan
        self.report(
            {"INFO"},
            f"{obj.name}: {plan.reason}; {report.active_voxels} active voxels in "
            f"{report.leaves_kept}/{report.leaves_total} leaves, {report.seconds:.1f} s, "
            f"{report.path}",
        )
        return {"FINISHED"}


_CLASSES = (AMR_OT_to_volume,)


def register() -> None:
    for cls in _CLASSES:
        bpy.utils.register_class(cls)


def unregister() -> None:
    for cls in reversed(_CLASSES):
        bpy.utils.unregister_class(cls)
