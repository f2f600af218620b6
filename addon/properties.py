"""Settings saved in the .blend: per dataset (on its collection) and per level."""

import bpy
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    FloatProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)

from . import dataset, look
from .path_props import BLEND_RELATIVE

# No `from __future__ import annotations` here: bpy reads property annotations live.

# Facts about the imported file live as plain custom properties on the collection, so
# they show in Collection Properties > Custom Properties and survive without the add-on.
KEY_PATH = "amr_path"
KEY_FIELD = "amr_field"
KEY_FIELDS = "amr_fields"
KEY_TIME = "amr_time"

# amrstitch.load's dtype, as the dataset's and the import dialog's enum.
VALUE_STORAGE_ITEMS = (
    ("FLOAT64", "Float64", "Double precision, as most files hold them"),
    (
        "FLOAT32",
        "Float32",
        "Half the values' memory: renders the values rounded to float32 (a float32 "
        "file's values exactly)",
    ),
)


def _show_boxes_update(self: "AMRLevelSettings", _context: bpy.types.Context) -> None:
    if self.collection is not None:
        self.collection.hide_viewport = not self.show_boxes
        self.collection.hide_render = True  # boxes are a guide, never rendered by Cycles


class AMRLevelSettings(bpy.types.PropertyGroup):
    """Level transfer function weights (paper section 7) and box visibility."""

    opacity: FloatProperty(
        name="Opacity",
        description="Weight of this level's opacity in the level transfer function",
        default=1.0,
        min=0.0,
        soft_max=1.0,
        max=10.0,
        subtype="FACTOR",
    )
    saturation: FloatProperty(
        name="Saturation",
        description="Scale of the colour saturation of this level",
        default=1.0,
        min=0.0,
        max=1.0,
        subtype="FACTOR",
    )
    show_boxes: BoolProperty(
        name="Show Boxes",
        description="Show this level's grid boxes in the viewport",
        default=True,
        update=_show_boxes_update,
    )
    collection: PointerProperty(
        type=bpy.types.Collection,
        name="Collection",
        description="The collection holding this level's grid boxes",
    )


def _field_update(self: "AMRDatasetSettings", _context: bpy.types.Context) -> None:
    # A new field gets the range and scale of its own data (on the next render).
    self.range_auto = self.scale_auto = True
    self.field_auto = False


def _range_update(self: "AMRDatasetSettings", _context: bpy.types.Context) -> None:
    self.range_auto = False  # an explicit range is kept until the field changes


def _scale_update(self: "AMRDatasetSettings", _context: bpy.types.Context) -> None:
    self.scale_auto = False


def _storage_update(self: "AMRDatasetSettings", _context: bpy.types.Context) -> None:
    # The other storage is loaded on the next render: drop this dataset's cached steps
    # now, so choosing float32 to save memory does not keep the float64 ones beside it.
    from . import series_steps  # it imports this module

    coll = self.id_data
    if KEY_PATH in coll:
        for path in series_steps.step_paths(coll):
            dataset.clear_cache(path)


def _number_text(name: str) -> tuple:
    """get/set of a text view of a float property: 7 significant digits, any exponent
    (Blender's float fields show at most 6 decimals, which turns 1e-24 into 0)."""

    def get(self: bpy.types.PropertyGroup) -> str:
        return f"{getattr(self, name):.7g}"

    def set_(self: bpy.types.PropertyGroup, text: str) -> None:
        try:
            value = float(text.replace(",", "."))
        except ValueError:
            return  # not a number: keep the value
        if value == value and abs(value) != float("inf"):
            setattr(self, name, value)

    return get, set_


def _field_search(
    self: "AMRDatasetSettings", _context: bpy.types.Context, _edit_text: str
) -> list[str]:
    coll = self.id_data
    return [str(f) for f in coll.get(KEY_FIELDS, [])]


