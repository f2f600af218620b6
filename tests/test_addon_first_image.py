"""A good first image with defaults only: import into the startup scene, render.

For every shared dataset: the startup scene (its camera, cube and light), File > Import
with no option, a render at 480x270 (the startup 1920x1080 at 25 %): at least 20 % of
the pixels have alpha >= 0.05, at most 90 % have alpha >= 0.95, and every corner of the
domain projects inside the frame (Blender's own world_to_camera_view). The same holds
for `python -m amrstitch render DATA --out DIR` and `blender -c amr_render DATA --out
DIR` with no other option.
"""

import subprocess
import sys
import zipfile

import numpy as np
import OpenImageIO as oiio
import pytest

from blender_harness import ROOT, data_dir, run_in_blender

DATA = data_dir()
DATASETS = {
    "frame3": DATA / "amrclaw" / "euler_3d_radial_r22" / "fort.q0003",
    "frame0": DATA / "amrclaw" / "euler_3d_radial_r22" / "fort.q0000",
    "plt2_F": DATA / "amrex" / "plt2_F",
    "plt_eb_3d": DATA / "amrex" / "plt_eb_3d",
}


def read_exr(path: str) -> np.ndarray:
    inp = oiio.ImageInput.open(str(path))
    assert inp is not None, oiio.geterror()
    pixels = np.asarray(inp.read_image("float"), dtype=np.float32)
    inp.close()
    return pixels


def check_coverage(image: np.ndarray, what: str) -> dict:
    alpha = image[..., 3]
    some, solid = float((alpha >= 0.05).mean()), float((alpha >= 0.95).mean())
    assert some >= 0.20, f"{what}: only {100 * some:.1f} % of pixels have alpha >= 0.05"
    assert solid <= 0.90, f"{what}: {100 * solid:.1f} % of pixels have alpha >= 0.95"
    return {"some": some, "solid": solid}


STARTUP = """
import importlib, os
import numpy as np
from bpy_extras.object_utils import world_to_camera_view
from mathutils import Vector
framing = importlib.import_module(ADDON + ".addon.framing")
ops_render = importlib.import_module(ADDON + ".addon.ops_render")
out = {}
for name, path in ARGS["datasets"].items():
    bpy.ops.wm.read_homefile(use_factory_startup=True)  # the startup scene, add-on kept
    scene = bpy.context.scene
    startup = (tuple(scene.camera.location), scene.render.resolution_x, scene.render.resolution_y)
    scene.render.resolution_percentage = 25  # 1920x1080 -> 480x270
    status = bpy.ops.import_scene.amr_hierarchy(filepath=path)
    coll = scene.amr.dataset
    s = coll.amr
    bpy.context.view_layer.update()
    corners = framing.dataset_corners(coll)
    views = [tuple(world_to_camera_view(scene, scene.camera, Vector(c))) for c in corners]
    selected = sorted(o.name for o in bpy.context.selected_objects)
    active = bpy.context.view_layer.objects.active
    before = (s.range_auto, s.scale_auto)
    files = ops_render.render_to_files(scene, ARGS["tmp"] + "/" + name)
    out[name] = {
        "status": sorted(status), "field": s.field, "views": views,
        "startup": startup, "moved": tuple(scene.camera.location) != startup[0],
        "resolution": [scene.render.resolution_x, scene.render.resolution_y],
        "selected": selected, "active": active.name if active else None, "root": s.root.name,
        "expected_selected": sorted([s.root.name] + [lv.collection.objects[0].name
                                                     for lv in s.levels]),
        "auto_before": before, "auto_after": (s.range_auto, s.scale_auto),
        "range": [s.value_min, s.value_max], "scale": s.value_scale,
        "final": [f for f in files if f.endswith(".exr") and "_pass" not in os.path.basename(f)],
        "frames": framing.camera_frames(scene, coll),
    }
RESULT["out"] = out
"""


def test_startup_scene_import_and_render_defaults(tmp_path):
    args = {"tmp": str(tmp_path), "datasets": {k: str(v) for k, v in DATASETS.items()}}
    r = run_in_blender(STARTUP, args=args, timeout=600)
    numbers = {}
    for name, d in r["out"].items():
        assert d["status"] == ["FINISHED"], name
        assert d["resolution"] == [1920, 1080]  # render resolution left alone
        assert d["field"] == "density", name  # density-like names first (not x_velocity)
        views = np.array(d["views"])
        assert (views[:, :2] > 0).all() and (views[:, :2] < 1).all(), (name, views)
        assert (views[:, 2] > 0).all()
        assert d["frames"] and d["moved"], name  # the startup camera was re-aimed
        assert d["selected"] == d["expected_selected"] and d["active"] == d["root"], name
        assert d["auto_before"] == [True, True] and d["auto_after"] == [False, False]
        assert d["range"][0] < d["range"][1]
        image = read_exr(d["final"][0])
        assert image.shape == (270, 480, 4)
        numbers[name] = check_coverage(image, name)
    print("coverage (alpha >= 0.05, alpha >= 0.95):", numbers)


