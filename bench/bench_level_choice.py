"""Per-view level choice (render(min_cell_pixels=...)): what leaving out the levels whose
cells appear smaller than a threshold saves in time and costs in error.

    PYTHONPATH=native/python .venv/bin/python bench/bench_level_choice.py \
        [--cases gen_3.7M gen_40M] [--thresholds 0 1 2] [--zooms 1 4] [--size 512x512]
        [--threads 2] [--no-yt]

For each generated case (bench_production's hierarchies, view and transfer function) and
view (the whole hierarchy, and the same view zoomed 4x, where the finest cells appear 4x
larger), every threshold renders the final pass and all progressive passes (medians of 3,
interleaved) at 512x512 (--size WxH for another). Errors are RMSE over premultiplied RGBA
against the analytic truth (common.truth_image, n = 1024) and against our own render with
every level; yt 4.4 renders the same view in the same run (its ratio column is yt's time
over our final pass). A markdown table goes to stdout; bench/results/bench_level_choice.{json,txt}
keep the rows of every run (each with its commit), a rerun replacing its own.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

import amrstitch

import common
import generated

RESULTS = Path(__file__).resolve().parent / "results"


def zoomed(view: common.View, factor: float) -> common.View:
    return dataclasses.replace(view, height=view.height / factor)


def measure_view(name, h, mesh, view, tf, thresholds, threads, runs, yt_view) -> list[dict]:
    cam = view.camera()
    box = common.bounding_box(h)
    t = time.perf_counter()
    truth = common.truth_image(generated.production_field, box, view, tf, n=1024)
    print(f"  truth {time.perf_counter() - t:.0f} s")
    fns = {}
    for p in thresholds:
        fns[("final", p)] = lambda p=p: amrstitch.render_image(
            mesh, cam, tf, threads=threads, min_cell_pixels=p
        )
        fns[("all", p)] = lambda p=p: list(
            amrstitch.render(mesh, cam, tf, threads=threads, min_cell_pixels=p)
        )
    if yt_view is not None:
        yt_view.look(view)
        yt_view.set_threads(threads)
        fns[("yt", None)] = yt_view.render_raw
    warm = {k: fn() for k, fn in fns.items()}
    times = common.interleaved_times(fns, runs)
    med = {k: statistics.median(v) for k, v in times.items()}
    full = warm[("final", 0.0)].image
    yt_err = None
    if yt_view is not None:
        yt_err = common.errors(common.to_our_layout(warm[("yt", None)]), truth)[0]
    levels = amrstitch.view_levels(mesh, cam)
    rows = []
    for p in thresholds:
        img = warm[("final", p)].image
        row = dict(
            case=name,
            view=f"{view.width_px}x{view.height_px}, height {view.height:.3g}",
            threads=threads,
            min_cell_pixels=p,
            levels_kept=len(warm[("final", p)].levels),  # what the render drew
            cell_pixels=list(levels.cell_pixels),
            final_s=med[("final", p)],
            all_s=med[("all", p)],
            rmse_truth=common.errors(img, truth)[0],
            rmse_full=common.errors(img, full)[0],
            max_abs_full=float(np.max(np.abs(img - full))),
            passes_end_at_final=bool(np.array_equal(warm[("all", p)][-1].image, img)),
        )
        if yt_view is not None:
            row["yt_s"] = med[("yt", None)]
            row["yt_rmse_truth"] = yt_err
        rows.append(row)
        print(json.dumps(row), flush=True)
    return rows


def table(rows: list[dict]) -> str:
    out = [
        "| commit | case | view | cell px per level | min_cell_pixels | levels kept | final s "
        "| all passes s | yt s | yt / final | RMSE vs truth (yt) | RMSE vs all levels "
        "| max abs vs all levels |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        cpx = " / ".join(f"{v:.2g}" for v in r["cell_pixels"])
        yt = f"{r['yt_s']:.3f}" if "yt_s" in r else "-"
        ratio = f"{r['yt_s'] / r['final_s']:.1f}x" if "yt_s" in r else "-"
        err = f"{r['rmse_truth']:.2e}"
        if "yt_rmse_truth" in r:
            err += f" ({r['yt_rmse_truth']:.2e})"
        out.append(
            f"| {r.get('commit', '-')} | {r['case']} | {r['view']} | {cpx} | "
            f"{r['min_cell_pixels']:g} | {r['levels_kept']} | {r['final_s']:.3f} | "
            f"{r['all_s']:.3f} | {yt} | {ratio} | "
            f"{err} | {r['rmse_full']:.2e} | {r['max_abs_full']:.2e} |"
        )
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", nargs="+", default=["gen_3.7M", "gen_40M"])
    ap.add_argument("--thresholds", type=float, nargs="+", default=[0, 1, 2])
    ap.add_argument("--zooms", type=float, nargs="+", default=[1, 4], help="view zoom factors")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--size", default="512x512", help="image size WxH")
    ap.add_argument("--no-yt", action="store_true")
    ap.add_argument("--commit", default=None, help="commit measured (default: git HEAD)")
    a = ap.parse_args()
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")  # as bench_production
    thresholds = sorted({0.0, *a.thresholds})
    size = tuple(int(v) for v in a.size.split("x"))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in a.cases:
            h = generated.production_hierarchy(name)
            mesh = amrstitch.Mesh(h)
            base = common.oblique_view(h, *size)
            tf = common.tf_by_volume(generated.production_field, common.bounding_box(h))
            yt_view = None
            if not a.no_yt:
                plotfile = amrstitch.write_plotfile(h, Path(tmp) / name)
                yt_view = common.YtView(plotfile, h.field, base, tf, False, a.threads)
                yt_view.build()
            for view in (zoomed(base, z) for z in a.zooms):
                print(f"{name} {view.width_px}x{view.height_px} height {view.height:.3g}")
                rows += measure_view(
                    name, h, mesh, view, tf, thresholds, a.threads, a.runs, yt_view
                )
    commit = a.commit or common.measured_commit()
    for r in rows:
        r["commit"] = commit
    print(f"\ncommit {commit}, threads {a.threads}, medians of {a.runs} interleaved rounds\n")
    print(table(rows))
    # Rows of earlier runs stay unless this run measured the same case, view and threshold.
    RESULTS.mkdir(exist_ok=True)
    path = RESULTS / "bench_level_choice.json"
    old = json.loads(path.read_text())["rows"] if path.exists() else []
    key = lambda r: (r["case"], r["view"], r["threads"], r["min_cell_pixels"])  # noqa: E731
    mine = {key(r) for r in rows}
    rows = [r for r in old if key(r) not in mine] + rows
    path.write_text(json.dumps(dict(rows=rows), indent=1))
    (RESULTS / "bench_level_choice.txt").write_text(table(rows) + "\n")


if __name__ == "__main__":
    main()
