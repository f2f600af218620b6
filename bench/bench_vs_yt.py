"""amrstitch against yt 4.4 volume rendering, in one process on the same data (issue 5).

Speed: the shared AMRClaw frame 3 (given to yt as a plotfile written by
amrstitch.write_plotfile, since yt has no AMRClaw 3D reader) and the two shared AMReX
plotfiles (yt reads the original folders). Same hierarchy, orthographic camera, transfer
function, image size and thread count for both; yt with and without ghost zones. Also the
level-0 pass of amrstitch's progressive render against its complete image.

Accuracy: a generated three-level hierarchy (bench/generated.py shell, 48^3 base) holding
an analytic field; both renderers get the same cell-centred values (yt through a
plotfile), and the ground truth integrates the analytic field itself (common.truth_image).

    PYTHONPATH=native/python .venv/bin/python bench/bench_vs_yt.py [--quick] [--threads 2]

Timings are medians of interleaved runs (the machine is shared); one-time setup (our
Mesh, yt's bricks and vertex-centred data) is timed separately from rendering.
"""

from __future__ import annotations

import argparse
import itertools
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
import numpy as np  # noqa: E402

import amrstitch  # noqa: E402

import common  # noqa: E402
import generated  # noqa: E402


def amrstitch_timers(mesh, view, tf, threads: int) -> dict:
    cam = view.camera()

    def full():  # the complete image alone (render_image: progressive=False)
        return amrstitch.render_image(mesh, cam, tf, threads=threads)

    def full_spc1():  # one sample per cell crossing: the cheapest complete image
        return amrstitch.render_image(mesh, cam, tf, threads=threads, samples_per_cell=1)

    def level0():  # the first pass of a progressive render: level 0 only
        return next(iter(amrstitch.render(mesh, cam, tf, threads=threads)))

    def all_passes():  # every progressive pass up to the complete image
        return list(amrstitch.render(mesh, cam, tf, threads=threads))

    return {
        "ours full": full,
        "ours full spc 1": full_spc1,
        "ours level-0 pass": level0,
        "ours all passes": all_passes,
    }


def speed(threads: int, runs: int, size: int, tmp: Path) -> list[dict]:
    rows = []
    for name, (path, field) in common.SHARED.items():
        h = amrstitch.load(path, field)
        plotfile = path
        if name == "amrclaw_frame3":
            plotfile = amrstitch.write_plotfile(h, tmp / "amrclaw_frame3")
        view = common.oblique_view(h, size, size)
        tf = common.tf_for(h)
        t = time.perf_counter()
        mesh = amrstitch.Mesh(h)
        mesh_s = time.perf_counter() - t
        fns = amrstitch_timers(mesh, view, tf, threads)
        setup = {"ours Mesh": mesh_s}
        # Image errors against our converged reference (RMSE, max over premultiplied RGBA).
        ref = amrstitch.render_image(mesh, view.camera(), tf, quality="reference").image
        err = {k: common.errors(fns[k]().image, ref) for k in ("ours full", "ours full spc 1")}
        for ghost in (False, True):
            key = "yt ghost" if ghost else "yt no-ghost"
            yv = common.YtView(plotfile, field, view, tf, ghost, threads)
            t = time.perf_counter()
            yv.build()
            setup[key + " setup"] = time.perf_counter() - t
            fns[key] = yv.render_raw
            err[key] = common.errors(yv.render(), ref)
        for fn in fns.values():  # warm-up (first calls allocate, page in)
            fn()
        raw = common.interleaved_times(fns, runs)
        med = {k: statistics.median(v) for k, v in raw.items()}
        low = {k + " min": min(v) for k, v in raw.items()}
        passes = [
            p.stats["seconds"] for p in amrstitch.render(mesh, view.camera(), tf, threads=threads)
        ]
        rows.append(
            dict(
                case=name,
                cells=h.num_cells,
                levels=h.num_levels,
                **med,
                **low,
                **setup,
                pass_seconds=passes,
                errors=err,
                alpha_mean=float(ref[..., 3].mean()),
            )
        )
    return rows


