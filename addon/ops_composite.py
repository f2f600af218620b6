"""Render AMR over Scene: the volume depth-composited with the scene's other objects."""

import os

import bpy
from bpy.props import EnumProperty

from amrstitch.cli import file_stem, write_pass

from . import render_job, scene_composite
from .ops_render import show_pass


def output_folder(scene: bpy.types.Scene) -> str:
    return bpy.path.abspath(scene.amr.output_dir or "//amr_render/")


class AMR_OT_render_over_scene(bpy.types.Operator):
    """Render the scene's other objects (Cycles or EEVEE), then the AMR volume ended at
    their surfaces, and composite the volume over them (exact depth, premultiplied
    over); writes <dataset>_over_scene.exr/.png into the output folder"""

    bl_idname = "amr.render_over_scene"
    bl_label = "Render AMR over Scene"

    engine: EnumProperty(
        name="Scene Engine",
        description="Engine that renders the scene's other objects",
        items=scene_composite.COMPOSITE_ENGINES,
        default="CYCLES",
    )

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        if not render_job.poll_dataset(cls, context):
            return False
        if context.scene.camera is None:
            cls.poll_message_set("The scene needs a camera")
            return False
        return True

    def execute(self, context: bpy.types.Context) -> set[str]:
        scene = context.scene
        try:
            image, _volume, _colour = scene_composite.render_over_scene(scene, self.engine)
        except (ValueError, OSError, RuntimeError) as exc:
            self.report({"ERROR"}, f"Render AMR over Scene: {exc}")
            return {"CANCELLED"}
        name = render_job.active_dataset(scene).name
        folder = output_folder(scene)
        os.makedirs(folder, exist_ok=True)
        written = write_pass(image, os.path.join(folder, f"{file_stem(name)}_over_scene"))
        show_pass(f"{name} over scene", image)
        self.report({"INFO"}, "Wrote " + ", ".join(written))
        return {"FINISHED"}


_CLASSES = (AMR_OT_render_over_scene,)


register, unregister = bpy.utils.register_classes_factory(_CLASSES)
