"""Data hygiene and series operators: Reload, Relocate Data, Frame Range from Series."""

import os

import bpy
from bpy.props import StringProperty
from bpy_extras.io_utils import ImportHelper

from amrstitch import series

from . import dataset, render_job, series_boxes, series_steps


class AMR_OT_reload(render_job.DatasetOperator, bpy.types.Operator):
    """Read the active dataset's files again (the next render and the boxes use what is
    on disk now)"""

    bl_idname = "amr.reload"
    bl_label = "Reload"
    bl_options = {"REGISTER"}

    def execute(self, context: bpy.types.Context) -> set[str]:
        coll = render_job.active_dataset(context.scene)
        dropped = sum(dataset.clear_cache(p) for p in series_steps.step_paths(coll))
        report = series_steps.missing_report(coll)
        coll.amr_series.error = report
        if report:
            self.report({"ERROR"}, report)
            return {"CANCELLED"}
        series_boxes.show_frame(coll, context.scene.frame_current, force=True)
        if coll.amr_series.error:
            self.report({"ERROR"}, coll.amr_series.error)
            return {"CANCELLED"}
        self.report({"INFO"}, f"Reloaded {coll.name} ({dropped} cached entries dropped)")
        return {"FINISHED"}


class AMR_OT_relocate(render_job.DatasetOperator, bpy.types.Operator, ImportHelper):
    """Point the active dataset at its data's new place: pick any of its files (or
    plotfile folders) there; the steps are found by name"""

    bl_idname = "amr.relocate"
    bl_label = "Relocate Data"
    bl_options = {"REGISTER", "UNDO"}

    filter_glob: StringProperty(default="*", options={"HIDDEN"})

    def execute(self, context: bpy.types.Context) -> set[str]:
        coll = render_job.active_dataset(context.scene)
        folder = str(series.canonical_path(bpy.path.abspath(self.filepath)).parent)
        old = series_steps.step_paths(coll)
        new = [os.path.join(folder, os.path.basename(dataset.resolve(p))) for p in old]
        missing = [p for p in new if not os.path.exists(p)]
        if missing:
            self.report(
                {"ERROR"},
                f"{len(missing)} of {len(new)} steps are not in {folder} (first: {missing[0]})",
            )
            return {"CANCELLED"}
        coll[series_steps.KEY_STEPS] = new
        if series_steps.KEY_SAVED_ABS in coll:
            del coll[series_steps.KEY_SAVED_ABS]  # the old place is no fallback any more
        coll["amr_path"] = new[min(max(coll.amr_series.shown, 0), len(new) - 1)]
        coll.amr_series.error = ""
        series_boxes.show_frame(coll, context.scene.frame_current, force=True)
        self.report({"INFO"}, f"{coll.name}: data now read from {folder}")
        return {"FINISHED"}


class AMR_OT_series_frame_range(bpy.types.Operator):
    """Set the scene's frame range to the frames the active series' steps span"""

    bl_idname = "amr.series_frame_range"
    bl_label = "Frame Range from Series"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        if not render_job.poll_dataset(cls, context):
            return False
        coll = render_job.active_dataset(context.scene)
        if len(series_steps.step_paths(coll)) < 2:
            cls.poll_message_set("The active dataset is a single step, not a series")
            return False
        return True

    def execute(self, context: bpy.types.Context) -> set[str]:
        coll = render_job.active_dataset(context.scene)
        first, last = series_steps.frame_range(coll)
        context.scene.frame_start, context.scene.frame_end = first, last
        return {"FINISHED"}


_CLASSES = (AMR_OT_reload, AMR_OT_relocate, AMR_OT_series_frame_range)


register, unregister = bpy.utils.register_classes_factory(_CLASSES)