def print_speed(rows: list[dict], threads: int, runs: int, size: int) -> None:
    print(f"\n== speed: {size}x{size}, threads={threads}, median of {runs} interleaved runs ==")
    for r in rows:
        print(
            f"\n{r['case']}: {r['cells']} cells, {r['levels']} levels, "
            f"mean alpha of the image {r['alpha_mean']:.3f}"
        )
        for k in (
            "ours full",
            "ours full spc 1",
            "ours level-0 pass",
            "ours all passes",
            "yt no-ghost",
            "yt ghost",
        ):
            e = r["errors"].get(k)
            e_s = f"  vs reference RMSE {e[0]:.2e} max {e[1]:.2e}" if e else ""
            print(f"  {k:<22} {r[k] * 1e3:9.1f} ms  (min {r[k + ' min'] * 1e3:9.1f} ms){e_s}")
        print(f"  per-pass seconds (stats): {[round(s * 1e3, 1) for s in r['pass_seconds']]} ms")
        print(
            f"  setup: ours Mesh {r['ours Mesh'] * 1e3:.1f} ms, yt no-ghost "
            f"{r['yt no-ghost setup'] * 1e3:.1f} ms, yt ghost "
            f"{r['yt ghost setup'] * 1e3:.1f} ms"
        )
        for y in ("yt no-ghost", "yt ghost"):
            for ours in ("ours full", "ours full spc 1"):
                no_worse = all(
                    a <= b for a, b in zip(r["errors"][ours], r["errors"][y], strict=True)
                )
                print(
                    f"  ratio {y:<11} / {ours:<15}: {r[y] / r[ours]:7.1f}x median, "
                    f"{r[y + ' min'] / r[ours + ' min']:.1f}x min"
                    f"{'  (error no worse than yt)' if no_worse else ''}"
                )
        print(
            f"  ratio incl. setup (yt ghost)  : "
            f"{(r['yt ghost'] + r['yt ghost setup']) / (r['ours full'] + r['ours Mesh']):7.1f}x"
        )
        print(
            f"  ours full / level-0 pass      : {r['ours full'] / r['ours level-0 pass']:7.1f}x "
            f"median, {r['ours full min'] / r['ours level-0 pass min']:.1f}x min"
        )


def accuracy(threads: int, runs: int, size: int, tmp: Path) -> dict:
    h = generated.shell_hierarchy(48, 3)
    field = generated.blast_field
    plotfile = amrstitch.write_plotfile(h, tmp / "shell")
    view = common.oblique_view(h, size, size)
    tf = common.tf_for(h)
    box = common.bounding_box(h)
    truth = common.truth_image(field, box, view, tf, n=1024)
    small = view.resized(64, 64)
    conv = common.errors(
        common.truth_image(field, box, small, tf, n=1024),
        common.truth_image(field, box, small, tf, n=2048),
    )
    mesh = amrstitch.Mesh(h)
    coarse = amrstitch.Mesh(h, max_level=1)  # levels 0..1: a cheaper peer at yt's error
    cam = view.camera()
    ref = amrstitch.render_image(mesh, cam, tf, quality="reference", threads=threads).image
    fns = {
        "ours default (spc 2, linear)": lambda: amrstitch.render_image(
            mesh, cam, tf, threads=threads
        ),
        "ours spc 1, linear": lambda: amrstitch.render_image(
            mesh, cam, tf, samples_per_cell=1, threads=threads
        ),
        "ours spc 4, exact": lambda: amrstitch.render_image(
            mesh, cam, tf, samples_per_cell=4, mapping="exact", threads=threads
        ),
        "ours levels 0..1 only": lambda: amrstitch.render_image(coarse, cam, tf, threads=threads),
        "ours levels 0..1, spc 1": lambda: amrstitch.render_image(
            coarse, cam, tf, samples_per_cell=1, threads=threads
        ),
        "ours reference (spc 64, exact)": lambda: amrstitch.render_image(
            mesh, cam, tf, quality="reference", threads=threads
        ),
    }
    images = {k: fn().image for k, fn in fns.items()}
    yts = {}
    for ghost, ns in itertools.product((False, True), (10, 80)):
        key = f"yt {'ghost' if ghost else 'no-ghost'} (num_samples {ns})"
        yv = common.YtView(plotfile, h.field, view, tf, ghost, threads, num_samples=ns)
        yv.build()
        yts[key] = yv
        fns[key] = yv.render_raw
        images[key] = yv.render()
    raw = common.interleaved_times(fns, runs)
    med = {k: statistics.median(v) for k, v in raw.items()}
    res = {}
    for k, im in images.items():
        res[k] = dict(
            seconds=med[k],
            min_seconds=min(raw[k]),
            truth=common.errors(im, truth),
            vs_ours_ref=common.errors(im, ref),
        )
    # Each renderer against its own converged result (yt: 80 samples per cell).
    for ghost in ("no-ghost", "ghost"):
        res[f"yt {ghost} (num_samples 10)"]["vs_own_converged"] = common.errors(
            images[f"yt {ghost} (num_samples 10)"], images[f"yt {ghost} (num_samples 80)"]
        )
    res["ours default (spc 2, linear)"]["vs_own_converged"] = common.errors(
        images["ours default (spc 2, linear)"], ref
    )
    return dict(
        results=res,
        truth_convergence=conv,
        alpha_max=float(truth[..., 3].max()),
        cells=h.num_cells,
        boxes=[h.num_boxes(lv) for lv in range(h.num_levels)],
    )


