"""Batch entries: `blender -b -c amr_render ...` and `python -m amrstitch render ...`."""

import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from blender_harness import ROOT, data_dir, run_in_blender

FRAME0 = data_dir() / "amrclaw" / "euler_3d_radial_r22" / "fort.q0000"

# The bpy module has no command line, so the registered command's handler is called
# the way `blender -c amr_render ARGS...` calls it.
CLI = """
import importlib
cli = importlib.import_module(ADDON + ".addon.cli")
RESULT["rc_data"] = cli.amr_render([ARGS["data"], "--out", ARGS["tmp"] + "/data",
                                    "--size", "40", "30", "--opacity", "1", "0.5", "0.5"])
RESULT["camera"] = bpy.context.scene.camera is not None
bpy.ops.wm.save_as_mainfile(filepath=ARGS["tmp"] + "/scene.blend")
bpy.ops.wm.read_homefile(use_empty=True)
RESULT["rc_blend"] = cli.amr_render([ARGS["tmp"] + "/scene.blend", "--out", ARGS["tmp"] + "/blend",
                                     "--size", "32", "24"])
RESULT["rc_missing"] = cli.amr_render([ARGS["tmp"] + "/nothing.q", "--out", ARGS["tmp"] + "/x"])
RESULT["rc_check"] = cli.amr_render([ARGS["tmp"] + "/scene.blend", "--out", ARGS["tmp"] + "/check",
                                     "--size", "32", "24", "--check-watertight"])
RESULT["checked"] = bpy.context.scene.amr.dataset.amr.check_watertight
RESULT["rc_lod"] = cli.amr_render([ARGS["tmp"] + "/scene.blend", "--out", ARGS["tmp"] + "/lod",
                                   "--size", "32", "24", "--min-cell-pixels", "1e9"])
RESULT["lod"] = bpy.context.scene.amr.dataset.amr.min_cell_pixels
RESULT["rc_pre"] = cli.amr_render([ARGS["tmp"] + "/scene.blend", "--out", ARGS["tmp"] + "/pre",
                                   "--size", "32", "24", "--integration", "preintegrated"])
RESULT["pre"] = bpy.context.scene.amr.dataset.amr.integration
RESULT["rc_f32"] = cli.amr_render([ARGS["tmp"] + "/scene.blend", "--out", ARGS["tmp"] + "/f32",
                                   "--size", "32", "24", "--dtype", "float32"])
RESULT["f32"] = bpy.context.scene.amr.dataset.amr.value_storage
cached = importlib.import_module(ADDON + ".addon.dataset").cache_info()
RESULT["f32_cached"] = sorted({k[3] for k in cached})
job = importlib.import_module(ADDON + ".addon.render_job")
RESULT["reports"] = [job.watertight_report(u) for u in ([0, 0, 0], [0, 2, 0], [None, None], [])]
"""


def images(folder: Path) -> dict[str, np.ndarray]:
    out = {}
    for exr in sorted(folder.glob("*.exr")):
        inp = oiio.ImageInput.open(str(exr))
        out[exr.name] = np.asarray(inp.read_image("float"))
        inp.close()
    return out


