"""Sidebar panels (3D View > Sidebar > AMR) for the active dataset's settings."""

import bpy
from bpy.app.translations import pgettext_iface as iface_

from . import render_job
from .properties import KEY_PATH, KEY_TIME


class _AMRPanel:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "AMR"

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        return render_job.active_dataset(context.scene) is not None

    @staticmethod
    def settings(context: bpy.types.Context) -> bpy.types.PropertyGroup:
        return render_job.active_dataset(context.scene).amr


class VIEW3D_PT_amr_dataset(_AMRPanel, bpy.types.Panel):
    bl_label = "AMR Dataset"

    @classmethod
    def poll(cls, _context: bpy.types.Context) -> bool:
        return True

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        layout.use_property_split = True
        layout.prop(context.scene.amr, "dataset")
        coll = render_job.active_dataset(context.scene)
        if coll is None:
            layout.operator("import_scene.amr_hierarchy", icon="IMPORT")
            return
        col = layout.column(align=True)
        col.label(text=bpy.path.basename(coll.get(KEY_PATH, "")), icon="FILE_VOLUME")
        time, levels = coll.get(KEY_TIME, 0.0), len(coll.amr.levels)
        col.label(text=iface_("Time {:g}, {} levels").format(time, levels), translate=False)
        layout.prop(coll.amr, "root")
        layout.operator("amr.frame_camera", icon="CAMERA_DATA")


class VIEW3D_PT_amr_transfer(_AMRPanel, bpy.types.Panel):
    bl_label = "Transfer Function"
    bl_parent_id = "VIEW3D_PT_amr_dataset"

    def draw(self, context: bpy.types.Context) -> None:
        s = self.settings(context)
        layout = self.layout
        layout.use_property_split = True
        layout.prop(s, "field")
        col = layout.column(align=True)
        col.prop(s, "value_min_text")
        col.prop(s, "value_max_text")
        row = layout.row(align=True)
        if s.range_auto:  # shown until the first render reads the field
            row.label(text="Range from the data on render", icon="INFO")
        text = iface_("Now") if s.range_auto else ""
        row.operator("amr.reset_range", text=text, translate=False, icon="FILE_REFRESH")
        layout.prop(s, "value_scale", expand=True)
        layout.prop(s, "density")
        layout.prop(s.look, "colormap")
        layout.prop(s.look, "style", expand=True)
        if s.look.style == "CONTOURS":
            row = layout.row(align=True)
            row.prop(s.look, "contour_count")
            row.prop(s.look, "contour_width")
        if s.ramp is not None:
            layout.template_color_ramp(s.ramp, "color_ramp", expand=True)


class VIEW3D_PT_amr_levels(_AMRPanel, bpy.types.Panel):
    bl_label = "Levels"
    bl_parent_id = "VIEW3D_PT_amr_dataset"

    def draw(self, context: bpy.types.Context) -> None:
        col = self.layout.column(align=True)
        for index, level in enumerate(self.settings(context).levels):
            row = col.row(align=True)
            icon = "HIDE_OFF" if level.show_boxes else "HIDE_ON"
            row.prop(level, "show_boxes", text="", icon=icon, emboss=False)
            row.label(text=f"L{index}", translate=False)
            row.prop(level, "opacity", text="Opacity", slider=True)
            row.prop(level, "saturation", text="Sat.", slider=True)


class VIEW3D_PT_amr_quality(_AMRPanel, bpy.types.Panel):
    bl_label = "Quality"
    bl_parent_id = "VIEW3D_PT_amr_dataset"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context: bpy.types.Context) -> None:
        s = self.settings(context)
        layout = self.layout
        layout.use_property_split = True
        layout.prop(s, "samples_per_cell")
        layout.prop(s, "mapping")
        layout.prop(s, "integration")
        layout.prop(s, "order")
        layout.prop(s, "min_cell_pixels")
        layout.prop(s, "check_watertight")
        layout.prop(s, "max_level")
        layout.prop(s, "value_storage")


class VIEW3D_PT_amr_render(_AMRPanel, bpy.types.Panel):
    bl_label = "Render"
    bl_parent_id = "VIEW3D_PT_amr_dataset"

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        layout.use_property_split = True
        layout.prop(context.scene.amr, "output_dir")
        look = self.settings(context).look
        row = layout.row()
        row.active = not look.transparent
        row.prop(look, "background")
        layout.prop(look, "transparent")
        layout.prop(look, "legend")
        layout.prop(look, "legend_in_image")
        layout.prop(look, "boxes_in_render")
        if look.boxes_in_render:
            row = layout.row(align=True)
            row.prop(look, "box_line_width")
            row.prop(look, "box_opacity")
        layout.operator("amr.render", icon="RENDER_STILL")
        layout.operator("amr.render_over_scene", icon="SCENE")
        layout.operator("amr.to_volume", icon="VOLUME_DATA")


_CLASSES = (
    VIEW3D_PT_amr_dataset,
    VIEW3D_PT_amr_transfer,
    VIEW3D_PT_amr_levels,
    VIEW3D_PT_amr_quality,
    VIEW3D_PT_amr_render,
)


register, unregister = bpy.utils.register_classes_factory(_CLASSES)
