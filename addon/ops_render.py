"""Render AMR: progressive passes into the Image Editor, or files in background mode."""

import os
from collections.abc import Callable

import bpy
import numpy as np
from bpy.props import StringProperty

from amrstitch.cli import file_stem

from . import look, render_job
from .image_files import write_pass  # OpenImageIO when importable, else Blender's API
from .path_props import BLEND_RELATIVE
from .worker import RenderWorker


def show_pass(name: str, image: np.ndarray) -> bpy.types.Image:
    """Copy a pass (row 0 at the top) into the float Image `name` (Blender: bottom-up)."""
    height, width = image.shape[:2]
    img = bpy.data.images.get(name)
    if img is None or not img.is_float:
        img = bpy.data.images.new(name, width, height, alpha=True, float_buffer=True)
    elif tuple(img.size) != (width, height):
        img.scale(width, height)
    img.pixels.foreach_set(np.ascontiguousarray(image[::-1], dtype=np.float32).ravel())
    img.update()
    return img


def render_to_files(
    scene: bpy.types.Scene,
    output_dir: str,
    control: object | None = None,
    on_pass: Callable[[int, object], None] | None = None,
) -> list[str]:
    """Render synchronously, write every pass and the final image; return the paths.

    `on_pass(index, pass)` runs after each pass is written (a batch script can cancel
    through `control` there). A cancelled render writes no final image.
    """
    import amrstitch

    control = control or amrstitch.RenderControl()
    snap = render_job.snapshot(scene)
    os.makedirs(output_dir, exist_ok=True)
    stem = os.path.join(output_dir, file_stem(snap.name))
    background = snap.extra.get("png_background")  # None: a PNG with alpha
    written: list[str] = []
    last = None
    for index, rendered in enumerate(render_job.passes(snap, control)):
        if control.cancelled:
            break  # cancelled: write nothing more
        image = look.draw_boxes(snap.extra.get("boxes"), snap, rendered.image, rendered.levels)
        written += write_pass(image, f"{stem}_pass{index}", background)
        last = rendered
        last_image = image
        if on_pass is not None:
            on_pass(index, rendered)
    if last is not None:
        show_pass(snap.name, last.image)
        if not control.cancelled:
            final = last_image
            if snap.extra.get("boxes") is not None:  # the complete image: depth-correct
                final = look.boxes_at_depth(snap.extra["boxes"], snap, last.image)
            final, legend_files = look.legend_outputs(snap.extra.get("legend"), final, stem)
            written += write_pass(final, stem, background) + legend_files
    return written


def render_blocked(scene: bpy.types.Scene | None, running: bool) -> str:
    """Why Render AMR cannot run now ('' if it can): shown on the greyed-out entry."""
    if running:
        return "An AMR render is running (Esc cancels it)"
    if scene is None:
        return "No scene"
    if render_job.active_dataset(scene) is None:
        return render_job.NO_DATASET
    if scene.camera is None:
        return "The scene has no camera (AMR > Frame Camera makes one)"
    return ""


def _image_editors(context: bpy.types.Context) -> list[bpy.types.Area]:
    return [
        area
        for window in context.window_manager.windows
        for area in window.screen.areas
        if area.type == "IMAGE_EDITOR"
    ]


def _show_in_image_editor(context: bpy.types.Context, img: bpy.types.Image) -> None:
    """Show the image in an open Image Editor, or open one as F12 does."""
    areas = _image_editors(context)
    if not areas:
        try:
            bpy.ops.render.view_show("INVOKE_DEFAULT")  # a render window, as F12 opens
        except RuntimeError:
            return  # no window to open one in: the image is still in bpy.data.images
        areas = _image_editors(context)
    for area in areas[:1]:
        area.spaces.active.image = img
        area.tag_redraw()


