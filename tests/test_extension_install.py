"""The built extension zip installs and enables in a bare Blender (bpy 5.2, 4.5 and 4.2)."""

import zipfile

import pytest

from blender_harness import ADDON_ID, extension_zip, run_in_blender

CHECK = """
import amrstitch
from amrstitch import _core
import importlib
pkg = importlib.import_module(ADDON)
RESULT["addons"] = sorted(bpy.context.preferences.addons.keys())
RESULT["amrstitch_file"] = amrstitch.__file__
RESULT["core_file"] = _core.__file__
RESULT["ext_dir"] = bpy.utils.user_resource("EXTENSIONS")
RESULT["ops"] = {
    name: hasattr(getattr(bpy.ops, name.split(".")[0]), name.split(".")[1])
    for name in ("import_scene.amr_hierarchy", "amr.render", "amr.reset_range")
}
RESULT["op_props"] = sorted(
    p.identifier for p in bpy.ops.import_scene.amr_hierarchy.get_rna_type().properties
)
RESULT["render_props"] = sorted(p.identifier for p in bpy.ops.amr.render.get_rna_type().properties)
RESULT["collection_settings"] = sorted(
    p.identifier for p in bpy.types.Collection.bl_rna.properties["amr"].fixed_type.properties
)
RESULT["scene_settings"] = hasattr(bpy.context.scene, "amr")
RESULT["panels"] = sorted(n for n in dir(bpy.types) if n.startswith("VIEW3D_PT_amr"))
menu = bpy.types.TOPBAR_MT_file_import
RESULT["in_import_menu"] = any(
    getattr(f, "__module__", "").startswith(ADDON) for f in menu._dyn_ui_initialize()
)
import numpy as np
box = (0, (0, 0, 0), (1, 1, 1), np.ones((2, 2, 2)))
h = amrstitch.Hierarchy.from_arrays((0, 0, 0), (1, 1, 1), [], [box])
RESULT["hierarchy_cells"] = h.num_cells
bpy.ops.preferences.addon_disable(module=ADDON)
RESULT["after_disable"] = {"scene_amr": hasattr(bpy.types.Scene, "amr")}
"""


def test_zip_holds_only_what_a_user_needs():
    names = zipfile.ZipFile(extension_zip()).namelist()
    tops = {n.split("/")[0] for n in names}
    assert tops == {"blender_manifest.toml", "__init__.py", "addon", "wheels"}
    wheels = sorted(n for n in names if n.startswith("wheels/"))
    assert [w.split("-")[2] for w in wheels] == ["cp311", "cp313"]
    assert all("manylinux_2_" in w and w.endswith("_x86_64.whl") for w in wheels)
    assert not [n for n in names if n.endswith((".cpp", ".h", ".pyc")) or "test" in n]


@pytest.mark.parametrize("blender", ["5.2", "4.5", "4.2"])
def test_zip_installs_and_enables(blender):
    r = run_in_blender(CHECK, blender=blender)
    info = r["info"]
    assert info["blender_version"].startswith(blender)
    assert info["background"] is True
    assert info["install_status"] == ["FINISHED"]
    assert not any("amr" in a for a in info["addons_before"])
    assert info["addon_enabled"]
    assert info["wheel_site_on_path"]
    assert f"bl_ext.user_default.{ADDON_ID}" in r["addons"]
    # amrstitch and its compiled core come from the wheel bundled in the zip.
    assert r["amrstitch_file"].startswith(r["ext_dir"])
    assert r["core_file"].startswith(r["ext_dir"])
    assert f"cpython-{'313' if blender == '5.2' else '311'}" in r["core_file"]
    assert all(r["ops"].values()) and len(r["ops"]) == 3
    assert {"filepath", "field", "scale", "max_level"} <= set(r["op_props"])
    assert "output_dir" in r["render_props"]
    assert {"field", "value_min", "value_max", "value_scale", "ramp", "levels", "samples_per_cell",
            "mapping", "order"} <= set(r["collection_settings"])  # fmt: skip
    assert r["scene_settings"]
    assert len(r["panels"]) >= 4
    assert r["in_import_menu"]
    assert r["hierarchy_cells"] == 8
    assert r["after_disable"]["scene_amr"] is False
    # Every user folder (config, scripts, extensions, resources, datafiles) is the
    # harness's temporary one: nothing from the machine's Blender setup leaks in.
    tmp_root = r["ext_dir"].rsplit("/", 1)[0]
    assert all(d.startswith(tmp_root) for d in info["user_dirs"].values())
    assert info["user_resource_root"].startswith(tmp_root)
    # Registering and unregistering printed no error.
    assert "Traceback" not in r["_stdout"] + r["_stderr"]
