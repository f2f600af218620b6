"""Render AMR over Scene: exact depth compositing with Blender's own objects (headless,
installed zip), checked against the independent reference integrator (tests/oracle.py)."""

import numpy as np
import OpenImageIO as oiio
import oracle
import pytest

import amrstitch

from addon_scene import SETUP
from blender_harness import run_in_blender

SCRIPT = (
    SETUP
    + """
from mathutils import Vector
scene.render.resolution_x, scene.render.resolution_y = 48, 36
scene.render.resolution_percentage = 100
scene.render.engine = "CYCLES"
scene.render.film_transparent = True
scene.cycles.samples = 2
scene.cycles.use_denoising = False
# A cube inside the blob, its emission pure green: the composite must show the volume in
# front of it and nothing of the volume behind it.
cube = green_cube(0.5, (1.0, 1.0, 1.0))
bpy.ops.object.camera_add(location=(1.3, -3.0, 1.8))
cam = bpy.context.object
cam.rotation_euler = (Vector((1.0, 1.0, 1.0)) - cam.location).to_track_quat("-Z", "Y").to_euler()
scene.camera = cam
scene.amr.output_dir = ARGS["tmp"] + "/out/"
before = (len(bpy.data.scenes), len(bpy.data.worlds), len(bpy.data.materials),
          scene.render.engine, scene.render.film_transparent, len(bpy.data.objects))
assert bpy.ops.amr.render_over_scene(engine="CYCLES") == {"FINISHED"}
after = (len(bpy.data.scenes), len(bpy.data.worlds), len(bpy.data.materials),
         scene.render.engine, scene.render.film_transparent, len(bpy.data.objects))
RESULT["unchanged"] = before == after
RESULT["before"], RESULT["after"] = before, after
# The pieces the test checks independently: the depth handed to the renderer, the
# camera in the data frame, the transfer function, the volume alone.
comp = mod("scene_composite")
job = mod("render_job")
snap = job.snapshot(scene)
folder = comp.composite_folder()
z = comp.scene_depth(scene, folder)
data_cam = amrstitch.Camera.from_matrices(snap.view, snap.projection, snap.width, snap.height)
depth = comp.ray_depth(scene, s.root.matrix_world if s.root else None, z, data_cam)
np.save(ARGS["tmp"] + "/depth.npy", depth)
alone = None
for p in job.passes(snap, None):
    alone = p.image
np.save(ARGS["tmp"] + "/alone.npy", alone)
np.save(ARGS["tmp"] + "/rgba.npy", snap.rgba)
RESULT["view"] = snap.view.tolist()
RESULT["projection"] = snap.projection.tolist()
RESULT["size"] = [snap.width, snap.height]
RESULT["tf"] = [snap.vmin, snap.vmax, snap.value_scale, snap.extra.get("tf_unit", 1.0)]
RESULT["spc"] = [snap.samples_per_cell, snap.mapping]
RESULT["data"] = coll["amr_path"]
import glob
RESULT["written"] = sorted(glob.glob(ARGS["tmp"] + "/out/*"))
"""
)


@pytest.fixture(scope="module")
def composite(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("composite")
    r = run_in_blender(SCRIPT, args={"tmp": str(tmp)}, timeout=400)
    exr = [p for p in r["written"] if p.endswith("_over_scene.exr")]
    assert len(exr) == 1, r["written"]
    image = oiio.ImageBuf(exr[0]).get_pixels(oiio.FLOAT)
    return (
        r,
        image,
        np.load(tmp / "depth.npy"),
        np.load(tmp / "alone.npy"),
        np.load(tmp / "rgba.npy"),
    )


def test_scene_and_blend_untouched(composite):
    r = composite[0]
    assert r["unchanged"], (r["before"], r["after"])


def _interior(mask: np.ndarray) -> np.ndarray:
    """Pixels whose 3x3 neighbourhood is all in `mask` (Cycles' antialiased edges, a
    pixel wide, are left out: depth is taken at pixel centres, colour over the pixel)."""
    h, w = mask.shape
    pad = np.pad(mask, 1)
    inner = np.ones_like(mask)
    for dy in range(3):
        for dx in range(3):
            inner &= pad[dy : dy + h, dx : dx + w]
    return inner


def test_no_geometry_means_the_volume_alone(composite):
    _, image, depth, alone, _ = composite
    empty = _interior(np.isinf(depth))
    assert empty.mean() > 0.5 and (~empty).sum() > 20
    # The scene is transparent there (film transparent, nothing hit): volume over nothing.
    np.testing.assert_allclose(image[empty], alone[empty], rtol=0, atol=1e-7)


def test_cube_hides_exactly_the_volume_behind_it(composite):
    r, image, depth, alone, rgba = composite
    w, h = r["size"]
    cam = amrstitch.Camera.from_matrices(np.array(r["view"]), np.array(r["projection"]), w, h)
    vmin, vmax, scale, unit = r["tf"]
    tf = amrstitch.TransferFunction(rgba, vmin, vmax, scale, unit)
    hier = amrstitch.load(r["data"])
    # Independent: integrate the interpolant only up to the depth, then the cube's green.
    ref = oracle.render(oracle.mesh_scene(hier), cam, tf, step=0.004, depth=depth)
    inner = _interior(np.isfinite(depth))
    assert inner.sum() >= 9
    front = ref.image[inner]
    expected = front + (1.0 - front[:, 3:4]) * np.array([0.0, 1.0, 0.0, 1.0])
    # Tolerance: the renderer's Riemann sums at samples_per_cell (4 by default) against
    # the reference at a fine step; the blob is smooth, so both errors are O(h^2) and
    # below 1e-3 here, plus the reference's own estimate.
    tol = 2e-3 + 3 * ref.error[inner].max()
    np.testing.assert_allclose(image[inner], expected, rtol=0, atol=tol)
    # The volume behind the cube is gone: less of it than in the volume alone.
    assert np.all(front[:, 3] < alone[inner][:, 3] - 0.05)
