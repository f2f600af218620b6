"""bpy.ops.amr.render in a bare Blender with the installed extension zip (headless)."""

from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest

from blender_harness import data_dir, run_in_blender

FRAME0 = data_dir() / "amrclaw" / "euler_3d_radial_r22" / "fort.q0000"

# Blender-side helpers shared by the scripts below.
COMMON = """
import importlib, os
import numpy as np
import amrstitch
from bpy_extras.object_utils import world_to_camera_view
from mathutils import Vector

def mod(name):
    return importlib.import_module(ADDON + ".addon." + name)

def setup(path, size=(64, 48), direction=(1.0, -1.3, 0.8)):
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    assert bpy.ops.import_scene.amr_hierarchy(filepath=path) == {"FINISHED"}
    mod("framing").frame_camera(scene, scene.amr.dataset, direction=direction)
    return scene, scene.amr.dataset

def pixels_of(scene, points):
    # Blender's own mapping: normalised camera view -> pixels, x right, y down.
    bpy.context.view_layer.update()
    w, h = mod("camera").render_size(scene)
    out = []
    for p in points:
        v = world_to_camera_view(scene, scene.camera, Vector(p))
        out.append((v.x * w, (1.0 - v.y) * h))
    return out
"""

CAMERA = (
    COMMON
    + """
# One box of constant value: everything between the outermost cell centres is opaque.
n = 6
h = amrstitch.Hierarchy.from_arrays((0.2, -0.3, 0.1), (0.25, 0.25, 0.25), [],
                                    [(0, (0, 0, 0), (n - 1, n - 1, n - 1), np.ones((n, n, n)))])
path = amrstitch.save_npz(h, ARGS["tmp"] + "/box.npz")
scene, coll = setup(str(path), size=(80, 60))
cam = scene.camera.data
cam.type = ARGS["type"]
cam.shift_x, cam.shift_y = ARGS["shift"]
if cam.type == "ORTHO":
    cam.ortho_scale = 6.0
s = coll.amr
mod("transfer").set_ramp(s.ramp.color_ramp, ((0.0, (1, 1, 1, 1)), (1.0, (1, 1, 1, 1))))
# Density is relative to the domain's mean chord (1 data unit here): 20 per data unit,
# ~e^-25 through the box: opaque but for grazing rays at the edge.
s.density = 20.0
coll.amr.root.location = (0.3, 0.2, -0.1)  # the root's transform must be honoured
coll.amr.root.rotation_euler = (0.2, -0.1, 0.4)
coll.amr.root.scale = (1.5, 1.5, 1.5)
bpy.context.view_layer.update()
mod("framing").frame_camera(scene, coll, direction=(1.0, -1.3, 0.8), lens=35.0)
bpy.context.view_layer.update()
# World positions of the corners of the rendered region (hull of the cell centres)
# and of a box corner.
lo = np.array(h.origin) + 0.5 * 0.25
hi = np.array(h.origin) + (n - 0.5) * 0.25
hull = [(x, y, z) for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
m = coll.amr.root.matrix_world
world = [tuple(m @ Vector(c)) for c in hull]
RESULT["blender_px"] = pixels_of(scene, world)
snap = mod("render_job").snapshot(scene)
camera = amrstitch.Camera.from_matrices(snap.view, snap.projection, snap.width, snap.height)
RESULT["core_px"] = camera.project(np.array(hull)).tolist()
paths = mod("ops_render").render_to_files(scene, ARGS["tmp"] + "/out")
RESULT["final"] = [p for p in paths if not "_pass" in os.path.basename(p)]
"""
)


def read_exr(path: str) -> np.ndarray:
    inp = oiio.ImageInput.open(path)
    assert inp is not None, oiio.geterror()
    pixels = inp.read_image("float")
    spec = inp.spec()
    inp.close()
    assert (spec.nchannels, spec.format) == (4, oiio.TypeDesc("float"))
    return np.asarray(pixels, dtype=np.float32)


@pytest.mark.parametrize(
    "cam_type, shift", [("PERSP", (0.12, -0.07)), ("ORTHO", (-0.06, 0.05))], ids=["persp", "ortho"]
)
def test_camera_pixels_match_blender(tmp_path, cam_type, shift):
    r = run_in_blender(CAMERA, args={"tmp": str(tmp_path), "type": cam_type, "shift": shift})
    blender_px = np.array(r["blender_px"])
    # The core's camera maps the corners exactly where Blender does.
    np.testing.assert_allclose(np.array(r["core_px"]), blender_px, atol=1e-3)
    # And the rendered image covers exactly those pixels (one pixel for rasterisation).
    image = read_exr(next(p for p in r["final"] if p.endswith(".exr")))
    ys, xs = np.nonzero(image[..., 3] > 0.5)
    assert len(xs) > 20
    lo, hi = blender_px.min(axis=0), blender_px.max(axis=0)
    assert (lo > 1).all() and (hi < np.array([80, 60]) - 1).all()  # all in frame
    assert xs.min() == pytest.approx(lo[0], abs=1.0) and xs.max() + 1 == pytest.approx(
        hi[0], abs=1.0
    )
    assert ys.min() == pytest.approx(lo[1], abs=1.0) and ys.max() + 1 == pytest.approx(
        hi[1], abs=1.0
    )


