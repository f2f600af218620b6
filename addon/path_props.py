"""Options for path properties: Blender 4.5+ warns about a '//' path unless the property
says it supports blend-relative paths; older versions do not know the option."""

import bpy


def _supported() -> set[str]:
    try:
        bpy.props.StringProperty(options={"PATH_SUPPORTS_BLEND_RELATIVE"})
    except TypeError:
        return set()
    return {"PATH_SUPPORTS_BLEND_RELATIVE"}


BLEND_RELATIVE = _supported()
