"""The interactive render path: the core on a thread, the main thread never blocked.

The modal operator needs a window, which a headless Blender has not; it is a thin timer
loop around RenderWorker, which is driven here exactly as the timer drives it.
"""

from blender_harness import data_dir, run_in_blender

FRAME3 = data_dir() / "amrclaw" / "euler_3d_radial_r22" / "fort.q0003"

SCRIPT = """
import importlib, time
import numpy as np

def mod(name):
    return importlib.import_module(ADDON + ".addon." + name)

for obj in list(bpy.data.objects):
    bpy.data.objects.remove(obj)
scene = bpy.context.scene
scene.render.resolution_x, scene.render.resolution_y = 160, 120
scene.render.resolution_percentage = 100
bpy.ops.import_scene.amr_hierarchy(filepath=ARGS["path"])
coll = scene.amr.dataset
mod("framing").frame_camera(scene, coll)
mod("dataset").clear_cache()  # loading and the mesh build run on the worker too

def drive(cancel_after_first=False):
    worker = mod("worker").RenderWorker(mod("render_job").snapshot(scene)).start()
    shown, gaps, progress, pass_seconds = [], [], [], []
    last = time.perf_counter()
    while not worker.finished:
        for rendered in worker.poll():
            mod("ops_render").show_pass(coll.name, rendered.image)  # main thread only
            shown.append(rendered.image.copy())
            pass_seconds.append(rendered.stats["seconds"])
            if cancel_after_first:
                worker.cancel()
        progress.append(worker.progress)
        time.sleep(0.01)
        now = time.perf_counter()
        gaps.append(now - last)
        last = now
    img = bpy.data.images[coll.name]
    pixels = np.empty(len(img.pixels), dtype=np.float32)
    img.pixels.foreach_get(pixels)
    pixels = pixels.reshape(img.size[1], img.size[0], 4)[::-1]  # back to row 0 on top
    return {
        "passes": len(shown), "num_passes": worker.num_passes, "error": worker.error,
        "cancelled": worker.control.cancelled, "iterations": len(gaps),
        "max_gap": max(gaps), "total": sum(gaps),
        "longest_pass": max(pass_seconds, default=0.0),
        "progress_sorted": progress == sorted(progress), "progress_end": progress[-1],
        "image_is_last_pass": bool(np.array_equal(pixels, shown[-1])) if shown else None,
        "last_pass_alpha": float(shown[-1][..., 3].max()) if shown else 0.0,
    }

RESULT["full"] = drive()
RESULT["cancel"] = drive(cancel_after_first=True)
"""


def test_worker_renders_on_a_thread_and_main_thread_stays_live():
    r = run_in_blender(SCRIPT, args={"path": str(FRAME3)})
    full, cancel = r["full"], r["cancel"]
    assert full["error"] is None and not full["cancelled"]
    assert full["passes"] == full["num_passes"] == 3
    assert full["image_is_last_pass"] and full["last_pass_alpha"] > 0.05
    assert full["progress_sorted"] and full["progress_end"] == 1.0
    # The main loop kept running while the core loaded, built and rendered: many
    # iterations, none held up for more than a fraction of a second. A core holding the
    # GIL through a pass would stop the loop for that whole pass; so the bound is half
    # the longest pass (wall time, which a loaded machine stretches as it stretches the
    # loop's gaps), and never below 0.25 s: as sensitive as a fixed 0.25 s, without
    # flaking when other jobs share the cores.
    assert full["iterations"] >= 5
    assert full["max_gap"] < max(0.25, 0.5 * full["longest_pass"]), full
    # Cancelled after the first pass: no further pass shown, the image is that pass.
    assert cancel["error"] is None and cancel["cancelled"]
    assert 1 <= cancel["passes"] < cancel["num_passes"]
    assert cancel["image_is_last_pass"]
