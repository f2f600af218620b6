"""Properties > Render with the AMR Stitch engine: what it renders and how."""

import bpy

from . import render_job, series_panel
from .engine import ENGINE_ID


class RENDER_PT_amr_stitch(bpy.types.Panel):
    bl_label = "AMR Stitch"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "render"
    COMPAT_ENGINES = {ENGINE_ID}

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        return context.engine in cls.COMPAT_ENGINES

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        layout.use_property_split = True
        scene = context.scene
        layout.prop(scene.amr, "dataset")
        layout.prop(scene.render, "film_transparent", text="Transparent Background")
        coll = render_job.active_dataset(scene)
        if coll is None:
            layout.operator("import_scene.amr_hierarchy", icon="IMPORT")
            return
        s = coll.amr
        col = layout.column()
        col.prop(s, "samples_per_cell")
        col.prop(s, "mapping")
        col.prop(s, "integration")
        col.prop(s, "order")
        col.prop(s, "min_cell_pixels")
        col.prop(s, "check_watertight")


class RENDER_PT_amr_stitch_series(bpy.types.Panel):
    bl_label = "Series and Files"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "render"
    bl_parent_id = "RENDER_PT_amr_stitch"
    COMPAT_ENGINES = {ENGINE_ID}

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        return (
            context.engine in cls.COMPAT_ENGINES
            and render_job.active_dataset(context.scene) is not None
        )

    def draw(self, context: bpy.types.Context) -> None:
        series_panel.draw_series(self.layout, context, render_job.active_dataset(context.scene))


_CLASSES = (RENDER_PT_amr_stitch, RENDER_PT_amr_stitch_series)


register, unregister = bpy.utils.register_classes_factory(_CLASSES)
