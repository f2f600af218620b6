"""Renderer benchmark: amrstitch against yt 4.4 at 512x512, and accuracy against an
analytic truth.

    PYTHONPATH=native/python .venv/bin/python bench/bench_render.py [--size 512] [--threads 0]

Speed: for each shared dataset, the same hierarchy (same boxes, same cell-centred
values) goes to both renderers with the same plane-parallel camera (yt's default view:
along -(1, 1, 1) over the whole domain), a viridis colour ramp over the same value range,
the same image size, and the same number of threads (yt's OpenMP sampler also uses
every core by default). yt samples 10 points per cell (its default); amrstitch is timed
at its default 2 and at 10 samples per cell. yt runs
with and without ghost zones. Printed: seconds and yt / amrstitch time ratios for the
complete image, the level-0 pass and the progressive top-down sequence.

Accuracy: a generated two-level hierarchy holds an analytic field; the truth integrates
the analytic field itself along each ray (clipped exactly to the level-0 dual box,
midpoint rule to convergence) with the same emission-absorption model, and the image
error (RMSE and max over premultiplied RGBA) is printed per samples_per_cell and mapping
against both the truth and amrstitch's converged reference.

For the accuracy case yt gets our transfer function expressed in its own model
(back-to-front first-order steps, dt in units of the camera depth, colour tables weighted
by the alpha table: alpha_yt = tau * depth, rgb_yt = C; 256 bins) and the same view, and
is scored against the same truth. yt samples 10 points per cell.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

import amrstitch

ROOT = Path(__file__).resolve().parents[1]
DATA = [ROOT.parent / "shared" / "data", Path("/work/shared/data")]
FILES = [
    "amrclaw/euler_3d_radial_r22/fort.q0003",
    "amrex/plt2_F",
    "amrex/plt_eb_3d",
]
# A viridis-like colour table with a rising opacity ramp.
TABLE = np.array(
    [
        [0.27, 0.00, 0.33, 0.00],
        [0.23, 0.32, 0.55, 0.15],
        [0.13, 0.57, 0.55, 0.35],
        [0.37, 0.79, 0.38, 0.60],
        [0.99, 0.91, 0.14, 0.85],
    ]
)


def data_file(name: str) -> Path:
    for d in DATA:
        if (d / name).exists():
            return d / name
    raise FileNotFoundError(name)


def timed(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def yt_dataset(h: amrstitch.Hierarchy):
    import yt

    grids = []
    o = np.array(h.origin)
    for level in range(h.num_levels):
        dx = np.array(h.dx(level))
        for b, (lo, hi) in enumerate(h.boxes(level)):
            grids.append(
                dict(
                    left_edge=o + lo * dx,
                    right_edge=o + (hi + 1) * dx,
                    level=level,
                    dimensions=hi - lo + 1,
                    value=np.ascontiguousarray(h.data(level, b)),
                )
            )
    lo, hi = (np.array(v) for v in h.domain(0))
    dx0 = np.array(h.dx(0))
    bbox = np.array([o + lo * dx0, o + (hi + 1) * dx0]).T
    ratios = h.ratios
    return yt.load_amr_grids(grids, hi - lo + 1, bbox=bbox, refine_by=ratios[0] if ratios else 2)


def bench_dataset(name: str, size: int, threads: int, repeats: int) -> dict:
    import yt

    yt.set_log_level(40)
    h = amrstitch.load(data_file(name))
    v0, v1 = h.value_range
    ds = yt_dataset(h)
    sc = yt.create_scene(ds, ("stream", "value"))
    src = sc[0]
    # yt's own API for a viridis ramp over the same range (its renderer has no early ray
    # termination, so its time does not depend on the opacities).
    ytf = yt.ColorTransferFunction((v0, v1), grey_opacity=True)
    ytf.map_to_colormap(v0, v1, colormap="viridis")
    src.set_transfer_function(ytf)
    src.set_log(False)
    cam = sc.camera
    cam.resolution = (size, size)
    # amrstitch with yt's own view: plane-parallel, same position, focus, up and width.
    pos = np.asarray(cam.position.to("code_length"))
    focus = np.asarray(cam.focus.to("code_length"))
    up = np.asarray(cam.north_vector)
    width = float(cam.width[1].to("code_length"))
    camera = amrstitch.Camera.orthographic(pos, focus, up, width, size, size)
    ext = float(np.max(np.asarray(ds.domain_width.to("code_length"))))
    tf = amrstitch.TransferFunction(TABLE, v0, v1, unit=ext / 10)
    t0 = time.perf_counter()
    mesh = amrstitch.Mesh(h)
    t_mesh = time.perf_counter() - t0

    out = {"name": name, "cells": h.num_cells, "mesh_s": t_mesh}

    def ours(spc: int, progressive: bool = False):
        return list(
            amrstitch.render(
                mesh, camera, tf, samples_per_cell=spc, threads=threads, progressive=progressive
            )
        )

    out["ours_final_s"] = timed(lambda: ours(2), repeats)
    out["ours_final_10spc_s"] = timed(lambda: ours(10), repeats)
    passes = ours(2, progressive=True)
    out["ours_level0_s"] = passes[0].stats["seconds"]
    out["ours_progressive_s"] = sum(p.stats["seconds"] for p in passes)
    out["unchained"] = [p.stats["unchained_pixels"] for p in passes]
    out["peak_segment_bytes"] = max(p.stats["peak_segment_bytes"] for p in passes)
    for ghost in (False, True):
        src.set_use_ghost_zones(ghost)
        out[f"yt_ghost_{ghost}_s"] = timed(sc.render, max(1, repeats - 1))
    return out


def analytic_case(n0: int = 24):
    """Two levels of a smooth field; returns (hierarchy, field function)."""

    def f(x, y, z):
        r2 = (x - 0.55) ** 2 + (y - 0.45) ** 2 + (z - 0.5) ** 2
        return np.exp(-r2 / 0.03) + 0.3 * np.sin(6 * x) * np.cos(5 * y)

    dx0 = 1.0 / n0
    boxes = []
    layout = ((0, (0,) * 3, (n0 - 1,) * 3, dx0), (1, (16,) * 3, (31,) * 3, dx0 / 2))
    for level, lo, hi, dx in layout:
        ax = [(np.arange(lo[a], hi[a] + 1) + 0.5) * dx for a in range(3)]
        x, y, z = np.meshgrid(*ax, indexing="ij")
        boxes.append((level, lo, hi, f(x, y, z)))
    return amrstitch.Hierarchy.from_arrays((0, 0, 0), dx0, [2], boxes), f


def truth_image(camera, tf, f, lo, hi, steps: int = 4000) -> np.ndarray:
    W, H = camera.width, camera.height
    img = np.zeros((H, W, 4))
    rays = [camera.ray(x, y) for y in range(H) for x in range(W)]
    o = np.array([r[0] for r in rays])
    d = np.array([r[1] for r in rays])
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (lo - o) / d, (hi - o) / d
    ta = np.maximum(np.nanmax(np.minimum(t1, t2), axis=1), 0)
    tb = np.nanmin(np.maximum(t1, t2), axis=1)
    out = img.reshape(-1, 4)
    for k in np.nonzero(tb > ta)[0]:
        dt = (tb[k] - ta[k]) / steps
        t = ta[k] + (np.arange(steps) + 0.5) * dt
        p = o[k] + t[:, None] * d[k]
        c = tf(f(p[:, 0], p[:, 1], p[:, 2]))
        op = -np.expm1(dt / tf.unit * np.log1p(-np.minimum(c[:, 3], 1 - 1e-16)))
        T = np.concatenate([[1.0], np.cumprod(1 - op)[:-1]])
        out[k, :3] = (T[:, None] * op[:, None] * c[:, :3]).sum(0)
        out[k, 3] = 1 - T[-1] * (1 - op[-1])
    return img


def yt_matched(h, tf, size: int, depth: float):
    """yt scene over h whose transfer function is ours in yt's model: back-to-front
    first-order steps, dt in units of the camera depth width[2], colour tables weighted
    by the alpha table. So alpha_yt = tau * depth and rgb_yt = C (emission C * tau)."""
    import yt

    yt.set_log_level(40)
    v0, v1 = h.value_range
    ds = yt_dataset(h)
    sc = yt.create_scene(ds, ("stream", "value"))
    src = sc[0]
    src.set_log(False)  # before the transfer function: set_log rebuilds the default one
    xs = np.linspace(v0, v1, 256)
    rgba = tf(xs)
    tau = -np.log1p(-np.minimum(rgba[:, 3], 1 - 1e-15)) / tf.unit
    ytf = yt.ColorTransferFunction((v0, v1), nbins=256, grey_opacity=True)
    for ch, vals in enumerate([rgba[:, 0], rgba[:, 1], rgba[:, 2], tau * depth]):
        ytf.funcs[ch].y[:] = vals
    src.set_transfer_function(ytf)
    cam = sc.camera
    cam.resolution = (size, size)
    return ds, sc, src, cam  # keep ds alive: yt holds only weak references to it


def best_orientation(im: np.ndarray, target: np.ndarray) -> np.ndarray:
    """yt's image axes differ from ours; pick the flip/transpose that matches."""
    best = None
    for t in range(8):
        x = im[::-1] if t & 1 else im
        x = x[:, ::-1] if t & 2 else x
        x = x.transpose(1, 0, 2) if t & 4 else x
        e = float(np.sqrt(np.mean((x - target) ** 2)))
        if best is None or e < best[0]:
            best = (e, x)
    return best[1]


