"""Options for path properties: Blender 4.5+ warns about a '//' path unless the property
says it supports blend-relative paths; older versions do not know the option."""

import bpy


def _supported() -> set[str]:
    # A property's options are checked only when its class registers (Blender 4.2 then
    # rejects the unknown flag and the whole class fails), so ask RNA whether properties
    # carry the flag at all.
    if "is_path_supports_blend_relative" in bpy.types.Property.bl_rna.properties:
        return {"PATH_SUPPORTS_BLEND_RELATIVE"}
    return set()


BLEND_RELATIVE = _supported()
