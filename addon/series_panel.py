"""3D View > Sidebar > AMR > Series: the timeline binding, the step shown, Reload."""

import bpy

from . import render_job, series_steps
from .panels import _AMRPanel

_KEY_NUMBERS = series_steps.KEY_NUMBERS


class VIEW3D_PT_amr_series(_AMRPanel, bpy.types.Panel):
    bl_label = "Series and Files"
    bl_parent_id = "VIEW3D_PT_amr_dataset"

    def draw(self, context: bpy.types.Context) -> None:
        draw_series(self.layout, context, render_job.active_dataset(context.scene))


def draw_series(layout: bpy.types.UILayout, context: bpy.types.Context, coll: object) -> None:
    b = coll.amr_series
    count = len(series_steps.step_paths(coll))
    if b.error:
        box = layout.box()
        for line in _wrap(b.error, 48):
            box.label(text=line)
        box.operator("amr.relocate", icon="FILE_FOLDER")
    if count > 1:
        index = series_steps.step_index(coll, context.scene.frame_current)
        numbers = coll.get(_KEY_NUMBERS, [])
        number = numbers[index] if index < len(numbers) else index
        layout.label(text=f"Step {index + 1} of {count} (number {number})", icon="TIME")
        col = layout.column()
        col.use_property_split = True
        col.prop(b, "mapping")
        col.prop(b, "frame_start")
        if b.mapping == "FRAMES":
            col.prop(b, "frames_per_step")
        else:
            col.prop(b, "time_start")
            col.prop(b, "time_per_frame")
        first, last = series_steps.frame_range(coll)
        layout.operator(
            "amr.series_frame_range", text=f"Frame Range {first}-{last}", icon="PREVIEW_RANGE"
        )
    row = layout.row(align=True)
    row.operator("amr.reload", icon="FILE_REFRESH")
    row.operator("amr.relocate", text="Relocate", icon="FILE_FOLDER")


def _wrap(text: str, width: int) -> list[str]:
    lines, line = [], ""
    for word in text.split():
        if line and len(line) + 1 + len(word) > width:
            lines.append(line)
            line = word
        else:
            line = f"{line} {word}".strip()
    return [*lines, line] if line else lines


def register() -> None:
    bpy.utils.register_class(VIEW3D_PT_amr_series)


def unregister() -> None:
    bpy.utils.unregister_class(VIEW3D_PT_amr_series)
