"""The AMR Stitch render engine and time series in a bare headless Blender (installed zip).

One Blender process per Blender version runs the whole scenario (import a series, bind
it to the timeline, render an animation, a still, a region, over the world colour, pick
up a rewritten file, save, move and reopen the .blend); the checks run here on what it
wrote. `blender -b scene.blend -a` is bpy.ops.render.render(animation=True) on the
opened file, which is what the bpy module runs.
"""

import shutil
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest
from series_data import boxes_per_level, write_series

from blender_harness import data_dir, run_in_blender

CLAW = data_dir() / "amrclaw" / "euler_3d_radial_r22"
SIZE = (48, 36)

SCRIPT = """
import importlib, os, shutil, time
import numpy as np
import amrstitch

def mod(name):
    return importlib.import_module(ADDON + ".addon." + name)

tmp = ARGS["tmp"]
scene = bpy.context.scene
for obj in list(bpy.data.objects):
    bpy.data.objects.remove(obj)
scene.render.engine = "AMR_STITCH"
scene.render.resolution_x, scene.render.resolution_y = ARGS["size"]
scene.render.resolution_percentage = 100
scene.render.film_transparent = True
scene.frame_start, scene.frame_end = 1, 3
scene.frame_set(1)
engine_registered = lambda: bpy.types.RenderEngine.bl_rna_get_subclass_py("AMR_STITCH") is not None
RESULT["engine"] = engine_registered()

# --- import the series (picked by its middle step) and bind it to the timeline
t0 = time.perf_counter()
status = bpy.ops.import_scene.amr_hierarchy(filepath=ARGS["series"][1], sequence=True)
RESULT["import_seconds"] = time.perf_counter() - t0
coll = scene.amr.dataset
RESULT["import"] = sorted(status)
RESULT["steps"] = list(coll["amr_steps"])
RESULT["numbers"] = list(coll["amr_step_numbers"])
RESULT["times"] = list(coll["amr_step_times"])
level_objects = lambda: [item.collection.objects[0] for item in coll.amr.levels]
mod("framing").frame_camera(scene, coll, direction=(0.2, -1.0, 0.6), fill=0.9)
cam = scene.camera
objects_before = [o.name for o in level_objects()]
material_before = level_objects()[0].data.materials[0].name

# A keyframed camera: it slides along x from frame 1 to frame 3.
start = cam.location.copy()
cam.keyframe_insert("location", frame=1)
cam.location.x += 0.25
cam.keyframe_insert("location", frame=3)

edges, cams = {}, {}
loads = mod("dataset").cache().loads
for f in (0, 1, 2, 3, 4, 7):
    scene.frame_set(f)
    edges[f] = [len(o.data.edges) for o in level_objects()]
    cams[f] = list(cam.matrix_world.translation)
RESULT["edges"], RESULT["cams"] = edges, cams
RESULT["scrub_loads"] = mod("dataset").cache().loads - loads  # boxes from headers only
RESULT["objects_stay"] = [o.name for o in level_objects()][: len(objects_before)] == objects_before
RESULT["material_stays"] = level_objects()[0].data.materials[0].name == material_before
RESULT["levels_after"] = len(coll.amr.levels)
RESULT["handlers"] = [h.__name__ for h in bpy.app.handlers.frame_change_post]

# Mapped by simulation time (0.05 per frame from t = 0): frames 1..5 show steps
# 0, 0, 1, 1, 2 (t = 0, 0.05, 0.1, 0.15, 0.2); then back to one step per frame.
b = coll.amr_series
b.mapping, b.time_start, b.time_per_frame = "TIME", 0.0, 0.05
by_time = {}
for f in range(1, 6):
    scene.frame_set(f)
    by_time[f] = mod("series_steps").step_index(coll, f)
    by_time[f] = [by_time[f], len(level_objects()[1].data.edges)]
RESULT["by_time"] = by_time
RESULT["time_range"] = list(mod("series_steps").frame_range(coll))
b.mapping = "FRAMES"
RESULT["frame_range"] = list(mod("series_steps").frame_range(coll))
RESULT["siblings"] = [mod("series_steps").has_siblings(p) for p in (ARGS["claw"], ARGS["single"])]
RESULT["compat"] = [ "AMR_STITCH" in getattr(bpy.types, n).COMPAT_ENGINES
                    for n in ("RENDER_PT_format", "RENDER_PT_output", "RENDER_PT_color_management",
                              "DATA_PT_lens")]  # fmt: skip

# --- animation: frames 1-3 into numbered PNGs (Blender writes and colour-manages them)
scene.render.image_settings.file_format = "PNG"
scene.render.image_settings.color_mode = "RGBA"
scene.render.filepath = tmp + "/anim/frame_"
RESULT["anim"] = sorted(bpy.ops.render.render(animation=True))
RESULT["anim_files"] = sorted(os.listdir(tmp + "/anim"))
# The box meshes the frame changes replaced waited for the render's end, then went.
RESULT["orphans_after_anim"] = [m.name for m in bpy.data.meshes
                                if m.users == 0 and m.name.startswith(coll.name)]  # fmt: skip

# --- a still through the engine at frame 2 (camera between its keys) as a float EXR
def exr_settings():
    s = scene.render.image_settings
    s.file_format = "OPEN_EXR"
    s.color_depth = "32"
    s.color_mode = "RGBA"
    s.exr_codec = "ZIP"
    scene.view_settings.view_transform = "Standard"
exr_settings()

def still(name, frame=2):
    scene.frame_set(frame)
    scene.render.filepath = tmp + "/" + name
    return sorted(bpy.ops.render.render(write_still=True))

RESULT["still"] = still("still.exr")
coll.amr.check_watertight = True  # the engine reports the chain check
still("checked.exr")
coll.amr.check_watertight = False

# The engine's pass loop, driven as the engine drives it: every pass is shown with its
# stats for the status line; once test_break is true (Esc) nothing more is shown.
engine, worker_mod = mod("engine"), mod("worker")
def drive(cancel):
    snap = mod("render_job").snapshot(scene)
    worker = worker_mod.RenderWorker(snap).start()
    shown, stats = [], []
    def show(index, rendered):
        shown.append(rendered.image.copy())
        stats.append(engine.pass_stats(snap, index, rendered, worker.num_passes))
    count = engine.run_passes(worker, lambda: cancel and len(shown) > 0, show)
    return count, stats, worker.control.cancelled, shown[-1]
scene.frame_set(2)
RESULT["updates"], RESULT["stats"], _, _ = drive(False)
RESULT["cancel_updates"], _, RESULT["cancelled"], first = drive(True)
np.save(tmp + "/cancelled.npy", first)

# The same picture from the API alone: the camera from Blender's matrices, the step's
# file loaded afresh, the dataset's transfer function and knobs.
def reference(frame, path):
    scene.frame_set(frame)
    dg = bpy.context.evaluated_depsgraph_get()
    cam_eval = scene.camera.evaluated_get(dg)
    w, h = ARGS["size"]
    proj = cam_eval.calc_matrix_camera(dg, x=w, y=h, scale_x=1.0, scale_y=1.0)
    view = cam_eval.matrix_world.inverted() @ coll.amr.root.matrix_world
    camera = amrstitch.Camera.from_matrices(np.array(view), np.array(proj), w, h)
    snap = mod("render_job").snapshot(scene)
    s = coll.amr
    tf = amrstitch.TransferFunction(snap.rgba, s.value_min, s.value_max, s.value_scale.lower(),
                                    snap.extra.get("tf_unit", 1.0))
    h_ = amrstitch.load(path)
    out = amrstitch.render_image(
        amrstitch.Mesh(h_), camera, tf,
        level_opacity=[lv.opacity for lv in s.levels][: h_.num_levels],
        level_saturation=[lv.saturation for lv in s.levels][: h_.num_levels],
        samples_per_cell=s.samples_per_cell, mapping=s.mapping.lower(),
    )
    return out.image
np.save(tmp + "/ref_frame2.npy", reference(2, ARGS["series"][1]))

# Rendered shading in a 3D View looking through the camera: the same picture; a new
# setting restarts the render, an unchanged view keeps it.
viewport = mod("viewport")
view = viewport.ViewportRender()
def view_through_camera():
    dg = bpy.context.evaluated_depsgraph_get()
    cam_eval = scene.camera.evaluated_get(dg)
    w, h = ARGS["size"]
    proj = cam_eval.calc_matrix_camera(dg, x=w, y=h, scale_x=1.0, scale_y=1.0)
    return view.update(scene, dg, cam_eval.matrix_world.inverted(), proj, w, h)
scene.frame_set(2)
while view_through_camera():
    time.sleep(0.01)
np.save(tmp + "/viewport.npy", view.image)
first_worker = view.worker
view_through_camera()
RESULT["viewport_kept"] = view.worker is first_worker
coll.amr.density *= 2.0
view_through_camera()
RESULT["viewport_restarted"] = view.worker is not first_worker
coll.amr.density /= 2.0
view.stop()

# The operator renders the same pixels (one render path).
scene.frame_set(2)
RESULT["op"] = sorted(bpy.ops.amr.render(output_dir=tmp + "/op"))
RESULT["op_name"] = mod("cli").file_stem(coll.name) if hasattr(mod("cli"), "file_stem") else None

# A render region, cropped: the same rays as the full frame's pixels there.
scene.render.use_border, scene.render.use_crop_to_border = True, True
scene.render.border_min_x, scene.render.border_max_x = 0.25, 0.75
scene.render.border_min_y, scene.render.border_max_y = 0.2, 0.6
RESULT["border"] = still("border.exr")
RESULT["window"] = list(mod("engine").border_window(scene.render, *ARGS["size"]))
scene.render.use_border = False

# A resolution percentage: Blender's size (48 x 36 at 33 % is 15 x 11), in both paths.
scene.render.resolution_percentage = 33
RESULT["percent"] = still("percent.exr")
bpy.ops.amr.render(output_dir=tmp + "/op_percent")
scene.render.resolution_percentage = 100

# Film not transparent: the world colour behind the volume, alpha 1.
if scene.world is None:
    scene.world = bpy.data.worlds.new("World")
scene.world.color = (0.2, 0.3, 0.4)
scene.render.film_transparent = False
RESULT["opaque"] = still("opaque.exr")
scene.render.film_transparent = True

# --- a step rewritten on disk (the data of step 3 replaced by step 1's) is picked up
src, dst = ARGS["series"][0], ARGS["series"][2]
shutil.rmtree(dst)
shutil.copytree(src, dst)
later = time.time() + 10
for root, _, names in os.walk(dst):
    for n in names:
        os.utime(os.path.join(root, n), (later, later))
RESULT["rewritten"] = still("rewritten.exr", frame=3)
np.save(tmp + "/ref_rewritten.npy", reference(3, dst))
# `blender -c amr_render --frame 3` on the open scene: the engine's pixels again.
scene.frame_set(1)
RESULT["cli"] = mod("cli").amr_render(["--out", tmp + "/cli", "--frame", "3"])
scene.frame_set(3)
RESULT["edges_rewritten_before_reload"] = [len(o.data.edges) for o in level_objects()]
RESULT["reload"] = sorted(bpy.ops.amr.reload())
RESULT["edges_rewritten"] = [len(o.data.edges) for o in level_objects()]

# --- save next to the data, move the folder, reopen, render
scene.frame_set(2)
bpy.ops.wm.save_as_mainfile(filepath=ARGS["project"] + "/scene.blend")
RESULT["stored"] = [list(c["amr_steps"]) + [c["amr_path"]] for c in bpy.data.collections
                    if c.amr.is_dataset]
bpy.ops.wm.read_homefile(use_empty=True)
os.rename(ARGS["project"], ARGS["moved"])
bpy.ops.wm.open_mainfile(filepath=ARGS["moved"] + "/scene.blend")
scene = bpy.context.scene
coll = scene.amr.dataset
exr_settings()
RESULT["moved_error"] = coll.amr_series.error
RESULT["moved"] = still("moved.exr")

# The .blend alone moved elsewhere: it finds the data where it was when saved.
bpy.ops.wm.save_as_mainfile(filepath=ARGS["moved"] + "/scene.blend")
os.makedirs(tmp + "/alone")
shutil.copy(ARGS["moved"] + "/scene.blend", tmp + "/alone/scene.blend")
bpy.ops.wm.open_mainfile(filepath=tmp + "/alone/scene.blend")
scene = bpy.context.scene
exr_settings()
RESULT["alone_error"] = scene.amr.dataset.amr_series.error
RESULT["alone"] = still("alone.exr")

# Data gone: the render says which path is missing and how to fix it.
shutil.rmtree(ARGS["moved"] + "/data/plt00001")
bpy.ops.wm.open_mainfile(filepath=ARGS["moved"] + "/scene.blend")
scene = bpy.context.scene
RESULT["missing_panel"] = scene.amr.dataset.amr_series.error
exr_settings()
try:
    RESULT["missing"] = still("missing.exr")
except RuntimeError as exc:
    RESULT["missing"] = str(exc)
try:
    bpy.ops.amr.render(output_dir=tmp + "/op_missing")
    RESULT["missing_op"] = None
except RuntimeError as exc:
    RESULT["missing_op"] = str(exc)

# --- AMRClaw frames as a series: fort.q0000 and fort.q0003 (with their fort.t)
bpy.ops.wm.read_homefile(use_empty=True)
scene = bpy.context.scene
scene.frame_set(1)
bpy.ops.import_scene.amr_hierarchy(filepath=ARGS["claw"], sequence=True)
coll = scene.amr.dataset
claw = {}
for f in (1, 2, 3):
    scene.frame_set(f)
    claw[f] = [len(item.collection.objects[0].data.edges) for item in coll.amr.levels]
RESULT["claw_edges"] = claw
RESULT["claw_steps"] = [os.path.basename(p) for p in coll["amr_steps"]]
# A field the files lack fails on the worker thread: an error, no file written.
scene.render.engine = "AMR_STITCH"
scene.render.resolution_x, scene.render.resolution_y = ARGS["size"]
mod("framing").frame_camera(scene, coll)
exr_settings()
coll.amr.field = "no_such_field"
try:
    RESULT["bad_field"] = still("bad_field.exr", frame=1)
except RuntimeError as exc:
    RESULT["bad_field"] = str(exc)

# --- greyed-out entries say why
bpy.ops.wm.read_homefile(use_empty=True)
try:
    bpy.ops.amr.render()
    RESULT["poll_message"] = None
except RuntimeError as exc:
    RESULT["poll_message"] = str(exc)

ops_render = mod("ops_render")
RESULT["blocked"] = [ops_render.render_blocked(bpy.context.scene, True),
                     ops_render.render_blocked(None, False)]  # fmt: skip
RESULT["modal_cancel"] = callable(getattr(ops_render.AMR_OT_render, "cancel", None))

# --- 100 steps import from headers only
t0 = time.perf_counter()
bpy.ops.import_scene.amr_hierarchy(filepath=ARGS["hundred"], sequence=True)
RESULT["hundred_seconds"] = time.perf_counter() - t0
RESULT["hundred_steps"] = len(bpy.context.scene.amr.dataset["amr_steps"])
RESULT["hundred_times"] = list(bpy.context.scene.amr.dataset["amr_step_times"])[:3]

# --- preferences, file handler, clean unregister
prefs = bpy.context.preferences.addons[ADDON].preferences
RESULT["cache_mib"] = prefs.cache_mib
prefs.cache_mib = 77
RESULT["cache_limit"] = mod("dataset").cache().max_bytes
RESULT["fh"] = bpy.types.AMR_FH_hierarchy.bl_file_extensions
H = bpy.app.handlers
ours = lambda: [h.__name__ for h in H.frame_change_post + H.save_pre + H.load_post
                + H.render_init + H.render_complete + H.render_cancel
                if h.__module__.startswith(ADDON)]  # fmt: skip
RESULT["handlers_before_off"] = ours()
bpy.ops.preferences.addon_disable(module=ADDON)
RESULT["handlers_off"] = ours()
RESULT["engine_off"] = engine_registered()
RESULT["enable"] = sorted(bpy.ops.preferences.addon_enable(module=ADDON))
RESULT["enabled"] = ADDON in bpy.context.preferences.addons
RESULT["handlers_on"] = ours()
"""


