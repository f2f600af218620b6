"""Defaults that need field data (range, scale, a field check), taken on first render.

Import reads only headers and boxes; the value range comes from the cells'
distribution (amrstitch.defaults.value_defaults) when a render first loads the field,
and again after the field changes. A range or scale the user typed is kept.
"""

import bpy
import numpy as np

from amrstitch import defaults

from . import dataset
from .properties import KEY_FIELDS, KEY_PATH


def _loader(coll: bpy.types.Collection):  # noqa: ANN202
    s = coll.amr
    max_level = None if s.max_level < 0 else s.max_level
    dtype = s.value_storage.lower()  # the renders' cache entry: loaded once
    return lambda name: dataset.hierarchy(coll[KEY_PATH], name or None, max_level, dtype)


def _choose(coll: bpy.types.Collection, force: bool) -> tuple | None:
    """(field, found defaults, range_auto, scale_auto) still to apply, None when none."""
    s = coll.amr
    load = _loader(coll)
    name = s.field
    if s.field_auto:  # a field picked by name alone may turn out constant: try the next
        fields = [str(f) for f in coll.get(KEY_FIELDS, [])] or [s.field]
        name = defaults.choose_field(fields, None, lambda f: load(f).value_range)
    range_auto = force or s.range_auto or name != s.field
    scale_auto = force or s.scale_auto or name != s.field
    if not (range_auto or scale_auto or s.field_auto):
        return None
    return name, defaults.value_defaults(load(name)), range_auto, scale_auto


def apply_value_defaults(coll: bpy.types.Collection, force: bool = False) -> tuple:
    """Settle the field, range and scale still automatic (or all, with force) and
    return the (vmin, vmax, scale) to render with. Where Blender does not allow writing
    to data (a render engine's thread) the values are used without being stored."""
    s = coll.amr
    chosen = _choose(coll, force)
    if chosen is None:
        return s.value_min, s.value_max, s.value_scale
    name, found, range_auto, scale_auto = chosen
    vmin, vmax = (found.vmin, found.vmax) if range_auto else (s.value_min, s.value_max)
    scale = s.value_scale
    if scale_auto:
        scale = "LOG" if found.scale == "log" and vmin > 0 and vmax > 0 else "LINEAR"
    try:
        if name != s.field:
            s.field = name  # (resets range_auto and scale_auto)
        s.field_auto = False
        s.data_min, s.data_max = found.data_min, found.data_max
        s.value_min, s.value_max = vmin, vmax
        s.value_scale = scale
        s.range_auto = s.scale_auto = False
    except (AttributeError, RuntimeError):  # "Writing to ID classes ... not allowed"
        # Rounded as the (float32) properties would hold them: the same picture later.
        return float(np.float32(vmin)), float(np.float32(vmax)), scale
    return s.value_min, s.value_max, s.value_scale  # as stored (float32), as later renders


def ensure_defaults(scene: bpy.types.Scene, coll: bpy.types.Collection | None = None) -> tuple:
    """Before a render: settle what is still automatic; the (vmin, vmax, scale) to use."""
    from .render_job import active_dataset

    coll = coll or active_dataset(scene)
    if coll is None:
        raise ValueError("No AMR dataset in the scene (File > Import > AMR Hierarchy)")
    return apply_value_defaults(coll)
