"""Import reads only headers and boxes: 20,000 boxes import in under a second."""

import numpy as np

import amrstitch

from blender_harness import run_in_blender

SCRIPT = """
import time
times = []
for _ in range(3):
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    wall, cpu = time.perf_counter(), time.process_time()
    status = bpy.ops.import_scene.amr_hierarchy(filepath=ARGS["path"])
    times.append((time.perf_counter() - wall, time.process_time() - cpu))
coll = bpy.context.scene.amr.dataset
RESULT["status"] = sorted(status)
RESULT["times"] = times
RESULT["edges"] = [len(lv.collection.objects[0].data.edges) for lv in coll.amr.levels]
RESULT["auto"] = coll.amr.range_auto
import importlib
RESULT["cached"] = len(importlib.import_module(ADDON + ".addon.dataset").cache_info())
"""


def make_plotfile(path) -> int:
    """512 level-0 boxes of 8^3 cells and 19,488 level-1 boxes of 2^3 cells."""
    boxes = []
    for i in range(8):
        for j in range(8):
            for k in range(8):
                lo = (8 * i, 8 * j, 8 * k)
                boxes.append((0, lo, tuple(v + 7 for v in lo), np.full((8, 8, 8), 1.0 + i)))
    fine = [(i, j, k) for i in range(4, 124, 2) for j in range(4, 124, 2) for k in range(4, 124, 2)]
    for lo in fine[: 20000 - len(boxes)]:
        boxes.append((1, lo, tuple(v + 1 for v in lo), np.full((2, 2, 2), 2.0)))
    amrstitch.write_plotfile(boxes, path, fields=["density"], dx0=1.0 / 64, ratios=[2])
    return len(boxes)


def test_import_of_20000_boxes_takes_under_a_second(tmp_path):
    assert make_plotfile(tmp_path / "plt20k") == 20000
    r = run_in_blender(SCRIPT, args={"path": str(tmp_path / "plt20k")}, timeout=600)
    assert r["status"] == ["FINISHED"]
    assert r["edges"] == [12 * 512, 12 * 19488]
    assert r["auto"] and r["cached"] == 0  # no field data was read
    wall = min(t[0] for t in r["times"])
    cpu = min(t[1] for t in r["times"])
    print(f"import of 20,000 boxes: wall {wall:.3f} s, cpu {cpu:.3f} s (best of 3)")
    # CPU time: the shared test machine's load must not decide the result.
    assert cpu < 1.0
