"""Without OpenImageIO inside Blender the add-on still writes its EXR and PNG files.

The same render is written twice in one bare Blender: once with the OpenImageIO module
made unimportable (Blender's image API writes the files) and once with it. The files
must hold the same pixels: the EXR the same float32 values, the PNG the same bytes.
"""

import numpy as np
import OpenImageIO as oiio
import pytest

from blender_harness import data_dir, run_in_blender

FRAME0 = data_dir() / "amrclaw" / "euler_3d_radial_r22" / "fort.q0000"

SCRIPT = """
import importlib, sys
scene = bpy.context.scene
scene.render.resolution_x, scene.render.resolution_y = 40, 30
scene.render.resolution_percentage = 100
assert bpy.ops.import_scene.amr_hierarchy(filepath=ARGS["path"]) == {"FINISHED"}
importlib.import_module(ADDON + ".addon.framing").frame_camera(scene, scene.amr.dataset)
files = importlib.import_module(ADDON + ".addon.image_files")
sys.modules["OpenImageIO"] = None  # what a Blender without the module gives
RESULT["without"] = [files.have_oiio(), files.missing_formats()]
RESULT["status_without"] = sorted(bpy.ops.amr.render(output_dir=ARGS["tmp"] + "/blender"))
del sys.modules["OpenImageIO"]
RESULT["with"] = files.have_oiio()
RESULT["status_with"] = sorted(bpy.ops.amr.render(output_dir=ARGS["tmp"] + "/oiio"))
"""


def read(path, straight: bool = False) -> np.ndarray:
    config = oiio.ImageSpec()
    if straight:
        config.attribute("oiio:UnassociatedAlpha", 1)
    inp = oiio.ImageInput.open(str(path), config)
    assert inp is not None, oiio.geterror()
    pixels = inp.read_image("float" if path.suffix == ".exr" else "uint8")
    inp.close()
    return pixels


@pytest.mark.parametrize("blender", ["5.2", "4.5", "4.2"])
def test_without_openimageio_blender_writes_the_same_files(tmp_path, blender):
    r = run_in_blender(SCRIPT, blender=blender, args={"tmp": str(tmp_path), "path": str(FRAME0)})
    assert r["without"] == [False, []] and r["with"] is True
    assert r["status_without"] == r["status_with"] == ["FINISHED"]
    assert "OpenImageIO is not importable, images are written by Blender" in r["_stdout"]
    by_blender = sorted(p.name for p in (tmp_path / "blender").iterdir())
    by_oiio = sorted(p.name for p in (tmp_path / "oiio").iterdir())
    assert by_blender == by_oiio and len(by_blender) >= 4  # >= 1 pass + final, EXR + PNG
    for name in by_blender:
        a, b = tmp_path / "blender" / name, tmp_path / "oiio" / name
        pa, pb = read(a, straight=True), read(b, straight=True)
        assert pa.shape == pb.shape == (30, 40, 4)
        np.testing.assert_array_equal(pa, pb, err_msg=name)
        assert pa[..., 3].max() > 0  # not an empty picture