def accuracy(size: int, threads: int, unit: float = 0.1) -> list[dict]:
    h, f = analytic_case()
    mesh = amrstitch.Mesh(h)
    lo, hi = np.full(3, 0.5 / 24), np.full(3, 23.5 / 24)
    v0, v1 = h.value_range
    tf = amrstitch.TransferFunction(TABLE, v0, v1, unit=unit)
    depth = 3.0
    ds, sc, src, cam = yt_matched(h, tf, size, depth)
    cam.width = cam.width.uq * np.array([1.2, 1.2, depth])  # deep enough for the volume
    pos = np.asarray(cam.position.to("code_length"))
    focus = np.asarray(cam.focus.to("code_length"))
    up = np.asarray(cam.north_vector)
    camera = amrstitch.Camera.orthographic(pos, focus, up, 1.2, size, size)
    truth = truth_image(camera, tf, f, lo, hi)
    ref = amrstitch.render_image(mesh, camera, tf, quality="reference", threads=threads).image

    def row(label, spc, sec, img):
        return dict(
            mapping=label,
            spc=spc,
            seconds=sec,
            rmse_truth=float(np.sqrt(np.mean((img - truth) ** 2))),
            max_truth=float(np.abs(img - truth).max()),
            rmse_ref=float(np.sqrt(np.mean((img - ref) ** 2))),
            max_ref=float(np.abs(img - ref).max()),
        )

    rows = []
    for mapping in ("linear", "exact"):
        for spc in (1, 2, 4, 8, 16):
            t = time.perf_counter()
            img = amrstitch.render_image(
                mesh, camera, tf, samples_per_cell=spc, mapping=mapping, threads=threads
            ).image
            rows.append(row(mapping, spc, time.perf_counter() - t, img))
    rows.append(row("reference", 64, float("nan"), ref))
    for ghost in (False, True):
        src.set_use_ghost_zones(ghost)
        t = time.perf_counter()
        im = np.asarray(sc.render()).astype(float)
        sec = time.perf_counter() - t
        rows.append(row(f"yt ghost={ghost}", 10, sec, best_orientation(im, truth)))
    del ds
    return rows


