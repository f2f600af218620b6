"""How one brick's render time splits into a per-cell and a per-pixel part (an input of
bench/SCALE.md): one brick of an 8-brick split of bench_dask_bricks.py's plotfile,
rendered clipped at three image sizes with one thread; CPU seconds.

    PYTHONPATH=native/python .venv/bin/python bench/bench_brick_pixels.py
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.append(str(ROOT / "native" / "python"))  # PYTHONPATH first
sys.path.insert(0, str(ROOT / "bench"))

import amrstitch  # noqa: E402
from amrstitch.distributed import CameraSpec, RenderSettings  # noqa: E402
from amrstitch.distributed.brick_reader import load_region  # noqa: E402
from amrstitch.distributed.bricks import plan  # noqa: E402
from amrstitch.distributed.settings import transfer_function  # noqa: E402

import common  # noqa: E402


def main() -> None:
    path = Path(sys.argv[1] if len(sys.argv) > 1 else "/tmp/amrstitch_bricks/plt_shell_168")
    p = plan(path, 8)
    index = 5  # a brick holding part of the refined shell
    h = load_region(path, p.region(index))
    mesh = amrstitch.Mesh(h)
    cam = CameraSpec(eye=(1.9, -1.6, 1.4), target=(0.5, 0.5, 0.5), fov=35.0)
    rows = []
    for side in (192, 384, 768):
        s = RenderSettings(
            size=(side, side), range=(1.0, 5.0), samples_per_cell=2, mapping="linear", threads=1
        )
        args = (mesh, cam.build(s.size), transfer_function(s, p.domain))
        kw = dict(samples_per_cell=2, mapping="linear", threads=1, clip=p.clip_box(index))
        amrstitch.render_image(*args, **kw)  # first render builds the dual blocks
        c = time.process_time()
        image = amrstitch.render_image(*args, **kw).image
        cpu = time.process_time() - c
        covered = int(np.count_nonzero(image[..., 3] > 0))
        rows.append({"side": side, "cpu_s": cpu, "covered_pixels": covered})
        print(f"{side}^2: {cpu:.2f} CPU s, {covered} pixels covered", flush=True)
    # t = a + b * covered: the per-cell part a and the per-covered-pixel part b.
    x = np.array([r["covered_pixels"] for r in rows], dtype=float)
    y = np.array([r["cpu_s"] for r in rows])
    b, a = np.polyfit(x, y, 1)
    commit = common.measured_commit()
    out = {
        "commit": commit,
        "cells": int(h.num_cells),
        "rows": rows,
        "cell_s": a,
        "pixel_s": b,
        "per_cell_s": a / h.num_cells,
        "loadavg": os.getloadavg(),
    }
    res = ROOT / "bench" / "results" / "dask_brick_pixels.json"
    res.write_text(json.dumps(out, indent=1) + "\n")
    print(
        f"commit {commit}: brick {index} of 8, {h.num_cells} cells: {a:.2f} s for the cells "
        f"({a / h.num_cells * 1e9:.0f} ns/cell) + {b * 1e6:.2f} us per covered pixel"
    )


if __name__ == "__main__":
    main()
