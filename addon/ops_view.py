"""AMR > Frame Camera, and the AMR menu in the 3D View header."""

import bpy

from . import framing, render_job


class AMR_OT_frame_camera(render_job.DatasetOperator, bpy.types.Operator):
    """Move the scene camera (a new one if there is none) so that it sees the whole
    domain of the active dataset with a margin; its orientation and lens are kept"""

    bl_idname = "amr.frame_camera"
    bl_label = "Frame Camera"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context: bpy.types.Context) -> set[str]:
        coll = render_job.active_dataset(context.scene)
        try:
            cam = framing.aim_camera(context.scene, coll)
        except Exception as exc:
            self.report({"ERROR"}, f"{exc}")
            return {"CANCELLED"}
        self.report({"INFO"}, f"{cam.name} frames {coll.name}")
        return {"FINISHED"}


class VIEW3D_MT_amr(bpy.types.Menu):
    bl_label = "AMR"
    bl_idname = "VIEW3D_MT_amr"

    def draw(self, _context: bpy.types.Context) -> None:
        layout = self.layout
        layout.operator("import_scene.amr_hierarchy", text="Import AMR Hierarchy", icon="IMPORT")
        layout.operator(AMR_OT_frame_camera.bl_idname, icon="CAMERA_DATA")
        layout.operator("amr.reset_range", icon="FILE_REFRESH")
        layout.separator()
        layout.operator("amr.render", icon="RENDER_STILL")


def menu_header(self: bpy.types.Menu, _context: bpy.types.Context) -> None:
    self.layout.menu(VIEW3D_MT_amr.bl_idname)


def register() -> None:
    bpy.utils.register_class(AMR_OT_frame_camera)
    bpy.utils.register_class(VIEW3D_MT_amr)
    bpy.types.VIEW3D_MT_editor_menus.append(menu_header)


def unregister() -> None:
    bpy.types.VIEW3D_MT_editor_menus.remove(menu_header)
    bpy.utils.unregister_class(VIEW3D_MT_amr)
    bpy.utils.unregister_class(AMR_OT_frame_camera)
