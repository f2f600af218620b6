"""The GPU half of Rendered shading: a pass uploaded as a texture and drawn over the
region, into an offscreen buffer of a headless Blender 5.2 (`gpu.init()`, EGL; Blender
4.5 has no GPU in background mode, so only 5.2 runs this). What is rendered for a view
is checked in test_addon_engine.py; the display transform itself is Blender's."""

import numpy as np

from blender_harness import run_in_blender

SCRIPT = """
import importlib
import gpu
import numpy as np
from mathutils import Matrix

gpu.init()
viewport = importlib.import_module(ADDON + ".addon.viewport")
w, h = 24, 16
y, x = np.mgrid[0:h, 0:w]
image = np.zeros((h, w, 4), np.float32)  # premultiplied, row 0 at the top
image[..., 3] = (x + 1) / w
image[..., 0] = 0.5 * image[..., 3]
image[..., 1] = (y / h) * image[..., 3]
view = viewport.ViewportRender()
view.image, view.fresh = image, True

class Engine:  # the display-space shader is Blender's; here only the calls are counted
    calls = []
    def bind_display_space_shader(self, scene):
        self.calls.append("bind")
    def unbind_display_space_shader(self):
        self.calls.append("unbind")

engine = Engine()
drawing = viewport.ViewportDrawing()
offscreen = gpu.types.GPUOffScreen(w, h, format="RGBA32F")
with offscreen.bind():
    gpu.state.active_framebuffer_get().clear(color=(0.0, 0.0, 0.0, 0.0))
    with gpu.matrix.push_pop(), gpu.matrix.push_pop_projection():
        gpu.matrix.load_identity()
        pixel_space = Matrix(((2 / w, 0, 0, -1), (0, 2 / h, 0, -1), (0, 0, 1, 0), (0, 0, 0, 1)))
        gpu.matrix.load_projection_matrix(pixel_space)  # what view_draw gets from Blender
        drawing.draw(engine, bpy.context.scene, view, w, h)
    pixels = np.array(offscreen.texture_color.read().to_list(), dtype=np.float32)
np.save(ARGS["out"], pixels.reshape(h, w, 4))
np.save(ARGS["image"], image)
RESULT["calls"] = engine.calls
RESULT["uploaded_once"] = not view.fresh and drawing.texture is not None
"""


def test_viewport_pass_is_drawn_as_uploaded(tmp_path):
    out, image = tmp_path / "drawn.npy", tmp_path / "image.npy"
    r = run_in_blender(SCRIPT, blender="5.2", args={"out": str(out), "image": str(image)})
    assert r["calls"] == ["bind", "unbind"] and r["uploaded_once"]
    drawn, expected = np.load(out), np.load(image)
    # The framebuffer is bottom-up; the texture is half floats (3 significant digits).
    np.testing.assert_allclose(drawn[::-1], expected, rtol=2e-3, atol=1e-3)