def memory_hd(threads: int) -> None:
    """Peak segment memory of a progressive 1920x1080 render of AMRClaw frame 3."""
    import resource

    h = amrstitch.load(data_file(FILES[0]))
    mesh = amrstitch.Mesh(h)
    lo, hi = (np.array(v) for v in h.domain(0))
    dx, o = np.array(h.dx(0)), np.array(h.origin)
    lo, hi = o + (lo + 0.5) * dx, o + (hi + 0.5) * dx
    c, ext = (lo + hi) / 2, float(np.max(hi - lo))
    v0, v1 = h.value_range
    tf = amrstitch.TransferFunction(TABLE, v0, v1, unit=ext / 10)
    eye = c + np.array([1.3, -1.7, 1.1]) * ext
    camera = amrstitch.Camera.look_at(eye, c, (0, 0, 1), 35, 1920, 1080)
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print("\n1920x1080, AMRClaw frame 3, top-down")
    print("levels | seconds | segments | peak segment MB | bins MB | unchained")
    for p in amrstitch.render(mesh, camera, tf, threads=threads):
        s = p.stats
        print(
            f"{p.levels} | {s['seconds']:.2f} | {s['segments']} | "
            f"{s['peak_segment_bytes'] / 1e6:.2f} | {s['bin_bytes'] / 1e6:.2f} | "
            f"{s['unchained_pixels']}"
        )
    rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(f"max RSS growth {(rss1 - rss0) / 1024:.0f} MB (the float32 images are 33 MB each)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--accuracy-size", type=int, default=128)
    ap.add_argument(
        "--unit", type=float, default=0.1, help="opacity unit of the accuracy case (world units)"
    )
    ap.add_argument("--skip-yt", action="store_true")
    ap.add_argument("--hd", action="store_true", help="also the 1920x1080 memory run")
    args = ap.parse_args()
    if not args.skip_yt:
        print(f"speed at {args.size}x{args.size}, threads={args.threads or 'all'}")
        hdr = "dataset | ours final (2 spc) | ours 10 spc | level-0 pass | progressive"
        hdr += " | yt | yt+ghost | yt/ours | yt+ghost/ours | final/level-0 | unchained"
        print(hdr + " | peak seg MB")
        for name in FILES:
            r = bench_dataset(name, args.size, args.threads, args.repeats)
            yt0, yt1 = r["yt_ghost_False_s"], r["yt_ghost_True_s"]
            print(
                f"{name} | {r['ours_final_s']:.3f} | {r['ours_final_10spc_s']:.3f} | "
                f"{r['ours_level0_s']:.3f} | {r['ours_progressive_s']:.3f} | {yt0:.3f} | "
                f"{yt1:.3f} | {yt0 / r['ours_final_s']:.1f} | {yt1 / r['ours_final_s']:.1f} | "
                f"{r['ours_final_s'] / r['ours_level0_s']:.1f} | {r['unchained']} | "
                f"{r['peak_segment_bytes'] / 1e6:.2f}"
            )
    print(f"\naccuracy at {args.accuracy_size}^2, opacity unit {args.unit} (premultiplied RGBA)")
    print("renderer/mapping | samples/cell | seconds | RMSE truth | max truth | RMSE ref | max ref")
    for r in accuracy(args.accuracy_size, args.threads, args.unit):
        print(
            f"{r['mapping']} | {r['spc']} | {r['seconds']:.3f} | {r['rmse_truth']:.2e} | "
            f"{r['max_truth']:.2e} | {r['rmse_ref']:.2e} | {r['max_ref']:.2e}"
        )
    if args.hd:
        memory_hd(args.threads)


if __name__ == "__main__":
    main()
