"""Drag and drop of AMR files onto the 3D View (or the Outliner) imports them.

Blender picks a FileHandler by the dropped file's extension only (the text after the
last dot, exact, case-insensitive; at most 511 characters of them). So .npz files and
AMRClaw frames fort.q0000 to fort.q0071 are covered; a plotfile's Header (and its
folder) has no extension, and no FileHandler can match it: import a plotfile with
File > Import > AMR Hierarchy. A dropped file opens the import options with Time
Series on when it has numbered siblings.
"""

import bpy

try:  # Blender 4.2+ has the default drop test; the same test otherwise
    from bpy_extras.io_utils import poll_file_object_drop
except ImportError:

    def poll_file_object_drop(context: bpy.types.Context) -> bool:
        area = context.area
        return area is not None and area.type in {"VIEW_3D", "OUTLINER"}


_MAX_EXTENSIONS = 511  # Blender's buffer for the extension list, less its terminator


def extensions() -> str:
    """'.npz;.q0000;...' as long as Blender's buffer holds: every .q frame first."""
    parts = [".npz"] + [f".q{n:04d}" for n in range(10_000)]
    text = ""
    for part in parts:
        candidate = f"{text};{part}" if text else part
        if len(candidate) > _MAX_EXTENSIONS:
            break
        text = candidate
    return text


class AMR_FH_hierarchy(bpy.types.FileHandler):
    bl_idname = "AMR_FH_hierarchy"
    bl_label = "AMR Hierarchy"
    bl_import_operator = "import_scene.amr_hierarchy"
    bl_file_extensions = extensions()

    @classmethod
    def poll_drop(cls, context: bpy.types.Context) -> bool:
        return poll_file_object_drop(context)


def register() -> None:
    bpy.utils.register_class(AMR_FH_hierarchy)


def unregister() -> None:
    bpy.utils.unregister_class(AMR_FH_hierarchy)