def print_accuracy(acc: dict, threads: int, runs: int, size: int) -> None:
    print(
        f"\n== accuracy: generated shell, {acc['cells']} cells, boxes per level "
        f"{acc['boxes']}, {size}x{size}, threads={threads} =="
    )
    rmse, mx = acc["truth_convergence"]
    print(
        f"truth: n=1024 vs n=2048 samples per ray at 64x64: RMSE {rmse:.1e}, max {mx:.1e};"
        f" max alpha in the image {acc['alpha_max']:.3f}"
    )
    print(
        f"{'renderer':<34} {'ms':>8} {'min ms':>8} {'RMSE truth':>11} {'max truth':>10} "
        f"{'RMSE vs ref':>12} {'vs own conv':>12}"
    )
    res = acc["results"]
    for k, r in res.items():
        own = r.get("vs_own_converged")
        own_s = f"{own[0]:.2e}" if own else ""
        print(
            f"{k:<34} {r['seconds'] * 1e3:8.1f} {r['min_seconds'] * 1e3:8.1f} "
            f"{r['truth'][0]:11.2e} {r['truth'][1]:10.2e} "
            f"{r['vs_ours_ref'][0]:12.2e} {own_s:>12}"
        )
    ours = res["ours default (spc 2, linear)"]
    for ghost in ("no-ghost", "ghost"):
        y = res[f"yt {ghost} (num_samples 10)"]
        print(
            f"yt {ghost} (10) / ours default: time {y['seconds'] / ours['seconds']:.1f}x, "
            f"truth RMSE {y['truth'][0] / ours['truth'][0]:.2f}x"
        )
    # Equal accuracy: the fastest amrstitch setting whose truth RMSE and max are no worse
    # than the yt image's, against that yt image's time.
    mine = {k: r for k, r in res.items() if k.startswith("ours")}
    for k, y in res.items():
        if not k.startswith("yt"):
            continue
        ok = [
            r
            for r in mine.values()
            if r["truth"][0] <= y["truth"][0] and r["truth"][1] <= y["truth"][1]
        ]
        best = min(ok, key=lambda r: r["seconds"])
        name = next(n for n, r in mine.items() if r is best)
        print(f"at no worse error than {k}: {name}, {y['seconds'] / best['seconds']:.1f}x faster")


def check_orientation() -> None:
    """Rank all flips/transposes of yt's raw image against ours on an off-centre blob."""

    def blob(x, y, z):
        return 1.0 + 4 * np.exp(-((x - 0.7) ** 2 + 4 * (y - 0.35) ** 2 + (z - 0.6) ** 2) / 0.02)

    c = (np.arange(24) + 0.5) / 24
    v = blob(*np.meshgrid(c, c, c, indexing="ij"))
    h = amrstitch.Hierarchy.from_arrays((0, 0, 0), 1 / 24, [], [(0, (0, 0, 0), (23,) * 3, v)])
    with tempfile.TemporaryDirectory() as d:
        p = amrstitch.write_plotfile(h, Path(d) / "blob")
        view = common.oblique_view(h, 64, 48)
        tf = common.tf_for(h)
        ours = amrstitch.render_image(amrstitch.Mesh(h), view.camera(), tf).image
        raw = common.YtView(p, h.field, view, tf, False, 1).render_raw()
    ranking = []
    for r in range(4):
        for ops in itertools.permutations(("transpose", "flip_rows", "flip_cols"), r):
            im = common.to_our_layout(raw, ops)
            if im.shape == ours.shape:
                ranking.append((common.errors(im, ours)[0], ops))
    for e, ops in sorted(ranking)[:4]:
        print(f"RMSE {e:.2e}  {ops}")
    print("in use:", common.ORIENTATION)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="128x128, 3 runs")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--runs", type=int, default=None)
    ap.add_argument("--size", type=int, default=None)
    ap.add_argument("--check-orientation", action="store_true")
    ap.add_argument("--speed-only", action="store_true", help="skip the accuracy part")
    ap.add_argument("--accuracy-only", action="store_true", help="skip the speed part")
    args = ap.parse_args()
    if args.check_orientation:
        check_orientation()
        return
    size = args.size or (128 if args.quick else 512)
    runs = args.runs or (3 if args.quick else 5)
    print(
        f"threads={args.threads} (amrstitch threads=, yt VolumeSource.num_threads=; "
        f"cores on this machine: {os.cpu_count()})"
    )
    with tempfile.TemporaryDirectory() as d:
        if not args.accuracy_only:
            rows = speed(args.threads, runs, size, Path(d))
            print_speed(rows, args.threads, runs, size)
        if args.speed_only:
            return
        acc = accuracy(args.threads, runs, size, Path(d))
        print_accuracy(acc, args.threads, runs, size)


if __name__ == "__main__":
    main()
