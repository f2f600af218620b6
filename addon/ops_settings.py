"""Small operators on a dataset's settings."""

import math

import bpy

from . import dataset, render_job
from .properties import KEY_PATH


class AMR_OT_reset_range(bpy.types.Operator):
    """Set the transfer function's value range to the minimum and maximum of the field"""

    bl_idname = "amr.reset_range"
    bl_label = "Range from Data"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        return render_job.active_dataset(context.scene) is not None

    def execute(self, context: bpy.types.Context) -> set[str]:
        coll = render_job.active_dataset(context.scene)
        s = coll.amr
        max_level = None if s.max_level < 0 else s.max_level
        try:  # the field may have changed since the import: ask the (cached) data
            vmin, vmax = dataset.hierarchy(coll[KEY_PATH], s.field or None, max_level).value_range
        except Exception as exc:
            self.report({"ERROR"}, f"{exc}")
            return {"CANCELLED"}
        if math.isfinite(vmin) and math.isfinite(vmax) and vmin < vmax:
            s.data_min, s.data_max = vmin, vmax
        s.value_min, s.value_max = s.data_min, s.data_max
        return {"FINISHED"}


def register() -> None:
    bpy.utils.register_class(AMR_OT_reset_range)


def unregister() -> None:
    bpy.utils.unregister_class(AMR_OT_reset_range)
