"""The AMR Stitch render engine: F12, Ctrl F12 and `blender -b ... -a` render the active
dataset (the step of the frame) with the scene camera into Blender's render result, so
Blender shows each pass, colour-manages it and writes the file in the scene's format.

The passes are computed by render_job.passes on a worker thread (the same code as the
AMR > Render operator and `blender -c amr_render`); the engine's own thread polls
test_break so Esc stops the core within one tile.
"""

import time
from collections.abc import Callable

import bpy
import numpy as np

from . import dataset, look, render_job
from .worker import RenderWorker

ENGINE_ID = "AMR_STITCH"


def border_window(render: bpy.types.RenderSettings, width: int, height: int) -> tuple:
    """(x0, y0, w, h) in pixels, y0 from the bottom, of what Blender renders: the whole
    frame, or the render region when Render Region is on (Blender truncates the float
    product of the border and the size, as here)."""
    if not render.use_border:
        return 0, 0, width, height
    f = np.float32
    x0, x1 = (int(f(v) * f(width)) for v in (render.border_min_x, render.border_max_x))
    y0, y1 = (int(f(v) * f(height)) for v in (render.border_min_y, render.border_max_y))
    return x0, y0, max(1, x1 - x0), max(1, y1 - y0)


def crop_projection(projection: np.ndarray, width: int, height: int, window: tuple) -> np.ndarray:
    """The projection whose image is the window (x0, y0 from the bottom, w, h) of the
    full `width` x `height` image: pixel centres land on the same rays."""
    x0, y0, w, h = window
    a = np.eye(4)
    a[0, 0], a[0, 3] = width / w, (width - 2.0 * x0) / w - 1.0
    a[1, 1], a[1, 3] = height / h, (height - 2.0 * y0) / h - 1.0
    return a @ projection


def world_background(scene: bpy.types.Scene) -> tuple[float, float, float, float]:
    """Premultiplied RGBA behind the volume: transparent with Film > Transparent, else the
    world colour (black without a world), as Blender's engines show the background."""
    if scene.render.film_transparent:
        return (0.0, 0.0, 0.0, 0.0)
    colour = tuple(scene.world.color) if scene.world is not None else (0.0, 0.0, 0.0)
    return (*(float(c) for c in colour[:3]), 1.0)


def engine_snapshot(
    engine: bpy.types.RenderEngine, depsgraph: bpy.types.Depsgraph
) -> tuple[render_job.RenderSnapshot, tuple]:
    """The render's snapshot for the engine's frame, camera and window; and the window."""
    scene_eval = depsgraph.scene
    scene = scene_eval.original
    camera = engine.camera_override or scene_eval.camera
    snap = render_job.snapshot(
        scene,
        depsgraph=depsgraph,
        camera_object=camera.original if camera is not None else None,
        frame=scene_eval.frame_current + scene_eval.frame_subframe,
    )
    snap.background = world_background(scene)
    window = border_window(scene.render, snap.width, snap.height)
    if window != (0, 0, snap.width, snap.height):
        snap.projection = crop_projection(snap.projection, snap.width, snap.height, window)
        snap.width, snap.height = window[2], window[3]
    return snap, window


def pass_stats(snap: render_job.RenderSnapshot, index: int, rendered: object, total: int) -> str:
    levels = rendered.levels
    span = f"{levels[0]}-{levels[-1]}" if len(levels) > 1 else f"{levels[0]}"
    step = f" | Step {snap.step + 1}/{snap.num_steps}" if snap.num_steps > 1 else ""
    cells = rendered.stats.get("cells_projected")
    projected = f" | {cells:,} cells projected" if cells is not None else ""
    return (
        f"{snap.name}{step} | Pass {index + 1}/{total}: levels {span}{projected} "
        f"| {rendered.stats.get('seconds', 0.0):.2f} s"
    )


def finished_image(snap: render_job.RenderSnapshot, image: np.ndarray) -> np.ndarray | None:
    """The complete image with the dataset's box overlay (depth-correct) and the legend
    composited in, as the operator's final file has them; None when both are off."""
    boxes, legend = snap.extra.get("boxes"), snap.extra.get("legend")
    if boxes is None and not (legend and legend["composite"]):
        return None
    final = look.boxes_at_depth(boxes, snap, image) if boxes is not None else image
    if legend and legend["composite"]:
        final, _ = look.legend_outputs({**legend, "write": False}, final, "")
    return final.astype(np.float32, copy=False)


