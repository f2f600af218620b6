"""Send to Volume (OpenVDB) in a bare Blender with the installed extension zip, and a
Cycles render of the result beside ordinary objects (headless)."""

import numpy as np
import pytest

from addon_scene import SETUP
from blender_harness import run_in_blender

VALUES = (
    SETUP
    + """
status = bpy.ops.amr.to_volume(folder=ARGS["tmp"] + "/vdb/", voxel_size=ARGS["voxel"])
assert status == {"FINISHED"}, status
vol_obj = bpy.data.objects[coll.name + " Volume"]
vdb = volume_export.blender_openvdb()
path = bpy.path.abspath(vol_obj.data.filepath)
grids = {g.name: g for g in vdb.readAll(path)[0]}
grid = grids["value"]
(lo, hi) = grid.evalActiveVoxelBoundingBox()
shape = tuple(b - a + 1 for a, b in zip(lo, hi))
dense = np.zeros(shape, np.float32)
grid.copyToArray(dense, ijk=lo)
active = np.zeros(shape, bool)
acc = grid.getConstAccessor()
idx = np.argwhere(np.ones(shape, bool))
step = max(1, len(idx) // 20000)  # every voxel of a small grid, a subset otherwise
idx = idx[::step]
for i, j, k in idx:
    active[i, j, k] = acc.isValueOn((int(i + lo[0]), int(j + lo[1]), int(k + lo[2])))
sel = idx[active[idx[:, 0], idx[:, 1], idx[:, 2]]]
world = np.array([grid.transform.indexToWorld(tuple(int(v) for v in c + np.array(lo)))
                  for c in sel])
h = mod("dataset").hierarchy(coll["amr_path"])
mesh = amrstitch.Mesh(h)
truth = mesh.sample(world)
stored = dense[sel[:, 0], sel[:, 1], sel[:, 2]]
finite = np.isfinite(truth)
RESULT["active"] = int(grid.activeVoxelCount())
RESULT["checked"] = int(finite.sum())
RESULT["max_err"] = float(np.max(np.abs(stored[finite] - truth[finite])))
RESULT["range"] = float(np.nanmax(truth) - np.nanmin(truth))
RESULT["voxel_size"] = float(grid.transform.voxelSize()[0])
# Inactive voxels are invisible under the transfer function.
off = idx[~active[idx[:, 0], idx[:, 1], idx[:, 2]]]
if len(off):
    pts = np.array([grid.transform.indexToWorld(tuple(int(v) for v in c + np.array(lo)))
                    for c in off[:: max(1, len(off) // 3000)]])
    v = mesh.sample(pts)
    RESULT["inactive_max_value"] = float(np.nanmax(v)) if np.isfinite(v).any() else -1.0
else:
    RESULT["inactive_max_value"] = -1.0
RESULT["grids"] = sorted(grids)
RESULT["parent"] = vol_obj.parent.name if vol_obj.parent else None
RESULT["root"] = s.root.name if s.root else None
"""
)


# Not 4.2: the pip bpy 4.2 wheel has no OpenVDB module (the test below).
@pytest.mark.parametrize("blender", ["5.2", "4.5"])
def test_exported_grid_holds_the_interpolant(tmp_path, blender):
    r = run_in_blender(VALUES, blender=blender, args={"tmp": str(tmp_path), "voxel": 0.0})
    assert r["grids"] == ["level", "value"]
    assert r["checked"] > 1000
    # float32 storage: the stated tolerance is 1e-6 of the value range.
    assert r["max_err"] <= 1e-6 * r["range"], r
    # The default voxel is the finest dx (0.0625); the grid follows the dataset's root.
    assert r["voxel_size"] == pytest.approx(0.0625)
    assert r["parent"] == r["root"]
    # Everything left out is below the transfer function's visible range (0.2), up to
    # the one-voxel margin kept around visible voxels.
    assert r["inactive_max_value"] < 0.2


