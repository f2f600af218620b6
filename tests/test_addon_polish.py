"""Polish: tooltips everywhere, a failed poll says why, translatable labels."""

from blender_harness import run_in_blender

SCRIPT = """
missing = []
ds = bpy.types.Collection.bl_rna.properties["amr"].fixed_type
groups = [ds, ds.properties["levels"].fixed_type, ds.properties["look"].fixed_type,
          bpy.types.Scene.bl_rna.properties["amr"].fixed_type]
ops = [bpy.ops.import_scene.amr_hierarchy, bpy.ops.amr.render, bpy.ops.amr.reset_range,
       bpy.ops.amr.frame_camera]
for cls in groups:
    for p in cls.properties:
        if p.identifier not in ("rna_type", "name") and not p.description.strip():
            missing.append(f"{cls.identifier}.{p.identifier}")
for op in ops:
    rna = op.get_rna_type()
    if not rna.description.strip():
        missing.append(op.idname())
    for p in rna.properties:
        if p.identifier not in ("rna_type", "filter_glob") and not p.description.strip():
            missing.append(f"{op.idname()}.{p.identifier}")
RESULT["missing"] = missing
# With no dataset, operators refuse and say why.
for obj in list(bpy.data.objects):
    bpy.data.objects.remove(obj)
messages = {}
for name in ("render", "reset_range", "frame_camera"):
    try:
        getattr(bpy.ops.amr, name)()
        messages[name] = None
    except RuntimeError as exc:
        messages[name] = str(exc)
RESULT["messages"] = messages
"""


def test_every_property_has_a_tooltip_and_failed_polls_say_why():
    r = run_in_blender(SCRIPT)
    assert r["missing"] == []
    for name, message in r["messages"].items():
        assert message is not None and "No AMR dataset" in message, (name, message)
