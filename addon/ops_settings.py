"""Small operators on a dataset's settings."""

import bpy
from bpy.props import EnumProperty

from . import auto_defaults, dataset, render_job
from .properties import KEY_PATH


class AMR_OT_reset_range(render_job.DatasetOperator, bpy.types.Operator):
    """Set the transfer function's value range from the field's data"""

    bl_idname = "amr.reset_range"
    bl_label = "Range from Data"
    bl_options = {"REGISTER", "UNDO"}

    mode: EnumProperty(
        name="Mode",
        description="Which values of the data the range spans",
        items=(
            (
                "DISTRIBUTION",
                "Distribution",
                "Median to 99.5th percentile of the cells "
                "(volume-weighted); log scale when positive over more than 3 decades",
            ),
            ("MINMAX", "Min to Max", "The smallest and largest value of the field"),
        ),  # fmt: skip
        default="DISTRIBUTION",
    )

    def execute(self, context: bpy.types.Context) -> set[str]:
        coll = render_job.active_dataset(context.scene)
        s = coll.amr
        try:  # the field may have changed since the import: ask the (cached) data
            auto_defaults.apply_value_defaults(coll, force=True)
            if self.mode == "MINMAX":
                max_level = None if s.max_level < 0 else s.max_level
                dtype = s.value_storage.lower()
                h = dataset.hierarchy(coll[KEY_PATH], s.field or None, max_level, dtype)
                vmin, vmax = h.value_range
                if vmin < vmax:
                    s.value_min, s.value_max = vmin, vmax
                    if vmin <= 0:
                        s.value_scale = "LINEAR"
        except Exception as exc:
            self.report({"ERROR"}, f"{exc}")
            return {"CANCELLED"}
        return {"FINISHED"}


def register() -> None:
    bpy.utils.register_class(AMR_OT_reset_range)


def unregister() -> None:
    bpy.utils.unregister_class(AMR_OT_reset_range)
