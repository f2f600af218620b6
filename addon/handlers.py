"""Application handlers: series boxes follow the frame (replaced box meshes outlive a
running render), paths become blend-relative on save, and a loaded .blend shows its
frame's steps. All persistent (they survive loading another file) and removed again on
unregister."""

import bpy
from bpy.app.handlers import persistent

from . import series_boxes, series_steps


@persistent
def frame_change_post(scene: bpy.types.Scene, *_args: object) -> None:
    series_boxes.show_scene_frame(scene)


@persistent
def render_init(*_args: object) -> None:
    series_boxes.render_started()


@persistent
def render_done(*_args: object) -> None:
    series_boxes.render_ended()


@persistent
def save_pre(filepath: object = "", *_args: object) -> None:
    # Blender passes the path being written (older versions passed the scene).
    path = filepath if isinstance(filepath, str) and filepath else bpy.data.filepath
    if path and bpy.context.preferences.filepaths.use_relative_paths:
        series_steps.make_paths_relative(path)


@persistent
def load_post(*_args: object) -> None:
    # The saved boxes are the saved frame's step: nothing to load. Say which data is
    # missing (console and the series panel) while the user can still fix it.
    for coll in series_steps.datasets():
        report = series_steps.missing_report(coll)
        coll.amr_series.error = report
        if report:
            print(f"AMR Stitch: {coll.name}: {report}")


_HANDLERS = (
    (bpy.app.handlers.frame_change_post, frame_change_post),
    (bpy.app.handlers.render_init, render_init),
    (bpy.app.handlers.render_complete, render_done),
    (bpy.app.handlers.render_cancel, render_done),
    (bpy.app.handlers.save_pre, save_pre),
    (bpy.app.handlers.load_post, load_post),
)


def register() -> None:
    for handlers, fn in _HANDLERS:
        if fn not in handlers:
            handlers.append(fn)


def unregister() -> None:
    for handlers, fn in _HANDLERS:
        # A reloaded add-on has new function objects: remove by name as well.
        for h in [h for h in handlers if getattr(h, "__qualname__", None) == fn.__qualname__
                  and getattr(h, "__module__", None) == fn.__module__]:  # fmt: skip
            handlers.remove(h)