class AMRRenderEngine(bpy.types.RenderEngine):
    """Crack-free volume rendering of AMR datasets (Weber et al. 2001)."""

    bl_idname = ENGINE_ID
    bl_label = "AMR Stitch"
    bl_use_postprocess = True  # compositing and the sequencer run on its result
    bl_use_preview = False  # no material previews: it draws volumes, not materials
    bl_use_eevee_viewport = True  # Material Preview shading stays available
    bl_use_shading_nodes_custom = False  # objects keep Blender's material panels

    def render(self, depsgraph: bpy.types.Depsgraph) -> None:
        try:
            snap, window = engine_snapshot(self, depsgraph)
        except Exception as exc:  # no dataset or camera, missing data: say so
            self._fail(f"{exc}")
            return
        layer = depsgraph.view_layer.name
        result = self.begin_result(0, 0, window[2], window[3], layer=layer)
        try:
            self._render_passes(snap, result)
        except Exception as exc:  # never a silently partial picture: an error
            self._fail(f"{exc}")
        finally:
            self.end_result(result)

    def _render_passes(self, snap: render_job.RenderSnapshot, result: object) -> None:
        combined = result.layers[0].passes["Combined"]
        worker = RenderWorker(snap).start()
        self.update_stats("", f"{snap.name}: loading and building the mesh")
        unchained: list[int | None] = []

        last: list[object] = []

        def show(index: int, rendered: object) -> None:
            image = look.draw_boxes(snap.extra.get("boxes"), snap, rendered.image, rendered.levels)
            last[:] = [rendered]
            combined.rect.foreach_set(np.ascontiguousarray(image[::-1]).ravel())
            self.update_result(result)
            self.update_stats("", pass_stats(snap, index, rendered, worker.num_passes))
            mib = dataset.cache().used_bytes / (1 << 20)
            self.update_memory_stats(memory_used=mib, memory_peak=mib)
            unchained.append(rendered.stats.get("unchained_pixels"))

        try:
            run_passes(worker, self.test_break, show, self.update_progress)
        finally:
            if not worker.finished:  # after an error here: stop the core
                worker.cancel()
                worker.wait()
        if worker.error is not None:
            self._fail(worker.error)
        elif last and not worker.control.cancelled and not self.test_break():
            final = finished_image(snap, last[0].image)
            if final is not None:  # depth-correct boxes, the legend: as the files get them
                combined.rect.foreach_set(np.ascontiguousarray(final[::-1]).ravel())
                self.update_result(result)
        report = render_job.watertight_report(unchained)
        if report is not None:  # Check Watertight is on: say what it found
            self.report({report[0]}, report[1])

    # --- Rendered shading in the 3D View (see viewport.py)
    def view_update(self, _context: bpy.types.Context, _depsgraph: bpy.types.Depsgraph) -> None:
        pass  # view_draw compares what it would render with what is running

    def view_draw(self, context: bpy.types.Context, depsgraph: bpy.types.Depsgraph) -> None:
        from . import viewport  # it imports this module

        if getattr(self, "_viewport", None) is None:
            self._viewport = viewport.ViewportRender()
            self._drawing = viewport.ViewportDrawing()
        region, rv3d = context.region, context.region_data
        running = self._viewport.update(
            depsgraph.scene.original,
            depsgraph,
            rv3d.view_matrix,
            rv3d.window_matrix,
            region.width,
            region.height,
        )
        self._drawing.draw(self, depsgraph.scene, self._viewport, region.width, region.height)
        if running:
            self.tag_redraw()  # poll again for the next pass

    def __del__(self) -> None:
        view = getattr(self, "_viewport", None)
        if view is not None:
            view.stop()

    def _fail(self, message: str) -> None:
        self.report({"ERROR"}, f"AMR Stitch: {message}")
        if not bpy.app.background and hasattr(self, "error_set"):
            self.error_set(f"AMR Stitch: {message}")  # shown in the render window


def run_passes(
    worker: RenderWorker,
    test_break: Callable[[], bool],
    show: Callable[[int, object], None],
    progress: Callable[[float], None] | None = None,
) -> int:
    """Wait for the worker's passes on this (the render) thread and show(index, pass)
    each; once test_break() is true nothing more is shown and the core stops within
    one tile. Returns the number of passes shown."""
    shown = 0
    while not worker.finished:
        time.sleep(0.02)  # the core works with the GIL released
        for rendered in worker.poll():
            if test_break():
                break
            show(shown, rendered)
            shown += 1
        if test_break():
            worker.cancel()
            worker.wait()
        if progress is not None:
            progress(worker.progress)
    return shown


# Generic panels that do not apply: no stereo views, no scene geometry to simplify.
_NOT_SUPPORTED = {"RENDER_PT_stereoscopy", "RENDER_PT_simplify"}


def _compatible_panels() -> list[type]:
    """Blender's engine-neutral panels (format, frame range, output, colour management,
    camera lens, ...): those that list the Blender renderer among their engines."""
    out = []
    for name in dir(bpy.types):
        cls = getattr(bpy.types, name, None)
        engines = getattr(cls, "COMPAT_ENGINES", None)
        if isinstance(engines, set) and "BLENDER_RENDER" in engines:
            if name not in _NOT_SUPPORTED and not name.startswith("RENDER_PT_simplify"):
                out.append(cls)
    return out


def register() -> None:
    bpy.utils.register_class(AMRRenderEngine)
    for panel in _compatible_panels():
        panel.COMPAT_ENGINES.add(ENGINE_ID)


def unregister() -> None:
    for panel in _compatible_panels():
        panel.COMPAT_ENGINES.discard(ENGINE_ID)
    bpy.utils.unregister_class(AMRRenderEngine)