# The registered `blender -c amr_render` handler, called as Blender calls it.
BLENDER_CLI = """
import importlib
cli = importlib.import_module(ADDON + ".addon.cli")
rc = {}
for name, path in ARGS["datasets"].items():
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    bpy.context.scene.render.resolution_percentage = 25
    rc[name] = cli.amr_render([path, "--out", ARGS["tmp"] + "/" + name])
RESULT["rc"] = rc
"""


def _final(folder) -> np.ndarray:
    found = [p for p in folder.glob("*.exr") if "_pass" not in p.name]
    assert len(found) == 1, found
    return read_exr(found[0])


def test_blender_cli_defaults_only(tmp_path):
    args = {"tmp": str(tmp_path), "datasets": {k: str(v) for k, v in DATASETS.items()}}
    r = run_in_blender(BLENDER_CLI, args=args, timeout=600)
    numbers = {}
    for name in DATASETS:
        assert r["rc"][name] == 0, r["_stdout"][-2000:]
        image = _final(tmp_path / name)
        assert image.shape == (270, 480, 4)
        numbers[name] = check_coverage(image, f"blender -c amr_render {name}")
    print("blender -c amr_render coverage:", numbers)


def test_python_cli_defaults_only(tmp_path):
    py = f"cp{sys.version_info[0]}{sys.version_info[1]}"  # this machine's wheel, not a cross one
    wheel = next((ROOT / "dist" / "wheels").glob(f"amrstitch-*-{py}-*linux*_x86_64.whl"))
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)  # the built wheel, not a dev build
    for name, path in DATASETS.items():
        out = tmp_path / name
        proc = subprocess.run(
            [sys.executable, "-m", "amrstitch", "render", str(path), "--out", str(out)],
            env={"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin"},
            capture_output=True, text=True, timeout=300,
        )  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        assert "field density" in proc.stdout
        numbers = check_coverage(_final(out), f"python -m amrstitch render {name}")
        print(f"python -m amrstitch render {name} coverage:", numbers)
        # The PNG preview is opaque over the dark default background.
        inp = oiio.ImageInput.open(str([p for p in out.glob("*.png") if "_pass" not in p.name][0]))
        png = np.asarray(inp.read_image("uint8"))
        inp.close()
        assert (png[..., 3] == 255).all() and png[0, 0, :3].max() < 40


@pytest.mark.parametrize("blender", ["5.2"])
def test_field_change_resets_range_and_explicit_range_is_kept(tmp_path, blender):
    script = """
import importlib, amrstitch
job = importlib.import_module(ADDON + ".addon.render_job")
defaults = importlib.import_module("amrstitch.defaults")
bpy.ops.import_scene.amr_hierarchy(filepath=ARGS["path"])
scene = bpy.context.scene
s = scene.amr.dataset.amr
job.snapshot(scene)  # a render settles the automatic range
RESULT["first"] = [s.field, s.value_min, s.value_max, s.value_scale]
s.value_min_text, s.value_max_text = "0.3", "9.5e-1"  # typed by the user
job.snapshot(scene)
RESULT["explicit"] = [s.value_min, s.value_max]
s.field = "temp"
RESULT["auto_after_change"] = s.range_auto
job.snapshot(scene)
RESULT["temp"] = [s.value_min, s.value_max, s.value_scale]
d = defaults.value_defaults(amrstitch.load(ARGS["path"], field="temp"))
RESULT["temp_expected"] = [d.vmin, d.vmax, d.scale.upper()]
s.value_min_text = "1.5e-24"
RESULT["tiny"] = [s.value_min, s.value_min_text]
s.value_max_text = "3e+24"
RESULT["huge"] = [s.value_max, s.value_max_text]
"""
    r = run_in_blender(script, blender=blender, args={"path": str(DATASETS["plt2_F"])})
    field, vmin, vmax, scale = r["first"]
    assert field == "density" and vmin < vmax
    assert r["explicit"] == pytest.approx([0.3, 0.95])  # kept through a render
    assert r["auto_after_change"]
    assert r["temp"][:2] == pytest.approx(r["temp_expected"][:2], rel=1e-6)
    assert r["temp"][2] == r["temp_expected"][2]
    assert r["temp"][:2] != pytest.approx([0.3, 0.95])
    assert r["tiny"][0] == pytest.approx(1.5e-24, rel=1e-6) and r["tiny"][1] == "1.5e-24"
    assert r["huge"][0] == pytest.approx(3e24, rel=1e-6) and r["huge"][1] == "3e+24"