OPACITY = (
    COMMON
    + """
scene, coll = setup(ARGS["path"])
s = coll.amr
render = mod("ops_render").render_to_files
cache = mod("dataset").cache_info
RESULT["a"] = render(scene, ARGS["tmp"] + "/a")
mesh_cached = dict(cache())
finest = len(s.levels) - 1
s.levels[finest].opacity = 0.0
RESULT["b"] = render(scene, ARGS["tmp"] + "/b")
RESULT["cache_same"] = mesh_cached == cache() and all(cache().values())
RESULT["num_levels"] = len(s.levels)
# The finest level's boxes grown by one coarser cell (its stitch cells reach that far).
h = mod("dataset").hierarchy(coll["amr_path"])
dx_coarse = np.array(h.dx(finest - 1))
m = s.root.matrix_world
rects = []
for lo, hi in h.boxes(finest):
    a = np.array(h.origin) + lo * np.array(h.dx(finest)) - dx_coarse
    b = np.array(h.origin) + (hi + 1) * np.array(h.dx(finest)) + dx_coarse
    corners = [m @ Vector((x, y, z)) for x in (a[0], b[0]) for y in (a[1], b[1])
               for z in (a[2], b[2])]
    px = np.array(pixels_of(scene, corners))
    rects.append(px.min(axis=0).tolist() + px.max(axis=0).tolist())
RESULT["rects"] = rects
"""
)


def test_level_opacity_zero_changes_only_that_level(tmp_path):
    r = run_in_blender(OPACITY, args={"tmp": str(tmp_path), "path": str(FRAME0)})
    assert r["cache_same"]  # the second render reused the loaded hierarchy and mesh
    final = [p for p in r["a"] if p.endswith(".exr") and "_pass" not in Path(p).name][0]
    a = read_exr(final)
    b = read_exr(str(tmp_path / "b" / Path(final).name))
    diff = np.abs(a - b).max(axis=-1)
    changed = diff > 1e-6
    assert changed.any()  # the level is visible and its weight matters
    inside = np.zeros_like(changed)
    yy, xx = np.mgrid[0 : a.shape[0], 0 : a.shape[1]] + 0.5
    for x0, y0, x1, y1 in r["rects"]:
        inside |= (xx >= x0 - 1) & (xx <= x1 + 1) & (yy >= y0 - 1) & (yy <= y1 + 1)
    assert not (changed & ~inside).any(), "pixels changed outside the finest level"
    # The first (level 0 only) pass does not contain the finest level: identical.
    first = Path(final).stem + "_pass0.exr"
    np.testing.assert_array_equal(
        read_exr(str(tmp_path / "a" / first)), read_exr(str(tmp_path / "b" / first))
    )


FILES = (
    COMMON
    + """
scene, coll = setup(ARGS["path"])
status = bpy.ops.amr.render(output_dir=ARGS["tmp"] + "/out")
RESULT["status"] = sorted(status)
RESULT["levels"] = len(coll.amr.levels)
RESULT["name"] = coll.name.replace(".", "_")
RESULT["background"] = list(coll.amr.look.background)
img = bpy.data.images[coll.name]
RESULT["image"] = [list(img.size), img.is_float]
control = amrstitch.RenderControl()
def cancel_after_first(index, rendered):
    control.cancel()
render = mod("ops_render").render_to_files
render(scene, ARGS["tmp"] + "/cancel", control, cancel_after_first)
RESULT["cancelled"] = control.cancelled
"""
)


@pytest.mark.parametrize("blender", ["5.2", "4.5", "4.2"])
def test_background_render_writes_every_pass_and_cancel_leaves_no_partial(tmp_path, blender):
    r = run_in_blender(FILES, blender=blender, args={"tmp": str(tmp_path), "path": str(FRAME0)})
    assert r["status"] == ["FINISHED"]
    assert r["image"] == [[64, 48], True]
    name, out = r["name"], tmp_path / "out"
    passes = sorted(out.glob(f"{name}_pass*.exr"))
    assert len(passes) == r["levels"]  # top-down: one pass per level
    for exr in [*passes, out / f"{name}.exr"]:
        image = read_exr(str(exr))
        assert image.shape == (48, 64, 4)
        assert np.isfinite(image).all()
        assert image[..., 3].max() > 0.05 and image[..., 3].min() < image[..., 3].max()
        # The PNG preview is the EXR over the (dark, opaque) default background, in sRGB.
        inp = oiio.ImageInput.open(str(exr.with_suffix(".png")))
        assert (inp.spec().width, inp.spec().height, inp.spec().nchannels) == (64, 48, 4)
        png = inp.read_image("uint8").astype(int)
        inp.close()
        assert (png[..., 3] == 255).all()
        bg = np.array(r["background"], dtype=np.float32)
        linear = np.clip(image[..., :3] + (1.0 - image[..., 3:]) * bg, 0.0, 1.0)
        srgb = np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * linear ** (1 / 2.4) - 0.055)
        assert np.abs(png[..., :3] - np.round(255 * srgb)).max() <= 1
    np.testing.assert_array_equal(read_exr(str(passes[-1])), read_exr(str(out / f"{name}.exr")))
    # Cancelled after the first pass: that pass complete, nothing else, no partial file.
    assert r["cancelled"]
    left = sorted(p.name for p in (tmp_path / "cancel").iterdir())
    assert left == [f"{name}_pass0.exr", f"{name}_pass0.png"]
    assert read_exr(str(tmp_path / "cancel" / left[0])).shape == (48, 64, 4)
