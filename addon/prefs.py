"""Add-on preferences: the memory the step cache may hold."""

import bpy
from bpy.props import IntProperty

from amrstitch.series import default_cache_bytes

from . import dataset

ADDON_ID = __package__.rpartition(".")[0]  # the extension's module (this is its .addon)
_MIB = 1 << 20


def _memory_update(self: "AMRPreferences", _context: bpy.types.Context) -> None:
    dataset.set_memory_limit(self.cache_mib * _MIB)


class AMRPreferences(bpy.types.AddonPreferences):
    bl_idname = ADDON_ID

    cache_mib: IntProperty(
        name="Cache Memory",
        description="Memory for loaded steps and their meshes (least recently used steps "
        "are dropped first; default: a quarter of this machine's memory)",
        subtype="NONE",
        default=max(64, default_cache_bytes() // _MIB),
        min=16,
        update=_memory_update,
    )

    def draw(self, _context: bpy.types.Context) -> None:
        row = self.layout.row()
        row.prop(self, "cache_mib", text="Cache Memory (MiB)")
        used = dataset.cache().used_bytes / _MIB
        row.label(text=f"In use: {used:.0f} MiB")


def preferences() -> AMRPreferences | None:
    addon = bpy.context.preferences.addons.get(ADDON_ID)
    return addon.preferences if addon is not None else None


def register() -> None:
    bpy.utils.register_class(AMRPreferences)
    prefs = preferences()
    if prefs is not None:
        dataset.set_memory_limit(prefs.cache_mib * _MIB)


def unregister() -> None:
    bpy.utils.unregister_class(AMRPreferences)