class AMR_OT_render(bpy.types.Operator):
    """Render the active AMR dataset with the scene camera, pass by pass (Esc cancels)"""

    bl_idname = "amr.render"
    bl_label = "Render AMR"
    bl_options = {"REGISTER"}

    output_dir: StringProperty(
        name="Output Folder",
        description="Where background renders write the passes (default: the scene's)",
        subtype="DIR_PATH",
        options=BLEND_RELATIVE,
    )

    _running = False  # one interactive render at a time

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        scene = context.scene
        why = render_blocked(scene, cls._running)
        if why:
            cls.poll_message_set(why)
        return not why

    def execute(self, context: bpy.types.Context) -> set[str]:
        if bpy.app.background or context.window is None:
            return self._run_sync(context)
        return self._start_modal(context)

    def invoke(self, context: bpy.types.Context, _event: bpy.types.Event) -> set[str]:
        return self.execute(context)

    # --- background: synchronous, files ---
    def _run_sync(self, context: bpy.types.Context) -> set[str]:
        # "//" is the .blend's folder; an unsaved file resolves it against the cwd.
        out = os.path.abspath(bpy.path.abspath(self.output_dir or context.scene.amr.output_dir))
        unchained: list[int | None] = []
        try:
            written = render_to_files(
                context.scene,
                out,
                on_pass=lambda _i, p: unchained.append(p.stats["unchained_pixels"]),
            )
        except Exception as exc:
            self.report({"ERROR"}, f"{exc}")
            return {"CANCELLED"}
        self.report({"INFO"}, f"AMR render: {len(written)} files in {out}")
        self._report_watertight(unchained)
        return {"FINISHED"}

    def _report_watertight(self, unchained: list[int | None]) -> None:
        report = render_job.watertight_report(unchained)
        if report is not None:
            self.report({report[0]}, report[1])

    # --- interactive: worker thread + modal timer on the main thread ---
    def _start_modal(self, context: bpy.types.Context) -> set[str]:
        try:
            self._worker = RenderWorker(render_job.snapshot(context.scene)).start()
        except Exception as exc:
            self.report({"ERROR"}, f"{exc}")
            return {"CANCELLED"}
        AMR_OT_render._running = True
        self._unchained = []
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.1, window=context.window)
        wm.progress_begin(0.0, 1.0)
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def modal(self, context: bpy.types.Context, event: bpy.types.Event) -> set[str]:
        worker = self._worker
        if event.type == "ESC" and event.value == "PRESS":
            worker.cancel()
            return {"RUNNING_MODAL"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}  # the interface stays live while the core works
        try:
            for rendered in worker.poll():
                _show_in_image_editor(context, show_pass(worker.snap.name, rendered.image))
                self._unchained.append(rendered.stats["unchained_pixels"])
        except Exception as exc:  # never leave the operator (and its timer) running
            worker.cancel()
            worker.error = f"{exc}"
            worker.wait()
        context.window_manager.progress_update(worker.progress)
        return self._finish(context) if worker.finished else {"RUNNING_MODAL"}

    def cancel(self, context: bpy.types.Context) -> None:
        """Blender drops the modal operator (file loaded, window closed): stop the core
        and release the timer, so the operator never stays greyed out."""
        self._worker.cancel()
        self._stop(context)

    def _stop(self, context: bpy.types.Context) -> None:
        if getattr(self, "_timer", None) is not None:
            context.window_manager.event_timer_remove(self._timer)
            self._timer = None
            context.window_manager.progress_end()
        AMR_OT_render._running = False

    def _finish(self, context: bpy.types.Context) -> set[str]:
        self._stop(context)
        worker = self._worker
        if worker.error is not None:
            self.report({"ERROR"}, worker.error)
            return {"CANCELLED"}
        if worker.control.cancelled:
            self.report({"WARNING"}, f"AMR render cancelled after {worker.passes_done} passes")
            return {"CANCELLED"}
        self.report({"INFO"}, f"AMR render: {worker.passes_done} passes")
        self._report_watertight(self._unchained)
        return {"FINISHED"}


def menu_render(self: bpy.types.Menu, _context: bpy.types.Context) -> None:
    self.layout.separator()
    self.layout.operator(AMR_OT_render.bl_idname, icon="RENDER_STILL")


_keymaps: list = []


def register() -> None:
    bpy.utils.register_class(AMR_OT_render)
    bpy.types.TOPBAR_MT_render.append(menu_render)
    kc = bpy.context.window_manager.keyconfigs.addon
    if kc is not None:  # None in background mode
        km = kc.keymaps.new(name="Screen", space_type="EMPTY")
        kmi = km.keymap_items.new(AMR_OT_render.bl_idname, "F12", "PRESS", ctrl=True, shift=True)
        _keymaps.append((km, kmi))


def unregister() -> None:
    for km, kmi in _keymaps:
        km.keymap_items.remove(kmi)
    _keymaps.clear()
    bpy.types.TOPBAR_MT_render.remove(menu_render)
    bpy.utils.unregister_class(AMR_OT_render)
