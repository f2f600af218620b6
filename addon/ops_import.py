"""File > Import > AMR Hierarchy: a collection per dataset, one per level, boxes as wires."""

import math

import bpy
import numpy as np
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty
from bpy_extras.io_utils import ImportHelper

from amrstitch import defaults
from amrstitch.layout import read_layout

from . import boxes, dataset, framing, panels_table, series_steps, transfer
from .properties import KEY_FIELD, KEY_FIELDS, KEY_PATH, KEY_TIME, VALUE_STORAGE_ITEMS


def build_dataset(
    context: bpy.types.Context, layout: object, path: str, field: str, scale: float = 1.0
) -> bpy.types.Collection:
    """Create the dataset's collections, level objects and settings in the scene.

    `layout` is an amrstitch Layout (headers and boxes) or a Hierarchy; no field data
    is read here (the range is taken from the data on the first render).
    """
    name = dataset.dataset_name(path)
    coll = bpy.data.collections.new(name)
    coll[KEY_PATH] = path
    coll[KEY_FIELD] = field
    coll[KEY_FIELDS] = list(layout.fields) or [field]
    coll[KEY_TIME] = float(layout.time)

    root = bpy.data.objects.new(f"{name} Root", None)
    root.empty_display_type = "PLAIN_AXES"
    root.scale = (scale, scale, scale)
    root.hide_render = True
    coll.objects.link(root)

    settings = coll.amr
    settings.is_dataset = True
    settings.field = field
    settings.root = root
    lo, hi = _domain_bounds(layout)
    settings.domain_size = defaults.domain_size(lo, hi)
    root.empty_display_size = 0.25 * settings.domain_size
    ranges = getattr(layout, "field_ranges", None)
    vmin, vmax = ranges.get(field, (0.0, 1.0)) if ranges is not None else layout.value_range
    if defaults.is_degenerate(vmin, vmax):
        vmin, vmax = (vmin, vmin + 1.0) if math.isfinite(vmin) else (0.0, 1.0)
    settings.data_min, settings.data_max = vmin, vmax
    settings.value_min, settings.value_max = vmin, vmax  # placeholders until the render
    settings.range_auto = settings.scale_auto = True
    settings.ramp = transfer.new_ramp_texture(f"{name} Transfer Function")
    settings.density = defaults.DEFAULT_DENSITY

    for level in range(layout.num_levels):
        level_name = f"{name} L{level}"
        level_coll = bpy.data.collections.new(level_name)
        level_coll.hide_render = True
        coll.children.link(level_coll)
        obj = bpy.data.objects.new(level_name, boxes.level_mesh(level_name, layout, level))
        obj.data.materials.append(boxes.level_material(level_name, level))
        obj.color = boxes.level_colour(level)
        obj.parent = root
        obj.hide_render = True
        level_coll.objects.link(obj)
        item = settings.levels.add()
        item.name = level_name
        item.collection = level_coll

    panels_table.store_table(coll, defaults.level_table(layout))
    context.collection.children.link(coll)
    context.scene.amr.dataset = coll
    return coll


def _domain_bounds(layout: object) -> tuple:
    lo, hi = (np.asarray(v, dtype=np.float64) for v in layout.domain(0))
    dx, origin = np.asarray(layout.dx(0)), np.asarray(layout.origin)
    return origin + lo * dx, origin + (hi + 1) * dx


def select_dataset(context: bpy.types.Context, coll: bpy.types.Collection) -> None:
    """Select the dataset's root and level objects, the root active (View Selected
    then frames the data; moving the selection moves the data)."""
    view_layer = context.view_layer
    for obj in view_layer.objects:
        obj.select_set(False)
    objects = [coll.amr.root] + [lv.collection.objects[0] for lv in coll.amr.levels]
    for obj in objects:
        if obj is not None and obj.name in view_layer.objects:
            obj.select_set(True)
    if coll.amr.root is not None and coll.amr.root.name in view_layer.objects:
        view_layer.objects.active = coll.amr.root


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
    field: StringProperty(
        name="Field",
        description="Field to render (empty: chosen from the data, density-like names first)",
    )
    frame_camera: BoolProperty(
        name="Frame Camera",
        description="Aim the scene camera at the data (a new one if there is none) when "
        "it does not already show the whole domain",
        default=True,
    )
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
    value_storage: EnumProperty(
        name="Value Storage",
        description="How the values are kept in memory once loaded",
        items=VALUE_STORAGE_ITEMS,
        default="FLOAT64",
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
        try:  # headers and boxes only: field data is read on the first render
            steps, times, index = series_steps.plan_import(path, self.sequence, context.scene)
            path = steps[index].path
            layout = read_layout(path, max_level)
            field = self.field or defaults.choose_field(layout.fields, layout.field_ranges)
            if field not in layout.fields:
                raise ValueError(
                    f"{path}: no field {field!r}; the file holds {', '.join(layout.fields)}"
                )
        except Exception as exc:  # the core's message is what the user needs to see
            self.report({"ERROR"}, f"{exc}")
            return {"CANCELLED"}
        coll = build_dataset(context, layout, path, field, self.scale)
        coll.amr.max_level = self.max_level
        coll.amr.value_storage = self.value_storage
        coll.amr.field_auto = not self.field and not layout.field_ranges
        series_steps.bind(coll, steps, times, context.scene.frame_start)
        coll.amr_series.shown = index
        select_dataset(context, coll)
        if self.frame_camera and not framing.camera_frames(context.scene, coll):
            framing.aim_camera(context.scene, coll)
        if not bpy.app.background:
            use_object_colour_for_wires(context)
        self.report({"INFO"}, f"Imported {coll.name}: {layout.num_levels} levels, field {field}")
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