def test_blender_cli_command_renders_data_and_blend(tmp_path):
    r = run_in_blender(CLI, args={"tmp": str(tmp_path), "data": str(FRAME0)})
    assert (r["rc_data"], r["rc_blend"], r["rc_missing"], r["rc_check"]) == (0, 0, 1, 0)
    # Level of detail: no level but 0 has cells of 1e9 pixels, so one pass, level 0's.
    assert r["rc_lod"] == 0 and r["lod"] == 1e9
    lod = images(tmp_path / "lod")
    assert sorted(lod) == ["fort_q0000.exr", "fort_q0000_pass0.exr"]
    np.testing.assert_array_equal(lod["fort_q0000.exr"], lod["fort_q0000_pass0.exr"])
    np.testing.assert_array_equal(
        lod["fort_q0000_pass0.exr"], images(tmp_path / "blend")["fort_q0000_pass0.exr"]
    )
    assert r["camera"] and r["checked"]
    # Pre-integrated pieces: the option reaches the dataset and the renderer (another
    # image of the same scene; tests/test_render_preintegrated.py holds it to the oracle).
    assert r["rc_pre"] == 0 and r["pre"] == "PREINTEGRATED"
    pre = images(tmp_path / "pre")["fort_q0000.exr"]
    samples = images(tmp_path / "blend")["fort_q0000.exr"]
    assert pre.shape == samples.shape and np.isfinite(pre).all()
    assert 1e-6 < np.abs(pre - samples).max() < 0.01  # 4 pieces against 4 samples: close
    # Float32 storage: the option reaches the dataset and the cache (the image is held to
    # the rounded values' in tests/test_render_float32.py); here it is close to float64's.
    # Changing the storage drops the float64 steps the earlier renders cached.
    assert r["rc_f32"] == 0 and r["f32"] == "FLOAT32" and r["f32_cached"] == ["float32"]
    f32 = images(tmp_path / "f32")["fort_q0000.exr"]
    assert np.abs(f32 - samples).max() < 1e-4
    ok, cracked, off, empty = r["reports"]
    assert ok[0] == "INFO" and "0, 0, 0" in ok[1]
    assert cracked[0] == "WARNING" and "0, 2, 0" in cracked[1]
    assert off is None and empty is None
    # The checked render writes the same images as the unchecked one of the same scene.
    check = images(tmp_path / "check")
    for name, image in images(tmp_path / "blend").items():
        np.testing.assert_array_equal(check[name], image)
    data, blend = images(tmp_path / "data"), images(tmp_path / "blend")
    assert "fort_q0000.exr" in data and "fort_q0000_pass0.exr" in data
    assert data["fort_q0000.exr"].shape == (30, 40, 4)
    assert blend["fort_q0000.exr"].shape == (24, 32, 4)
    for image in (*data.values(), *blend.values()):
        assert np.isfinite(image).all() and image[..., 3].max() > 0.01


def test_python_m_amrstitch_render_without_blender(tmp_path):
    py = f"cp{sys.version_info[0]}{sys.version_info[1]}"
    wheel = next((ROOT / "dist" / "wheels").glob(f"amrstitch-*-{py}-*linux*_x86_64.whl"))
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)  # the built wheel, not a dev build
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, "-m", "amrstitch", "render", str(FRAME0), "--out", str(out),
         "--size", "40", "30", "--eye", "5", "-4", "3", "--order", "top-down",
         "--check-watertight"],
        env={"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin"},
        capture_output=True, text=True, timeout=300, cwd=tmp_path,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.count("unchained pixels 0") == 3, proc.stdout
    found = images(out)
    assert len([n for n in found if "_pass" in n]) == 3  # three levels, top-down
    assert found["fort_q0000.exr"].shape == (30, 40, 4)
    assert all(np.isfinite(i).all() and i[..., 3].max() > 0.01 for i in found.values())
    lod = tmp_path / "lod"
    proc = subprocess.run(
        [sys.executable, "-m", "amrstitch", "render", str(FRAME0), "--out", str(lod),
         "--size", "40", "30", "--eye", "5", "-4", "3", "--min-cell-pixels", "1e9"],
        env={"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin"},
        capture_output=True, text=True, timeout=300, cwd=tmp_path,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    few = images(lod)
    assert sorted(few) == ["fort_q0000.exr", "fort_q0000_pass0.exr"]  # level 0 only
    np.testing.assert_array_equal(few["fort_q0000_pass0.exr"], found["fort_q0000_pass0.exr"])
    bad = subprocess.run(
        [sys.executable, "-m", "amrstitch", "render", str(tmp_path / "none"), "--out", str(out)],
        env={"PYTHONPATH": str(site)}, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert bad.returncode == 1 and "none" in bad.stderr
