"""File > Import > AMR Hierarchy in a bare Blender with the installed extension zip."""

import hashlib
from pathlib import Path

import pytest

from blender_harness import data_dir, run_in_blender

DATA = data_dir()

# Grids per level, as the data README states (written by the simulation codes).
DATASETS = {
    "amrex/plt_eb_3d": [1, 1],
    "amrex/plt2_F/Header": [1, 8, 64],  # the Header stands for its plotfile folder
    "amrclaw/euler_3d_radial_r22/fort.q0000": [1, 3, 6],
    "amrclaw/euler_3d_radial_r22/fort.q0003": [1, 8, 117],
}

IMPORT = """
import numpy as np
import amrstitch
out = {}
for rel in ARGS["datasets"]:
    path = ARGS["data"] + "/" + rel
    n_before = len(bpy.data.objects)
    status = bpy.ops.import_scene.amr_hierarchy(filepath=path, scale=ARGS["scale"])
    coll = bpy.context.scene.amr.dataset
    h = amrstitch.load(path, field=coll["amr_field"])  # the field the import chose
    auto = coll.amr.range_auto  # no field data read yet: the range waits for the render
    levels = []
    for child, settings in zip(coll.children, coll.amr.levels):
        objs = list(child.objects)
        o = objs[0]
        bpy.context.view_layer.update()
        co = np.array([o.matrix_world @ v.co for v in o.data.vertices])
        edges = np.array([tuple(e.vertices) for e in o.data.edges])
        lengths = np.linalg.norm(co[edges[:, 0]] - co[edges[:, 1]], axis=1)
        levels.append({
            "collection": child.name, "objects": len(objs), "type": o.type,
            "verts": len(o.data.vertices), "edges": len(o.data.edges),
            "faces": len(o.data.polygons),
            "bbox": [co.min(axis=0).tolist(), co.max(axis=0).tolist()],
            "min_edge": float(lengths.min()), "colour": list(o.color),
            "settings_collection": settings.collection.name,
        })
    dom_lo = np.array(h.origin) + np.array(h.domain(0)[0]) * np.array(h.dx(0))
    dom_hi = np.array(h.origin) + (np.array(h.domain(0)[1]) + 1) * np.array(h.dx(0))
    out[rel] = {
        "status": sorted(status), "name": coll.name, "levels": levels,
        "num_boxes": [h.num_boxes(l) for l in range(h.num_levels)],
        "domain": [dom_lo.tolist(), dom_hi.tolist()],
        "path": coll["amr_path"], "field": coll["amr_field"], "time": coll["amr_time"],
        "h_field": h.field, "h_time": h.time, "value_range": list(h.value_range),
        "auto": auto,
        "new_objects": len(bpy.data.objects) - n_before,
    }
    bpy.ops.amr.reset_range(mode="MINMAX")
    out[rel]["settings_range"] = [coll.amr.value_min, coll.amr.value_max]
RESULT["out"] = out
"""


@pytest.mark.parametrize("blender", ["5.2", "4.5", "4.2"])
def test_import_shared_datasets(blender):
    files = sorted(p for p in DATA.rglob("*") if p.is_file())
    before = {p: hashlib.sha1(p.read_bytes()).hexdigest() for p in files}
    scale = 2.5
    args = {"data": str(DATA), "datasets": list(DATASETS), "scale": scale}
    r = run_in_blender(IMPORT, blender=blender, args=args)
    for rel, grids in DATASETS.items():
        d = r["out"][rel]
        assert d["status"] == ["FINISHED"], rel
        assert d["num_boxes"] == grids, rel
        assert d["name"] == Path(rel).parent.name if rel.endswith("Header") else Path(rel).name
        assert d["new_objects"] == len(grids) + 1  # one mesh per level + the root empty
        assert len(d["levels"]) == len(grids)
        colours = set()
        for level, (lv, n) in enumerate(zip(d["levels"], grids, strict=True)):
            assert lv["collection"] == f"{d['name']} L{level}"
            assert lv["settings_collection"] == lv["collection"]
            assert lv["objects"] == 1 and lv["type"] == "MESH"
            assert (lv["verts"], lv["edges"], lv["faces"]) == (8 * n, 12 * n, 0)
            assert lv["min_edge"] > 0
            colours.add(tuple(lv["colour"]))
        assert len(colours) == len(grids)
        # Level 0 spans the file's physical domain, times the import scale.
        bbox = d["levels"][0]["bbox"]
        for axis in range(3):
            assert bbox[0][axis] == pytest.approx(scale * d["domain"][0][axis], rel=1e-6, abs=1e-6)
            assert bbox[1][axis] == pytest.approx(scale * d["domain"][1][axis], rel=1e-6, abs=1e-6)
        for lv in d["levels"][1:]:  # finer levels lie inside it
            assert all(lv["bbox"][0][a] >= bbox[0][a] - 1e-6 for a in range(3))
            assert all(lv["bbox"][1][a] <= bbox[1][a] + 1e-6 for a in range(3))
        expected_path = DATA / (Path(rel).parent if rel.endswith("Header") else Path(rel))
        assert d["path"] == str(expected_path.resolve())
        assert (d["field"], d["time"]) == (d["h_field"], d["h_time"])
        assert d["field"] == "density"  # density-like names first
        assert d["auto"]
        assert d["settings_range"] == pytest.approx(d["value_range"], rel=1e-6)
    after = {p: hashlib.sha1(p.read_bytes()).hexdigest() for p in files}
    assert after == before  # importing never modifies the data


ERRORS = """
bpy.ops.import_scene.amr_hierarchy(filepath=ARGS["good"])
state = lambda: (len(bpy.data.objects), len(bpy.data.collections), len(bpy.data.meshes),
                 len(bpy.data.textures), bpy.context.scene.amr.dataset.name)
before = state()
messages = {}
for name, path in ARGS["bad"].items():
    try:
        bpy.ops.import_scene.amr_hierarchy(filepath=path)
        messages[name] = None
    except RuntimeError as exc:  # bpy.ops raises with the operator's ERROR report
        messages[name] = str(exc)
RESULT["messages"] = messages
RESULT["unchanged"] = state() == before
"""


def test_import_errors_leave_scene_unchanged(tmp_path):
    bad_plotfile = tmp_path / "plt_bad"
    bad_plotfile.mkdir()
    (bad_plotfile / "Header").write_text("HyperCLaw-V1.1\n2\nnot a number\n")
    missing = tmp_path / "missing" / "fort.q0001"
    good = DATA / "amrex" / "plt_eb_3d"
    r = run_in_blender(
        ERRORS,
        args={"good": str(good), "bad": {"plotfile": str(bad_plotfile), "missing": str(missing)}},
    )
    assert r["unchanged"]
    for name, path in (("plotfile", bad_plotfile), ("missing", missing)):
        message = r["messages"][name]
        assert message is not None and message.startswith("Error:"), name
        assert str(path.name) in message  # the core's message names the file
