"""Colour-map presets, the contour style, background and legend in a bare Blender."""

import numpy as np
import OpenImageIO as oiio
import pytest

from blender_harness import data_dir, run_in_blender

FRAME3 = data_dir() / "amrclaw" / "euler_3d_radial_r22" / "fort.q0003"

PRESETS = """
import importlib, os
import numpy as np
from amrstitch import colormaps
look = importlib.import_module(ADDON + ".addon.look")
ops_render = importlib.import_module(ADDON + ".addon.ops_render")
scene = bpy.context.scene
scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = (
    192, 108, 100)
bpy.ops.import_scene.amr_hierarchy(filepath=ARGS["path"], max_level=1)
coll = scene.amr.dataset
s = coll.amr
items = [i.identifier for i in s.look.bl_rna.properties["colormap"].enum_items]
alpha_before = [s.ramp.color_ramp.evaluate(t)[3] for t in (0.0, 0.5, 1.0)]
out = {}
for preset in items:
    s.look.colormap = preset
    ramp = s.ramp.color_ramp
    stops = [(e.position, tuple(e.color)) for e in ramp.elements]
    files = ops_render.render_to_files(scene, ARGS["tmp"] + "/" + preset)
    final = [f for f in files if f.endswith(".exr") and "_pass" not in os.path.basename(f)][0]
    expect = None
    if preset != "DEFAULT":
        pos = np.array([p for p, _ in stops])
        expect = colormaps.colormap_rgb(preset.lower(), pos).tolist()
    out[preset] = {"stops": stops, "expect": expect, "final": final,
                   "alpha": [ramp.evaluate(t)[3] for t in (0.0, 0.5, 1.0)]}
RESULT["presets"] = out
RESULT["alpha_before"] = alpha_before
# The ramp stays editable: a stop moved by hand is what renders.
s.ramp.color_ramp.elements[3].color = (1.0, 0.0, 0.0, 1.0)
RESULT["edited"] = tuple(s.ramp.color_ramp.elements[3].color)
s.look.style = "CONTOURS"
s.look.contour_count = 4
files = ops_render.render_to_files(scene, ARGS["tmp"] + "/contours")
RESULT["contours"] = [f for f in files if f.endswith("fort_q0003.exr")][0]
RESULT["contour_alpha"] = look.ramp_rgba(coll)[:, 3].tolist()
# Background and legend.
s.look.style = "RAMP"
ops_render.render_to_files(scene, ARGS["tmp"] + "/nolegend")
s.look.legend = s.look.legend_in_image = True
files = ops_render.render_to_files(scene, ARGS["tmp"] + "/legend")
RESULT["legend_files"] = sorted(os.path.basename(f) for f in files if "_pass" not in f)
RESULT["range"] = [s.value_min, s.value_max]
s.look.legend = s.look.legend_in_image = False
s.look.transparent = True
files = ops_render.render_to_files(scene, ARGS["tmp"] + "/transparent")
RESULT["transparent"] = [f for f in files if "_pass" not in os.path.basename(f)]
img = bpy.data.images[coll.name]
RESULT["image_cm"] = [img.use_view_as_render, img.colorspace_settings.is_data,
                      img.colorspace_settings.name, img.is_float]
"""


def read(path, fmt="float") -> np.ndarray:
    inp = oiio.ImageInput.open(str(path))
    assert inp is not None, oiio.geterror()
    pixels = np.asarray(inp.read_image(fmt))
    inp.close()
    return pixels


