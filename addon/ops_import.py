"""File > Import > AMR Hierarchy: a collection per dataset, one per level, boxes as wires."""

import math

import bpy
from bpy.props import BoolProperty, FloatProperty, IntProperty, StringProperty
from bpy_extras.io_utils import ImportHelper

from . import boxes, dataset, series_steps, transfer
from .properties import KEY_FIELD, KEY_FIELDS, KEY_PATH, KEY_TIME


def build_dataset(
    context: bpy.types.Context, hierarchy: object, path: str, scale: float = 1.0
) -> bpy.types.Collection:
    """Create the dataset's collections, level objects and settings in the scene."""
    name = dataset.dataset_name(path)
    coll = bpy.data.collections.new(name)
    coll[KEY_PATH] = path
    coll[KEY_FIELD] = hierarchy.field
    coll[KEY_FIELDS] = list(hierarchy.fields) or [hierarchy.field]
    coll[KEY_TIME] = float(hierarchy.time)

    root = bpy.data.objects.new(f"{name} Root", None)
    root.empty_display_type = "PLAIN_AXES"
    root.scale = (scale, scale, scale)
    root.hide_render = True
    coll.objects.link(root)

    settings = coll.amr
    settings.is_dataset = True
    settings.field = hierarchy.field
    settings.root = root
    vmin, vmax = (float(v) for v in hierarchy.value_range)
    if not (math.isfinite(vmin) and math.isfinite(vmax)):
        vmin, vmax = 0.0, 1.0
    if vmax <= vmin:  # a constant field: centre it on the ramp
        pad = 0.5 * abs(vmin) or 0.5
        vmin, vmax = vmin - pad, vmax + pad
    settings.data_min, settings.data_max = vmin, vmax
    settings.value_min, settings.value_max = vmin, vmax
    settings.ramp = transfer.new_ramp_texture(f"{name} Transfer Function")
    extent = max(
        (hi - lo + 1) * d for lo, hi, d in zip(*hierarchy.domain(0), hierarchy.dx(0), strict=True)
    )
    settings.density = 4.0 / (extent * scale)  # about e^-4 through the whole domain

    for level in range(hierarchy.num_levels):
        level_name = f"{name} L{level}"
        level_coll = bpy.data.collections.new(level_name)
        level_coll.hide_render = True
        coll.children.link(level_coll)
        obj = bpy.data.objects.new(level_name, boxes.level_mesh(level_name, hierarchy, level))
        obj.data.materials.append(boxes.level_material(level_name, level))
        obj.color = boxes.level_colour(level)
        obj.parent = root
        obj.hide_render = True
        level_coll.objects.link(obj)
        item = settings.levels.add()
        item.name = level_name
        item.collection = level_coll

    context.collection.children.link(coll)
    context.scene.amr.dataset = coll
    return coll


def use_object_colour_for_wires(context: bpy.types.Context) -> None:
    """Show the boxes in their level colours in the open 3D views (solid shading)."""
    screen = context.screen
    for area in screen.areas if screen else ():
        if area.type == "VIEW_3D":
            for space in area.spaces:
                if space.type == "VIEW_3D":
                    space.shading.wireframe_color_type = "OBJECT"


class IMPORT_SCENE_OT_amr_hierarchy(bpy.types.Operator, ImportHelper):
    """Import an AMR hierarchy (AMReX plotfile folder or its Header, AMRClaw fort.q file)"""

    bl_idname = "import_scene.amr_hierarchy"
    bl_label = "Import AMR Hierarchy"
    bl_options = {"REGISTER", "UNDO", "PRESET"}

    filter_glob: StringProperty(default="*", options={"HIDDEN"})
    field: StringProperty(name="Field", description="Field to load (empty: the file's first field)")
    scale: FloatProperty(
        name="Scale",
        description="World units per file unit",
        default=1.0,
        min=1e-12,
        soft_min=1e-6,
        soft_max=1e6,
    )
    max_level: IntProperty(
        name="Max Level", description="Finest level to load (-1: all)", default=-1, min=-1
    )
    sequence: BoolProperty(
        name="Time Series",
        description="Import the numbered siblings too (plotfile folders, fort.qNNNN, .npz) "
        "as a series bound to the timeline, one step per frame from the start frame",
        default=False,
    )

    def invoke(self, context: bpy.types.Context, event: bpy.types.Event) -> set[str]:
        # The dialog offers the series by default; a dropped file only if it has siblings.
        if self.properties.is_property_set("filepath"):  # drag and drop onto the 3D View
            path = dataset.normalise_path(self.filepath)
            if not self.properties.is_property_set("sequence"):
                self.sequence = series_steps.has_siblings(path)
            return context.window_manager.invoke_props_dialog(self, title=path)
        if not self.properties.is_property_set("sequence"):
            self.sequence = True
        return super().invoke(context, event)

    def execute(self, context: bpy.types.Context) -> set[str]:
        path = dataset.normalise_path(bpy.path.abspath(self.filepath))  # "//" = .blend dir
        max_level = None if self.max_level < 0 else self.max_level
        try:
            steps, times, index = series_steps.plan_import(path, self.sequence, context.scene)
            path = steps[index].path
            hierarchy = dataset.hierarchy(path, self.field or None, max_level)
        except Exception as exc:  # the core's message is what the user needs to see
            self.report({"ERROR"}, f"{exc}")
            return {"CANCELLED"}
        coll = build_dataset(context, hierarchy, path, self.scale)
        coll.amr.max_level = self.max_level
        series_steps.bind(coll, steps, times, context.scene.frame_start)
        coll.amr_series.shown = index
        if not bpy.app.background:
            use_object_colour_for_wires(context)
        self.report({"INFO"}, f"Imported {coll.name}: {hierarchy.num_levels} levels")
        if len(steps) > 1:
            first, last = series_steps.frame_range(coll)
            self.report({"INFO"}, f"{coll.name}: a series of {len(steps)} steps, frames "
                        f"{first}-{last} (AMR > Series and Files)")  # fmt: skip
        return {"FINISHED"}


def menu_import(self: bpy.types.Menu, _context: bpy.types.Context) -> None:
    self.layout.operator(IMPORT_SCENE_OT_amr_hierarchy.bl_idname, text="AMR Hierarchy")


def register() -> None:
    bpy.utils.register_class(IMPORT_SCENE_OT_amr_hierarchy)
    bpy.types.TOPBAR_MT_file_import.append(menu_import)


def unregister() -> None:
    bpy.types.TOPBAR_MT_file_import.remove(menu_import)
    bpy.utils.unregister_class(IMPORT_SCENE_OT_amr_hierarchy)
