"""The sidebar panels draw (headless Blender has no UI: a recording layout checks every
property, operator and icon they use against Blender's RNA)."""

from blender_harness import data_dir, run_in_blender

FRAME0 = data_dir() / "amrclaw" / "euler_3d_radial_r22" / "fort.q0000"

SCRIPT = """
import types
ICONS = set(bpy.types.UILayout.bl_rna.functions["prop"].parameters["icon"].enum_items.keys())
calls, problems = [], []

class Layout:
    use_property_split = False
    use_property_decorate = False
    def _icon(self, kw):
        if "icon" in kw and kw["icon"] not in ICONS:
            problems.append("icon " + kw["icon"])
    def row(self, **kw): return Layout()
    def column(self, **kw): return Layout()
    def box(self): return Layout()
    def grid_flow(self, **kw): return Layout()
    def separator(self, **kw): pass
    def label(self, text="", **kw):
        self._icon(kw); calls.append(("label", text))
    def prop(self, data, name, **kw):
        self._icon(kw); calls.append(("prop", name))
        if name not in data.bl_rna.properties:
            problems.append(f"no property {name} on {data}")
    def operator(self, idname, **kw):
        self._icon(kw); calls.append(("operator", idname))
        mod, op = idname.split(".")
        if not hasattr(getattr(bpy.ops, mod), op):
            problems.append("no operator " + idname)
    def template_color_ramp(self, data, name, **kw):
        calls.append(("ramp", name))
        if name not in data.bl_rna.properties:
            problems.append("no ramp " + name)

panels = [getattr(bpy.types, n) for n in dir(bpy.types)
          if n.startswith(("VIEW3D_PT_amr", "RENDER_PT_amr"))]  # fmt: skip
ctx = bpy.context
def draw_all():
    drawn = []
    for cls in panels:
        if cls.poll(ctx):
            settings = getattr(cls, "settings", None)
            cls.draw(types.SimpleNamespace(layout=Layout(), settings=settings), ctx)
            drawn.append(cls.__name__)
    return drawn
RESULT["before"] = draw_all()
bpy.ops.import_scene.amr_hierarchy(filepath=ARGS["path"])
RESULT["after"] = draw_all()
# A series, with the AMR Stitch engine: the series settings and the render panels too.
bpy.context.scene.render.engine = "AMR_STITCH"
bpy.ops.import_scene.amr_hierarchy(filepath=ARGS["path"], sequence=True)
for mapping in ("FRAMES", "TIME"):
    bpy.context.scene.amr.dataset.amr_series.mapping = mapping
    RESULT["engine_" + mapping] = draw_all()
RESULT["calls"] = calls
RESULT["problems"] = problems
RESULT["import_menu"] = [f.__name__ for f in bpy.types.TOPBAR_MT_file_import._dyn_ui_initialize()]
RESULT["render_menu"] = [f.__name__ for f in bpy.types.TOPBAR_MT_render._dyn_ui_initialize()]
"""


def test_panels_draw_with_valid_properties_operators_and_icons():
    r = run_in_blender(SCRIPT, args={"path": str(FRAME0)})
    assert r["problems"] == []
    assert r["before"] == ["VIEW3D_PT_amr_dataset"]  # only the import button then
    assert len(r["after"]) == 7  # dataset, transfer, levels, quality, render, series, table
    assert len(r["engine_FRAMES"]) == 9  # and the engine's two in Properties > Render
    drawn = {tuple(c) for c in r["calls"]}
    for prop in ("dataset", "field", "value_min_text", "value_max_text", "value_scale", "density",
                 "colormap", "style", "background", "transparent", "legend",
                 "opacity", "saturation", "show_boxes", "samples_per_cell", "mapping",
                 "integration", "value_storage", "order", "output_dir", "film_transparent",
                 "frame_start", "frames_per_step", "mapping", "time_start",
                 "time_per_frame"):  # fmt: skip
        assert ("prop", prop) in drawn, prop
    assert ("ramp", "color_ramp") in drawn
    assert ("operator", "amr.render") in drawn and ("operator", "amr.reset_range") in drawn
    for op in ("amr.reload", "amr.relocate", "amr.series_frame_range", "amr.frame_camera"):
        assert ("operator", op) in drawn, op
    # The level table: a header and one row per level (frame 0: 3 levels, 1/3/6 boxes).
    assert ("label", "Boxes") in drawn and ("label", "L2") in drawn and ("label", "6") in drawn
    assert "menu_import" in r["import_menu"] and "menu_render" in r["render_menu"]