@pytest.fixture(scope="module")
def presets(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("look")
    r = run_in_blender(PRESETS, args={"tmp": str(tmp), "path": str(FRAME3)}, timeout=600)
    r["tmp"] = tmp
    return r


def test_each_preset_sets_the_map_keeps_opacity_and_renders(presets):
    out = presets["presets"]
    assert set(out) == {"DEFAULT", "VIRIDIS", "INFERNO", "MAGMA", "PLASMA", "CIVIDIS", "COOLWARM"}
    means = {}
    for name, d in out.items():
        if d["expect"] is not None:
            colours = np.array([c[:3] for _, c in d["stops"]])
            np.testing.assert_allclose(colours, np.array(d["expect"]), atol=1e-5)
            # Opacity profile kept from the ramp the preset replaced.
            np.testing.assert_allclose(d["alpha"], presets["alpha_before"], atol=0.02)
        image = read(d["final"])
        assert (image[..., 3] >= 0.05).mean() > 0.2, name
        visible = image[..., 3] > 0.05
        means[name] = (image[..., :3][visible] / image[..., 3:][visible]).mean(axis=0)
    # Different maps give different pictures.
    keys = list(means)
    for i, a in enumerate(keys):
        for b in keys[i + 1 :]:
            assert np.abs(means[a] - means[b]).max() > 0.01, (a, b)
    assert presets["edited"] == pytest.approx((1.0, 0.0, 0.0, 1.0))


def test_contour_style_renders_bands(presets):
    alpha = np.array(presets["contour_alpha"])
    t = np.linspace(0, 1, len(alpha))
    peaks = t[1:-1][(alpha[1:-1] > alpha[:-2]) & (alpha[1:-1] >= alpha[2:])]
    np.testing.assert_allclose(peaks, [0.125, 0.375, 0.625, 0.875], atol=0.01)
    image = read(presets["contours"])
    assert image[..., 3].max() > 0.05


def test_legend_beside_and_in_the_image(presets):
    assert presets["legend_files"] == ["fort_q0003.exr", "fort_q0003.png", "fort_q0003_legend.png"]
    folder = presets["tmp"] / "legend"
    bar = read(folder / "fort_q0003_legend.png", "uint8")
    assert bar.shape[0] == 160 and 20 < bar.shape[1] < 96  # at least 160 px tall
    final = read(folder / "fort_q0003.png", "uint8").astype(int)
    plain = read(presets["tmp"] / "nolegend" / "fort_q0003.png", "uint8").astype(int)
    changed = np.any(final != plain, axis=-1)
    cols = np.flatnonzero(changed.any(axis=0))
    assert changed.any() and cols.min() >= 192 - 96  # only at the right edge


def test_png_background_or_transparent(presets):
    plain = read(presets["tmp"] / "DEFAULT" / "fort_q0003.png", "uint8")
    assert (plain[..., 3] == 255).all() and plain[0, 0, :3].max() < 40  # dark, opaque
    exr = next(p for p in presets["transparent"] if p.endswith(".exr"))
    png = next(p for p in presets["transparent"] if p.endswith(".png"))
    alpha = read(exr)[..., 3]
    straight = oiio.ImageSpec()
    straight.attribute("oiio:UnassociatedAlpha", 1)
    inp = oiio.ImageInput.open(png, straight)
    png_alpha = np.asarray(inp.read_image("uint8"))[..., 3].astype(int)
    inp.close()
    assert np.abs(png_alpha - np.round(255 * alpha)).max() <= 1  # the EXR's alpha


BOXES = """
import importlib
import numpy as np
from bpy_extras.object_utils import world_to_camera_view
from mathutils import Vector
ops_render = importlib.import_module(ADDON + ".addon.ops_render")
camera = importlib.import_module(ADDON + ".addon.camera")
scene = bpy.context.scene
scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = (
    160, 90, 100)
bpy.ops.import_scene.amr_hierarchy(filepath=ARGS["path"], max_level=1)
coll = scene.amr.dataset
s = coll.amr
s.root.location = (0.4, -0.2, 0.1)  # the data's placement in the world is honoured
s.density = 0.0  # a transparent volume: only the lines show
s.look.boxes_in_render, s.look.box_line_width, s.look.box_opacity = True, 1.0, 1.0
bpy.ops.amr.frame_camera()
bpy.context.view_layer.update()
files = ops_render.render_to_files(scene, ARGS["tmp"] + "/boxes")
w, h = camera.render_size(scene)
corners = {}
for level, item in enumerate(s.levels):
    obj = item.collection.objects[0]
    pts = []
    for v in obj.data.vertices:
        view = world_to_camera_view(scene, scene.camera, obj.matrix_world @ v.co)
        pts.append((view.x * w, (1.0 - view.y) * h))
    corners[level] = pts
RESULT["corners"] = corners
RESULT["final"] = [f for f in files if f.endswith("fort_q0000.exr")][0]
from amrstitch.colormaps import LEVEL_COLOURS
RESULT["colours"] = [list(c[:3]) for c in LEVEL_COLOURS[:2]]
"""


def test_box_overlay_corners_land_where_blender_projects_them(tmp_path):
    frame0 = data_dir() / "amrclaw" / "euler_3d_radial_r22" / "fort.q0000"
    r = run_in_blender(BOXES, args={"tmp": str(tmp_path), "path": str(frame0)})
    image = read(r["final"])
    assert image.shape == (90, 160, 4)
    colours = [np.array(c) for c in r["colours"]]
    hits = 0
    for level in ("0", "1"):
        for x, y in r["corners"][level]:
            px, py = int(np.floor(x)), int(np.floor(y))
            assert 0 <= px < 160 and 0 <= py < 90
            rgba = image[py, px]
            assert rgba[3] == pytest.approx(1.0, abs=1e-6), (level, x, y)
            allowed = colours if level == "0" else colours[1:]  # finer lines on top
            assert min(np.abs(rgba[:3] - c).max() for c in allowed) < 1e-5, (level, x, y, rgba)
            hits += 1
    assert hits == 8 * (1 + 3)
    # Away from the lines the (transparent) volume shows nothing.
    lines = image[..., 3] > 0
    assert 0.005 < lines.mean() < 0.5
    assert not lines[0, 0] and not lines[-1, -1]


def test_viewport_image_and_png_share_colour_management(presets):
    # The Image Editor shows a non-render float image through the display's sRGB
    # transform only (no scene view transform such as AgX): what the PNG encodes.
    view_as_render, is_data, name, is_float = presets["image_cm"]
    assert not view_as_render and not is_data and is_float
    assert "linear" in name.lower()


ENGINE_DECORATIONS = """
import importlib, os
ops_render = importlib.import_module(ADDON + ".addon.ops_render")
scene = bpy.context.scene
scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = (
    160, 90, 100)
bpy.ops.import_scene.amr_hierarchy(filepath=ARGS["path"], max_level=1)
s = scene.amr.dataset.amr
s.look.boxes_in_render = True
s.look.legend_in_image = True
s.look.transparent = True
scene.render.film_transparent = True
files = ops_render.render_to_files(scene, ARGS["tmp"] + "/op")
RESULT["op"] = [f for f in files if f.endswith(".exr") and "_pass" not in os.path.basename(f)][0]
scene.render.engine = "AMR_STITCH"
st = scene.render.image_settings
st.file_format, st.color_depth, st.color_mode = "OPEN_EXR", "32", "RGBA"
scene.view_settings.view_transform = "Standard"
scene.render.filepath = ARGS["tmp"] + "/engine.exr"
bpy.ops.render.render(write_still=True)
s.look.boxes_in_render = s.look.legend_in_image = False
scene.render.filepath = ARGS["tmp"] + "/plain.exr"
bpy.ops.render.render(write_still=True)
"""


def test_engine_final_image_carries_boxes_and_legend(tmp_path):
    """F12 with the box overlay and the legend in the image gives the operator's final
    file (same functions); with both off the engine's image is the plain render."""
    r = run_in_blender(ENGINE_DECORATIONS, args={"path": str(FRAME3), "tmp": str(tmp_path)})
    op, engine, plain = (
        read(p) for p in (r["op"], tmp_path / "engine.exr", tmp_path / "plain.exr")
    )
    np.testing.assert_allclose(engine, op, rtol=0, atol=1e-6)
    assert np.abs(engine - plain).max() > 0.1  # the lines and the bar are there