NO_VDB = (
    SETUP
    + """
import os
try:
    status = bpy.ops.amr.to_volume(folder=ARGS["tmp"] + "/vdb/")
except RuntimeError as exc:  # an operator's error report raises in a script
    status, RESULT["error"] = {"ERROR"}, str(exc)
RESULT["status"] = sorted(status)
RESULT["files"] = sorted(os.listdir(ARGS["tmp"]))
RESULT["volumes"] = [o.name for o in bpy.data.objects if o.type == "VOLUME"]
"""
)


def test_send_to_volume_without_an_openvdb_module_says_so(tmp_path):
    """The pip bpy 4.2 wheel ships no OpenVDB Python module (Blender 4.2's own download
    does, as pyopenvdb): the operator names what is missing, writes nothing, adds no
    object and Blender keeps running."""
    r = run_in_blender(NO_VDB, blender="4.2", args={"tmp": str(tmp_path)})
    assert r["status"] == ["ERROR"]
    assert "no OpenVDB Python module (openvdb or pyopenvdb)" in r["error"], r["error"]
    assert "vdb" not in r["files"] and r["volumes"] == []


CYCLES = (
    SETUP
    + """
from mathutils import Vector
from bpy_extras.object_utils import world_to_camera_view
assert bpy.ops.amr.to_volume(folder=ARGS["tmp"] + "/vdb/", voxel_size=0.125) == {"FINISHED"}
vol_obj = bpy.data.objects[coll.name + " Volume"]
# Floor under the data, a sun from above, a cube in front of the blob's centre.
bpy.ops.mesh.primitive_plane_add(size=40.0, location=(1.0, 1.0, -0.05))
floor = bpy.context.object
floor.data.materials.append(bpy.data.materials.new("floor"))
bpy.ops.object.light_add(type="SUN", location=(1.0, 1.0, 8.0))
bpy.context.object.data.energy = 3.0
cube = green_cube(0.3, (1.0, -0.2, 1.0))
bpy.ops.object.camera_add(location=(1.0, -4.0, 1.6))
cam = bpy.context.object
direction = Vector((1.0, 1.0, 1.0)) - cam.location
cam.rotation_euler = direction.to_track_quat("-Z", "Y").to_euler()
scene.camera = cam
scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.samples = 8
scene.cycles.use_denoising = False
scene.render.resolution_x, scene.render.resolution_y = 64, 48
scene.render.resolution_percentage = 100
scene.render.image_settings.file_format = "OPEN_EXR"
scene.view_settings.view_transform = "Standard"
scene.world = scene.world or bpy.data.worlds.new("World")
scene.world.use_nodes = True
scene.world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
for obj in list(coll.all_objects):
    if obj.type == "MESH":
        obj.hide_render = True  # the wireframe boxes

def render(path):
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    return path

def pixel(p):
    v = world_to_camera_view(scene, cam, Vector(p))
    return [v.x * 64, (1.0 - v.y) * 48]

RESULT["with_cube"] = render(ARGS["tmp"] + "/with_cube.exr")
cube.hide_render = True
RESULT["no_cube"] = render(ARGS["tmp"] + "/no_cube.exr")
vol_obj.hide_render = True
RESULT["no_volume"] = render(ARGS["tmp"] + "/no_volume.exr")
RESULT["cube_px"] = pixel(cube.location)
RESULT["floor_under_px"] = pixel((1.0, 1.0, -0.05))
RESULT["floor_far_px"] = pixel((2.2, 1.0, -0.05))
"""
)


def _read(path):
    import OpenImageIO as oiio

    return oiio.ImageBuf(path).get_pixels(oiio.FLOAT)