def read(path: Path, kind: str = "float") -> np.ndarray:
    inp = oiio.ImageInput.open(str(path))
    assert inp is not None, oiio.geterror()
    pixels = np.asarray(inp.read_image(kind))
    inp.close()
    return pixels


@pytest.mark.parametrize("blender", ["5.2", "4.5", "4.2"])
def test_engine_renders_series_animation_still_and_moved_blend(tmp_path, blender):
    project = tmp_path / "project"
    paths = write_series(project / "data")
    expected = [boxes_per_level(p) for p in paths]  # [1, 1], [1, 2], [1, 1, 1]
    hundred = tmp_path / "hundred"
    write_series(hundred, steps=1)
    first = hundred / "plt00000"
    for n in range(1, 100):  # copies of one small step: 100 headers to list and read
        shutil.copytree(first, hundred / f"plt{n:05d}")
    args = {
        "tmp": str(tmp_path),
        "size": SIZE,
        "series": [str(p) for p in paths],
        "project": str(project),
        "moved": str(tmp_path / "moved"),
        "claw": str(CLAW / "fort.q0003"),
        "hundred": str(hundred / "plt00042"),
        "single": str(data_dir() / "amrex" / "plt_eb_3d"),
    }
    r = run_in_blender(SCRIPT, blender=blender, args=args, timeout=600)
    assert r["engine"]

    # The series: three steps in order, bound one per frame from frame 1.
    assert r["import"] == ["FINISHED"]
    assert [Path(p).name for p in r["steps"]] == ["plt00000", "plt00001", "plt00002"]
    assert r["numbers"] == [0, 1, 2] and r["times"] == pytest.approx([0.0, 0.1, 0.2])
    by_frame = {0: 0, 1: 0, 2: 1, 3: 2, 4: 2, 7: 2}  # the ends hold the first/last step
    for frame, step in by_frame.items():
        counts = expected[step] + [0] * (3 - len(expected[step]))
        got = r["edges"][str(frame)]
        assert got[: len(counts)] == [12 * n for n in counts][: len(got)], (frame, got)
    assert r["objects_stay"] and r["material_stays"] and r["levels_after"] == 3
    assert r["scrub_loads"] == 0
    assert r["handlers"].count("frame_change_post") == 1
    by_time = {int(k): v for k, v in r["by_time"].items()}
    assert [by_time[f][0] for f in range(1, 6)] == [0, 0, 1, 1, 2]
    assert [by_time[f][1] for f in range(1, 6)] == [12 * expected[s][1] for s in (0, 0, 1, 1, 2)]
    assert r["time_range"] == [1, 5] and r["frame_range"] == [1, 3]
    assert r["siblings"] == [True, False] and all(r["compat"])
    cams = {int(k): v for k, v in r["cams"].items()}
    assert cams[1] != cams[2] != cams[3] and cams[3] == cams[7]

    # The animation: numbered files, all different, none blank.
    assert r["anim"] == ["FINISHED"]
    assert r["anim_files"] == ["frame_0001.png", "frame_0002.png", "frame_0003.png"]
    # Removing them during the render crashed bpy 4.2 at the second frame.
    assert r["orphans_after_anim"] == []
    frames = [read(tmp_path / "anim" / n, "uint8") for n in r["anim_files"]]
    for a in frames:
        assert a.shape == (SIZE[1], SIZE[0], 4) and a[..., 3].max() > 20
    for i in range(3):
        for j in range(i):
            assert np.abs(frames[i].astype(int) - frames[j]).max() > 10, (i, j)

    # The still equals the API's render with Camera.from_matrices (float EXR, linear).
    assert r["still"] == ["FINISHED"]
    still = read(tmp_path / "still.exr")
    ref = np.load(tmp_path / "ref_frame2.npy")
    assert still.shape == ref.shape and ref[..., 3].max() > 0.05
    np.testing.assert_allclose(still, ref, rtol=0, atol=1e-6)
    assert "watertight, unchained pixels per pass: 0, 0" in r["_stdout"]
    assert "no_such_field" in r["bad_field"] and not (tmp_path / "bad_field.exr").exists()
    np.testing.assert_array_equal(read(tmp_path / "checked.exr"), still)
    # ... and so do the viewport's render and the operator's final image (same code).
    np.testing.assert_allclose(np.load(tmp_path / "viewport.npy"), still, rtol=0, atol=1e-6)
    assert r["viewport_kept"] and r["viewport_restarted"]
    op = sorted(p for p in (tmp_path / "op").glob("*.exr") if "_pass" not in p.name)
    np.testing.assert_allclose(read(op[0]), still, rtol=0, atol=1e-6)
    # Every pass reached the result, with its stats in the status line.
    assert r["updates"] == 2  # step 2 of 3 has two levels: two passes
    assert any("Pass 2/2: levels 0-1" in s and "cells projected" in s for s in r["stats"])
    assert any("Step 2/3" in s for s in r["stats"])

    # A render region: the same pixels as the full frame there (y from the bottom).
    x0, y0, w, h = r["window"]
    border = read(tmp_path / "border.exr")
    assert border.shape == (h, w, 4)
    rows = slice(SIZE[1] - y0 - h, SIZE[1] - y0)
    np.testing.assert_allclose(border, still[rows, x0 : x0 + w], rtol=0, atol=2e-5)

    assert r["percent"] == ["FINISHED"] and read(tmp_path / "percent.exr").shape == (11, 15, 4)
    op_percent = [p for p in (tmp_path / "op_percent").glob("*.exr") if "_pass" not in p.name]
    np.testing.assert_allclose(read(op_percent[0]), read(tmp_path / "percent.exr"), atol=1e-6)

    # Film not transparent: over the world colour.
    opaque = read(tmp_path / "opaque.exr")
    bg = np.array([0.2, 0.3, 0.4])
    np.testing.assert_allclose(opaque[..., 3], 1.0, atol=1e-6)
    over = still[..., :3] + (1.0 - still[..., 3:]) * bg
    np.testing.assert_allclose(opaque[..., :3], over, rtol=0, atol=1e-5)

    # Esc after the first pass: nothing more shown, the core told to stop.
    assert r["cancel_updates"] == 1 and r["cancelled"]
    cancelled = np.load(tmp_path / "cancelled.npy")
    assert cancelled[..., 3].max() > 0 and np.abs(cancelled - still).max() > 1e-3

    # The rewritten step: the new data is rendered, the boxes follow after Reload too.
    np.testing.assert_allclose(
        read(tmp_path / "rewritten.exr"), np.load(tmp_path / "ref_rewritten.npy"), atol=1e-6
    )
    assert r["cli"] == 0
    cli = sorted(p for p in (tmp_path / "cli").glob("*.exr") if "_pass" not in p.name)
    np.testing.assert_allclose(read(cli[0]), read(tmp_path / "rewritten.exr"), rtol=0, atol=1e-6)
    assert r["reload"] == ["FINISHED"]
    assert r["edges_rewritten"][:2] == [12, 12] and r["edges_rewritten"][2] == 0

    # Saved next to its data: stored blend-relative; moved, it still renders.
    for paths_stored in r["stored"]:
        assert all(p.startswith("//data/") for p in paths_stored), paths_stored
    assert r["moved_error"] == "" and r["moved"] == ["FINISHED"]
    np.testing.assert_allclose(read(tmp_path / "moved.exr"), still, rtol=0, atol=1e-6)
    assert r["alone_error"] == "" and r["alone"] == ["FINISHED"]
    np.testing.assert_allclose(read(tmp_path / "alone.exr"), still, rtol=0, atol=1e-6)
    missing = str(tmp_path / "moved" / "data" / "plt00001")
    assert missing in r["missing_panel"] and "Relocate" in r["missing_panel"]
    assert missing in r["missing_op"] and "Relocate" in r["missing_op"]
    # F12 on missing data: the error (path and fix) and no file with a blank picture.
    assert missing in r["missing"] and "Relocate" in r["missing"]
    assert not (tmp_path / "missing.exr").exists()

    # AMRClaw: fort.q0003 finds fort.q0000; frame 1 shows q0000's boxes, frame 2+ q0003's.
    assert r["claw_steps"] == ["fort.q0000", "fort.q0003"]
    assert r["claw_edges"]["1"] == [12, 36, 72] and r["claw_edges"]["2"] == [12, 96, 1404]
    assert r["claw_edges"]["3"] == r["claw_edges"]["2"]

    assert "No AMR dataset" in r["poll_message"]
    assert r["blocked"] == ["An AMR render is running (Esc cancels it)", "No scene"]
    assert r["modal_cancel"]  # Blender calls it when it drops the modal render
    assert r["hundred_steps"] == 100 and r["hundred_seconds"] < 1.0, r["hundred_seconds"]
    assert r["cache_mib"] >= 64 and r["cache_limit"] == 77 << 20
    extensions = r["fh"].split(";")
    assert extensions[0] == ".npz" and extensions[1:] == [f".q{n:04d}" for n in range(72)]
    assert sorted(r["handlers_before_off"]) == [
        "frame_change_post", "load_post", "render_done", "render_done", "render_init", "save_pre"
    ]  # fmt: skip
    assert r["handlers_off"] == [] and not r["engine_off"]
    assert r["enable"] == ["FINISHED"] and r["enabled"]
    assert sorted(r["handlers_on"]) == sorted(r["handlers_before_off"])
    print(f"Blender {blender}: import of a 100-step series {r['hundred_seconds']:.3f} s")
