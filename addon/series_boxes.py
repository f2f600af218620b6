"""The level objects of a series show the boxes of the frame's step: their mesh data is
swapped (the objects, their materials, parents and settings stay)."""

import bpy

from . import boxes, dataset, series_steps
from .properties import KEY_PATH, KEY_TIME


def show_frame(coll: bpy.types.Collection, frame: float, force: bool = False) -> bool:
    """Show the step of `frame`; True if the boxes changed. A step that cannot be loaded
    keeps the old boxes and leaves its message in `coll.amr_series.error`."""
    index = series_steps.step_index(coll, frame)
    b = coll.amr_series
    if index == b.shown and not force:
        return False
    s = coll.amr
    max_level = None if s.max_level < 0 else s.max_level
    try:
        path = series_steps.resolve_step(coll, index)
        # The boxes from the headers where the format allows (scrubbing stays quick);
        # the engine loads the data when it renders the frame.
        hierarchy = dataset.cache().outline(path, max_level)
    except Exception as exc:  # shown in the series panel and the console
        b.error = f"{exc}"
        print(f"AMR series {coll.name}: {exc}")
        return False
    b.error = ""
    show_hierarchy(coll, hierarchy)
    coll[KEY_PATH] = series_steps.step_paths(coll)[index]
    coll[KEY_TIME] = float(hierarchy.time)
    b.shown = index
    return True


def show_hierarchy(coll: bpy.types.Collection, hierarchy: object) -> None:
    """Put the hierarchy's boxes into the dataset's level objects (new levels get one)."""
    s = coll.amr
    for level in range(len(s.levels), hierarchy.num_levels):
        _add_level(coll, level)
    for level, item in enumerate(s.levels):
        obj = _level_object(item)
        if obj is None:
            continue
        if level < hierarchy.num_levels:
            mesh = boxes.level_mesh(item.name, hierarchy, level)
        else:  # this step has fewer levels: nothing to show
            mesh = bpy.data.meshes.new(item.name)
        old = obj.data
        for mat in old.materials:
            mesh.materials.append(mat)
        obj.data = mesh
        _retire(old)


# Box meshes replaced while a render runs (an animation's frame changes): removing one
# then frees data the render's evaluated copies still point to, and bpy 4.2 crashes at
# the next frame. They are removed when the render ends (handlers.render_done).
_rendering = False
_retired: list[str] = []


def render_started() -> None:
    global _rendering
    _rendering = True


def render_ended() -> None:
    global _rendering
    _rendering = False
    for name in _retired:
        mesh = bpy.data.meshes.get(name)
        if mesh is not None and mesh.users == 0:
            bpy.data.meshes.remove(mesh)
    _retired.clear()


def _retire(mesh: bpy.types.Mesh) -> None:
    if mesh.users:
        return
    if _rendering:
        _retired.append(mesh.name)
    else:
        bpy.data.meshes.remove(mesh)


def _level_object(item: bpy.types.PropertyGroup) -> bpy.types.Object | None:
    coll = item.collection
    if coll is None:
        return None
    return next((o for o in coll.objects if o.type == "MESH"), None)


def _add_level(coll: bpy.types.Collection, level: int) -> None:
    """A level the imported step did not have: its collection, object and settings."""
    s = coll.amr
    name = f"{coll.name} L{level}"
    level_coll = bpy.data.collections.new(name)
    level_coll.hide_render = True
    coll.children.link(level_coll)
    obj = bpy.data.objects.new(name, bpy.data.meshes.new(name))
    obj.data.materials.append(boxes.level_material(name, level))
    obj.color = boxes.level_colour(level)
    obj.parent = s.root
    obj.hide_render = True
    level_coll.objects.link(obj)
    item = s.levels.add()
    item.name = name
    item.collection = level_coll


def show_scene_frame(scene: bpy.types.Scene) -> int:
    """Every series dataset shows the step of the scene's frame; returns how many
    changed. Not while an interactive render runs: its frame changes come from the
    render thread, and the engine finds each frame's step itself."""
    if not bpy.app.background and bpy.app.is_job_running("RENDER"):
        return 0
    changed = 0
    for coll in series_steps.datasets():
        if len(series_steps.step_paths(coll)) > 1:
            changed += show_frame(coll, scene.frame_current)
    return changed