def test_cycles_renders_the_volume_with_scene_objects(tmp_path):
    r = run_in_blender(CYCLES, args={"tmp": str(tmp_path)}, timeout=400)
    with_cube, no_cube, no_volume = (_read(r[k]) for k in ("with_cube", "no_cube", "no_volume"))
    cx, cy = (int(v) for v in r["cube_px"])
    # The volume is there: the blob glows where the scene without it is dark.
    glow = no_cube[..., :3].sum(-1) - no_volume[..., :3].sum(-1)
    assert (glow > 0.05).mean() > 0.05
    # The cube is in front of the blob: its pixels are its own green, not the blob's.
    patch = with_cube[cy - 1 : cy + 2, cx - 1 : cx + 2, :3].reshape(-1, 3)
    assert np.all(patch[:, 1] > 0.9) and np.all(patch[:, 0] < 0.05), patch
    behind = no_cube[cy - 1 : cy + 2, cx - 1 : cx + 2, :3].reshape(-1, 3)
    assert np.all(behind[:, 0] > 0.1), behind  # the blob's orange without the cube
    # The blob shadows the floor under it.
    ux, uy = (int(v) for v in r["floor_under_px"])
    fx, fy = (int(v) for v in r["floor_far_px"])
    assert no_cube[uy, ux, :3].sum() < 0.9 * no_volume[uy, ux, :3].sum()
    assert no_cube[fy, fx, :3].sum() == pytest.approx(no_volume[fy, fx, :3].sum(), rel=0.2)


SEQUENCE = """
import os
import numpy as np
from amrstitch import volume_export
for obj in list(bpy.data.objects):
    bpy.data.objects.remove(obj)
scene = bpy.context.scene
first = ARGS["steps"][0]
assert bpy.ops.import_scene.amr_hierarchy(filepath=first, sequence=True) == {"FINISHED"}
coll = scene.amr.dataset
coll.amr_series.frames_per_step = 2  # frames 1-2 step 0, 3-4 step 1, 5-6 step 2
assert bpy.ops.amr.to_volume(folder=ARGS["tmp"] + "/vdb/") == {"FINISHED"}
vol = bpy.data.objects[coll.name + " Volume"].data
RESULT["is_sequence"] = vol.is_sequence
RESULT["frames"] = [vol.frame_start, vol.frame_duration, vol.sequence_mode]
RESULT["files"] = sorted(os.listdir(ARGS["tmp"] + "/vdb"))
vdb = volume_export.blender_openvdb()
centres = {}
for name in RESULT["files"]:
    grid = {g.name: g for g in vdb.readAll(os.path.join(ARGS["tmp"], "vdb", name))[0]}["value"]
    lo, hi = grid.evalActiveVoxelBoundingBox()
    dense = np.zeros([b - a + 1 for a, b in zip(lo, hi)], np.float32)
    grid.copyToArray(dense, ijk=lo)
    peak = np.unravel_index(np.argmax(dense), dense.shape)
    ijk = tuple(int(p + a) for p, a in zip(peak, lo))
    centres[name] = [float(grid.transform.indexToWorld(ijk)[0])]
RESULT["centres"] = centres  # x of each step's densest voxel
RESULT["inodes"] = {n: os.stat(os.path.join(ARGS["tmp"], "vdb", n)).st_ino for n in RESULT["files"]}
"""


def test_series_exports_a_vdb_sequence(tmp_path):
    from series_data import write_series

    steps = write_series(tmp_path / "series")
    r = run_in_blender(SEQUENCE, args={"tmp": str(tmp_path), "steps": [str(p) for p in steps]})
    assert r["is_sequence"] and r["frames"] == [1, 6, "EXTEND"]
    stem = "plt00000"
    per_frame = [f"{stem}_{f:04d}.vdb" for f in range(1, 7)]
    per_step = [f"{stem}_step{s:04d}.vdb" for s in range(3)]
    assert sorted(per_frame + per_step) == r["files"]
    ino = r["inodes"]
    # Frames of one step share its file; the blob (centre x = 0.35, 0.5, 0.65) moves.
    for frame, step in zip(range(1, 7), (0, 0, 1, 1, 2, 2), strict=True):
        assert ino[per_frame[frame - 1]] == ino[per_step[step]]
    xs = [r["centres"][name][0] for name in per_step]
    assert xs == pytest.approx([0.35, 0.5, 0.65], abs=0.04)