class AMRDatasetSettings(bpy.types.PropertyGroup):
    """Render settings of one imported dataset, stored on its collection."""

    is_dataset: BoolProperty(
        name="Is Dataset",
        description="This collection is an imported AMR dataset",
        default=False,
        options={"HIDDEN"},
    )
    field: StringProperty(
        name="Field",
        description="Field to render (the file's fields; another one reloads the data "
        "and resets the value range and scale to the new field's defaults)",
        search=_field_search,
        update=_field_update,
    )
    # Defaults still to be taken from the data (amrstitch.defaults) on the next render.
    field_auto: BoolProperty(
        name="Automatic Field",
        description="The field was chosen from the data and is checked on the first render",
        default=False,
        options={"HIDDEN"},
    )
    range_auto: BoolProperty(
        name="Automatic Range",
        description="The value range is taken from the data on the next render",
        default=False,
        options={"HIDDEN"},
    )
    scale_auto: BoolProperty(
        name="Automatic Scale",
        description="Linear or log scale is chosen from the data on the next render",
        default=False,
        options={"HIDDEN"},
    )
    domain_size: FloatProperty(
        name="Domain Size",
        description="Mean chord of the domain (4 V / S) in data units: the length density "
        "refers to",
        default=0.0,
        options={"HIDDEN"},
    )
    max_level: IntProperty(
        name="Max Level",
        description="Finest level to load and render (-1: all)",
        default=-1,
        min=-1,
    )
    value_storage: EnumProperty(
        name="Value Storage",
        description="How the loaded values are kept in memory",
        items=VALUE_STORAGE_ITEMS,
        default="FLOAT64",
        update=_storage_update,
    )
    value_min: FloatProperty(
        name="Min", description="Value mapped to the ramp's left end", update=_range_update
    )
    value_max: FloatProperty(
        name="Max",
        description="Value mapped to the ramp's right end",
        default=1.0,
        update=_range_update,
    )
    value_min_text: StringProperty(
        name="Min",
        description="Value mapped to the ramp's left end (any exponent, e.g. 1.5e-24)",
        get=_number_text("value_min")[0],
        set=_number_text("value_min")[1],
        options={"SKIP_SAVE"},
    )
    value_max_text: StringProperty(
        name="Max",
        description="Value mapped to the ramp's right end (any exponent, e.g. 3e+24)",
        get=_number_text("value_max")[0],
        set=_number_text("value_max")[1],
        options={"SKIP_SAVE"},
    )
    data_min: FloatProperty(
        name="Data Min", description="Smallest value of the field", options={"HIDDEN"}
    )
    data_max: FloatProperty(
        name="Data Max", description="Largest value of the field", options={"HIDDEN"}, default=1.0
    )
    value_scale: EnumProperty(
        name="Scale",
        description="How values map onto the ramp (default: log when the field is positive "
        "over more than three decades)",
        items=(
            ("LINEAR", "Linear", "Map values linearly onto the ramp"),
            ("LOG", "Log", "Map log10 of values onto the ramp (values must be positive)"),
        ),
        default="LINEAR",
        update=_scale_update,
    )
    ramp: PointerProperty(
        type=bpy.types.Texture,
        name="Transfer Function",
        description="Texture holding the base transfer function's colour ramp",
    )
    density: FloatProperty(
        name="Density",
        description="Optical depth across the domain's longest side where the ramp's alpha "
        "is 1 (relative to the domain, so any data size looks alike)",
        default=1.0,
        min=0.0,
        soft_max=100.0,
    )
    levels: CollectionProperty(
        type=AMRLevelSettings, name="Levels", description="Per-level settings, coarsest first"
    )
    look: PointerProperty(
        type=look.AMRLookSettings,
        name="Look",
        description="Colour map, style, background, legend and box overlay",
    )
    samples_per_cell: IntProperty(
        name="Samples per Cell",
        # 4 with the exact mapping: the knee of the measured trade (bench/TRADEOFF.md).
        description="Riemann sum samples per cell along a ray (paper: 2)",
        default=4,
        min=1,
        max=256,
        soft_max=32,
    )
    min_cell_pixels: FloatProperty(
        name="Level of Detail",
        description="Leave out the levels whose cells all appear smaller than this many "
        "pixels in the view, with every finer level (0: render every level). Faster "
        "previews of deep hierarchies at an error bench/LEVELS.md measures",
        default=0.0,
        min=0.0,
        soft_max=4.0,
        precision=2,
        subtype="PIXEL",
    )
    check_watertight: BoolProperty(
        name="Check Watertight",
        description="Also project transparent cells and count the pixels whose ray "
        "segments do not chain into one (same image, about 1.1-1.4x slower)",
        default=False,
    )
    mapping: EnumProperty(
        name="Mapping",
        description="How a ray's cell parameters are found between entry and exit",
        items=(
            ("LINEAR", "Linear", "Interpolate cell parameters linearly (paper, fast)"),
            ("EXACT", "Exact", "Invert the trilinear map at every sample (accurate)"),
        ),
        default="EXACT",
    )
    integration: EnumProperty(
        name="Integration",
        description="How each cell crossing is integrated",
        items=(
            ("SAMPLES", "Samples", "Midpoint Riemann-sum samples per cell (paper)"),
            (
                "PREINTEGRATED",
                "Pre-Integrated",
                "Pieces integrated over the transfer function: for sharp colour maps, "
                "fewer pieces than samples for the same error",
            ),
        ),
        default="SAMPLES",
    )
    order: EnumProperty(
        name="Order",
        description="Order of the progressive passes",
        items=(
            ("TOP_DOWN", "Top-Down", "Coarse level first, then refine"),
            ("BOTTOM_UP", "Bottom-Up", "Finest level first, then the coarser ones"),
        ),
        default="TOP_DOWN",
    )
    root: PointerProperty(
        type=bpy.types.Object,
        name="Root",
        description="Empty whose transform places the data in the world",
    )


def _is_dataset(_self: "AMRSceneSettings", coll: bpy.types.Collection) -> bool:
    return coll.amr.is_dataset


class AMRSceneSettings(bpy.types.PropertyGroup):
    dataset: PointerProperty(
        type=bpy.types.Collection,
        name="Dataset",
        description="Imported AMR dataset that AMR renders use",
        poll=_is_dataset,
    )
    output_dir: StringProperty(
        name="Output",
        description="Folder for the passes written by background renders",
        default="//amr_render",
        subtype="DIR_PATH",
        options=BLEND_RELATIVE,
    )


_CLASSES = (AMRLevelSettings, AMRDatasetSettings, AMRSceneSettings)


def register() -> None:
    for cls in _CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Collection.amr = PointerProperty(type=AMRDatasetSettings)
    bpy.types.Scene.amr = PointerProperty(type=AMRSceneSettings)


def unregister() -> None:
    del bpy.types.Scene.amr
    del bpy.types.Collection.amr
    for cls in reversed(_CLASSES):
        bpy.utils.unregister_class(cls)
