"""Defaults that need field data (range, scale, a field check), taken on first render.

Import reads only headers and boxes; the value range comes from the cells'
distribution (amrstitch.defaults.value_defaults) when a render first loads the field,
and again after the field changes. A range or scale the user typed is kept.
"""

import bpy

from amrstitch import defaults

from . import dataset
from .properties import KEY_FIELDS, KEY_PATH


def _loader(coll: bpy.types.Collection):  # noqa: ANN202
    s = coll.amr
    max_level = None if s.max_level < 0 else s.max_level
    return lambda name: dataset.hierarchy(coll[KEY_PATH], name or None, max_level)


def apply_value_defaults(coll: bpy.types.Collection, force: bool = False) -> None:
    """Set the range (and scale) from the data where still automatic, or always."""
    s = coll.amr
    load = _loader(coll)
    if s.field_auto:  # a field picked by name alone may turn out constant: try the next
        fields = [str(f) for f in coll.get(KEY_FIELDS, [])] or [s.field]
        name = defaults.choose_field(fields, None, lambda f: load(f).value_range)
        if name != s.field:
            s.field = name  # (resets range_auto and scale_auto)
        s.field_auto = False
    if not (force or s.range_auto or s.scale_auto):
        return
    found = defaults.value_defaults(load(s.field))
    s.data_min, s.data_max = found.data_min, found.data_max
    scale_auto, range_auto = s.scale_auto or force, s.range_auto or force
    if range_auto:
        s.value_min, s.value_max = found.vmin, found.vmax
    if scale_auto:
        log = found.scale == "log" and s.value_min > 0 and s.value_max > 0
        s.value_scale = "LOG" if log else "LINEAR"
    s.range_auto = s.scale_auto = False


def ensure_defaults(scene: bpy.types.Scene, coll: bpy.types.Collection | None = None) -> None:
    """Before a render (main thread): settle what is still automatic."""
    from .render_job import active_dataset

    coll = coll or active_dataset(scene)
    if coll is not None:
        apply_value_defaults(coll)
