"""Small operators on a dataset's settings."""

import bpy

from . import render_job


class AMR_OT_reset_range(bpy.types.Operator):
    """Set the transfer function's value range to the data's minimum and maximum"""

    bl_idname = "amr.reset_range"
    bl_label = "Range from Data"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        return render_job.active_dataset(context.scene) is not None

    def execute(self, context: bpy.types.Context) -> set[str]:
        s = render_job.active_dataset(context.scene).amr
        s.value_min, s.value_max = s.data_min, s.data_max
        return {"FINISHED"}


def register() -> None:
    bpy.utils.register_class(AMR_OT_reset_range)


def unregister() -> None:
    bpy.utils.unregister_class(AMR_OT_reset_range)
