"""float32 value storage against float64: memory, time and image error.

For each production-shaped hierarchy (bench/generated.py) the script writes it as a
float64 plotfile and as a float32 one, then loads, builds and renders (final pass,
bench_production's oblique view and transfer function) in a fresh process per row:

- float64 file, float64 storage (the default);
- float64 file, float32 storage (each value rounded);
- float32 file, float32 storage (the file's values as they are).

Each row reports the hierarchy's, the mesh's and its dual blocks' bytes (the blocks are
built on the first render), the peak RSS of the process above
its start (VmHWM - VmRSS after imports: the readers' buffers included), load, mesh and
render seconds (median of interleaved runs in the child), the RMSE and max error against
the analytic truth (common.truth_image), and the max difference from the default's image.
Then, for the speed comparison, both storages of the float64 file in one process, their
final passes rendered alternately (common.interleaved_times): median and fastest.

    PYTHONPATH=native/python .venv/bin/python bench/bench_float32.py [--cases gen_3.7M gen_40M]

Prints a table and writes bench/results/bench_float32.txt.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from bench_production import load_scene, save_scene  # noqa: E402

import amrstitch  # noqa: E402

import common  # noqa: E402
import generated  # noqa: E402

ROWS = [("float64", "float64"), ("float64", "float32"), ("float32", "float32")]


def child(plotfile: str, dtype: str, scene: str, threads: int, runs: int, image: str) -> None:
    """In a fresh process: load, build, render; prints one JSON line, saves the image."""
    view, tf = load_scene(Path(scene))
    base = common.proc_status_kb("VmRSS")
    t0 = time.perf_counter()
    h = amrstitch.load(plotfile, dtype=dtype)
    t1 = time.perf_counter()
    mesh = amrstitch.Mesh(h)
    t2 = time.perf_counter()
    cam = view.camera()
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        p = amrstitch.render_image(mesh, cam, tf, threads=threads)
        times.append(time.perf_counter() - t)
    np.save(image, p.image)
    print(
        json.dumps(
            {
                "hierarchy_mb": h.memory_bytes / 1e6,
                "mesh_mb": mesh.memory_bytes / 1e6,
                "blocks_mb": mesh.dual_block_bytes / 1e6,
                "peak_mb": (common.proc_status_kb("VmHWM") - base) / 1024,
                "load_s": t1 - t0,
                "mesh_s": t2 - t1,
                "render_s": statistics.median(times),
                "cells": h.num_cells,
            }
        )
    )


def run_child(plotfile: Path, dtype: str, scene: Path, args, image: Path) -> dict:
    cmd = [sys.executable, __file__, "--child", str(plotfile), dtype, str(scene)]
    cmd += [str(args.threads), str(args.runs), str(image)]
    p = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return json.loads(p.stdout.strip().splitlines()[-1])


def interleaved(plotfile: Path, view, tf, args) -> dict[str, list[float]]:  # noqa: ANN001
    """Final-pass seconds of both storages, rendered alternately in this process."""
    cam = view.camera()
    meshes = {
        dt: amrstitch.Mesh(amrstitch.load(plotfile, dtype=dt)) for dt in ("float64", "float32")
    }
    fns = {
        dt: (lambda m=m: amrstitch.render_image(m, cam, tf, threads=args.threads))
        for dt, m in meshes.items()
    }
    return common.interleaved_times(fns, args.timing_runs)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", nargs="+", default=["gen_3.7M", "gen_40M"])
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--timing-runs", type=int, default=7, help="interleaved renders per storage")
    ap.add_argument("--out", default=str(common.RESULTS / "bench_float32.txt"))
    ap.add_argument("--child", nargs=6, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        plotfile, dtype, scene, threads, runs, image = args.child
        child(plotfile, dtype, scene, int(threads), int(runs), image)
        return
    lines = [
        f"# bench on commit {common.measured_commit()}, {args.size}^2, final pass, "
        f"threads={args.threads}, render median of {args.runs} runs, one process per row",
        "case      file     storage  hier MB  mesh MB  blocks MB  peak MB  load s  mesh s  render s"
        "  RMSE truth  max truth  max vs f64",
    ]
    timing = []
    with tempfile.TemporaryDirectory() as tmp_dir:
        tmp = Path(tmp_dir)
        for name in args.cases:
            h = generated.production_hierarchy(name)
            files = {
                dt: amrstitch.write_plotfile(h, tmp / f"{name}_{dt}", dtype=dt)
                for dt in ("float64", "float32")
            }
            box = common.bounding_box(h)
            view = common.oblique_view(h, args.size, args.size)
            tf = common.tf_by_volume(generated.production_field, box)
            scene = tmp / f"{name}_scene.npz"
            save_scene(scene, view, tf)
            _, tf = load_scene(scene)  # what the children render with
            truth = common.truth_image(generated.production_field, box, view, tf, n=1024)
            del h
            first = None
            for file_dtype, storage in ROWS:
                image = tmp / f"{name}_{file_dtype}_{storage}.npy"
                r = run_child(files[file_dtype], storage, scene, args, image)
                img = np.load(image)
                first = img if first is None else first
                rmse, mx = common.errors(img, truth)
                row = (
                    f"{name:<9} {file_dtype:<8} {storage:<8} {r['hierarchy_mb']:8.1f}"
                    f" {r['mesh_mb']:8.1f} {r['blocks_mb']:10.1f} {r['peak_mb']:8.0f}"
                    f" {r['load_s']:7.2f}"
                    f" {r['mesh_s']:7.2f} {r['render_s']:9.3f}  {rmse:10.3e} {mx:10.3e}"
                    f"  {float(np.abs(img - first).max()):10.2e}"
                )
                print(row, flush=True)
                lines.append(row)
            timing.append((name, interleaved(files["float64"], view, tf, args)))
    lines.append(
        f"interleaved final passes, one process, float64 file, {args.timing_runs} runs each"
    )
    lines.append("case      storage  median s    min s")
    for name, times in timing:
        for storage, ts in times.items():
            lines.append(f"{name:<9} {storage:<8} {statistics.median(ts):8.3f} {min(ts):8.3f}")
    text = "\n".join(lines) + "\n"
    print(text, end="")
    Path(args.out).write_text(text)


if __name__ == "__main__":
    main()
