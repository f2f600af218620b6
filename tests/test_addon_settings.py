"""Dataset settings live in the .blend: they survive save and reload; box visibility."""

from pathlib import Path

import pytest

from blender_harness import data_dir, run_in_blender

# Frame 3: at t = 0 density and energy are equal in this run; later they differ.
FRAME3 = data_dir() / "amrclaw" / "euler_3d_radial_r22" / "fort.q0003"

SCRIPT = """
import importlib
transfer = importlib.import_module(ADDON + ".addon.transfer")
bpy.ops.import_scene.amr_hierarchy(filepath=ARGS["path"], field="energy", max_level=1)
coll = bpy.context.scene.amr.dataset
s = coll.amr
RESULT["imported"] = {"field": s.field, "levels": len(s.levels), "fields": list(coll["amr_fields"]),
                      "range": [s.value_min, s.value_max], "data": [s.data_min, s.data_max]}
stops = ((0.0, (0.1, 0.2, 0.3, 0.0)), (0.4, (0.9, 0.5, 0.1, 0.5)), (1.0, (1.0, 1.0, 1.0, 1.0)))
transfer.set_ramp(s.ramp.color_ramp, stops)
s.value_min, s.value_max, s.value_scale = 0.5, 7.0, "LOG"
s.samples_per_cell, s.mapping, s.order, s.density = 5, "LINEAR", "BOTTOM_UP", 2.5
s.check_watertight = True
s.min_cell_pixels = 0.75
s.integration = "PREINTEGRATED"
s.value_storage = "FLOAT32"
s.levels[0].opacity, s.levels[1].saturation = 0.25, 0.4
s.levels[1].show_boxes = False
RESULT["hidden_now"] = [c.hide_viewport for c in coll.children]
bpy.ops.wm.save_as_mainfile(filepath=ARGS["blend"])
bpy.ops.wm.read_homefile(use_empty=True)
bpy.ops.wm.open_mainfile(filepath=ARGS["blend"])
coll = bpy.context.scene.amr.dataset
s = coll.amr
RESULT["reloaded"] = {
    "name": coll.name, "field": s.field, "range": [s.value_min, s.value_max],
    "scale": s.value_scale,
    "quality": [s.samples_per_cell, s.mapping, s.order, s.density, s.check_watertight,
                s.min_cell_pixels, s.integration, s.value_storage],
    "weights": [[lv.opacity, lv.saturation, lv.show_boxes] for lv in s.levels],
    "hidden": [c.hide_viewport for c in coll.children],
    "ramp": [[e.position, list(e.color)] for e in s.ramp.color_ramp.elements],
    "path": coll["amr_path"], "max_level": s.max_level,
    "resolved": bpy.path.abspath(coll["amr_path"]),
}
bpy.ops.amr.reset_range(mode="MINMAX")
RESULT["reset"] = [s.value_min, s.value_max]
import amrstitch
RESULT["energy_data"] = list(amrstitch.load(ARGS["path"], field="energy", max_level=1).value_range)
s.field = "density"  # another field of the file: the range follows it
bpy.ops.amr.reset_range(mode="MINMAX")
RESULT["density_reset"] = [s.value_min, s.value_max]
h = amrstitch.load(ARGS["path"], field="density", max_level=1)
RESULT["density_data"] = list(h.value_range)
"""


def test_settings_saved_in_blend(tmp_path):
    r = run_in_blender(SCRIPT, args={"path": str(FRAME3), "blend": str(tmp_path / "s.blend")})
    imp, back = r["imported"], r["reloaded"]
    assert imp["field"] == "energy" and "density" in imp["fields"]
    assert imp["levels"] == 2  # max_level=1 loads levels 0 and 1
    assert imp["range"] == imp["data"] and imp["data"][0] < imp["data"][1]
    assert r["hidden_now"] == [False, True]
    assert back["field"] == "energy" and back["max_level"] == 1
    assert back["range"] == [0.5, 7.0] and back["scale"] == "LOG"
    # all differ from the defaults
    assert back["quality"] == [
        5, "LINEAR", "BOTTOM_UP", 2.5, True, 0.75, "PREINTEGRATED", "FLOAT32"
    ]  # fmt: skip
    assert back["weights"] == [[0.25, 1.0, True], [1.0, back["weights"][1][1], False]]
    assert abs(back["weights"][1][1] - 0.4) < 1e-6
    assert back["hidden"] == [False, True]
    assert [round(p, 6) for p, _ in back["ramp"]] == [0.0, 0.4, 1.0]
    assert [round(c, 6) for c in back["ramp"][1][1]] == [0.9, 0.5, 0.1, 0.5]
    # Stored relative to the .blend, as Blender stores images; it resolves to the file.
    assert back["path"].startswith("//")
    assert Path(back["resolved"]).resolve() == FRAME3.resolve()
    assert r["reset"] == pytest.approx(r["energy_data"], rel=1e-6)
    assert r["density_reset"] == pytest.approx(r["density_data"], rel=1e-6)
    assert r["density_reset"] != pytest.approx(r["energy_data"], rel=1e-3)
