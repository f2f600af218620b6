"""Rendered shading in the 3D View with the AMR Stitch engine: the view's own matrices,
rendered on a worker thread (progressive, coarse level first) and drawn as a texture
through Blender's display transform. A changed view or setting restarts the render.

Only the upload and the drawing need a window (GPU); what is rendered, and when a
render restarts, is plain logic (`ViewportRender.update`), tested headless.
"""

import bpy
import numpy as np

from . import render_job
from .engine import world_background
from .worker import RenderWorker

_FIELDS = ("path", "field", "max_level", "view", "projection", "width", "height", "rgba",
           "vmin", "vmax", "value_scale", "level_opacity", "level_saturation", "order",
           "samples_per_cell", "mapping", "integration", "dtype", "min_cell_pixels",
           "background")  # fmt: skip


def same_render(a: render_job.RenderSnapshot | None, b: render_job.RenderSnapshot) -> bool:
    """Whether two snapshots render the same picture (then the running render goes on)."""
    if a is None:
        return False
    return all(
        np.array_equal(np.asarray(getattr(a, f)), np.asarray(getattr(b, f))) for f in _FIELDS
    )


def pixel_size(scene: bpy.types.Scene, width: int, height: int) -> int:
    """Scene > Render > Pixel Size for viewport renders (Automatic: 2 above 1 megapixel)."""
    size = scene.render.preview_pixel_size
    if size == "AUTO":
        return 2 if width * height > 1_000_000 else 1
    return int(size)


class ViewportRender:
    """One 3D View's render: the snapshot it shows, its worker and its last pass."""

    def __init__(self) -> None:
        self.snap: render_job.RenderSnapshot | None = None
        self.worker: RenderWorker | None = None
        self.image: np.ndarray | None = None  # the last pass, row 0 at the top
        self.fresh = False  # a pass arrived since the last upload
        self.error = ""

    def update(
        self,
        scene: bpy.types.Scene,
        depsgraph: bpy.types.Depsgraph,
        world_to_view: object,
        projection: object,
        width: int,
        height: int,
    ) -> bool:
        """Restart if what the view shows changed, take finished passes; returns whether
        the render is still running (the view should redraw again)."""
        div = pixel_size(scene, width, height)
        size = (max(1, width // div), max(1, height // div))
        try:
            snap = render_job.snapshot(
                scene, depsgraph=depsgraph, view_override=(world_to_view, projection, *size)
            )
            snap.background = world_background(scene)
        except Exception as exc:  # shown as the engine's report; nothing to draw
            self.stop()
            self.error, self.image = f"{exc}", None
            return False
        if not same_render(self.snap, snap):
            self.stop()
            self.snap, self.error = snap, ""
            self.worker = RenderWorker(snap).start()
        if self.worker is None:
            return False
        for rendered in self.worker.poll():
            self.image, self.fresh = rendered.image, True
        if self.worker.finished and self.worker.error:
            self.error = self.worker.error
        return not self.worker.finished

    def stop(self) -> None:
        if self.worker is not None and not self.worker.finished:
            self.worker.cancel()
            self.worker.wait()
        self.worker = None


class ViewportDrawing:
    """The GPU side: the last pass as a texture, drawn over the region (needs a window)."""

    def __init__(self) -> None:
        self.texture = None

    def draw(self, engine: bpy.types.RenderEngine, scene: bpy.types.Scene, view: ViewportRender,
             width: int, height: int) -> None:  # fmt: skip
        import gpu
        from gpu_extras.presets import draw_texture_2d

        if view.image is None:
            return
        if view.fresh or self.texture is None:
            h, w = view.image.shape[:2]
            flat = np.ascontiguousarray(view.image[::-1], dtype=np.float32).ravel()
            buffer = gpu.types.Buffer("FLOAT", flat.size, flat)
            self.texture = gpu.types.GPUTexture((w, h), format="RGBA16F", data=buffer)
            view.fresh = False
        gpu.state.blend_set("ALPHA_PREMULT")
        engine.bind_display_space_shader(scene)
        draw_texture_2d(self.texture, (0, 0), width, height)
        engine.unbind_display_space_shader()
        gpu.state.blend_set("NONE")
