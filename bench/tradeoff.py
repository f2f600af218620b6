"""Speed against accuracy of the renderer's quality knobs (issue 7).

Cases: (a) the shared AMRClaw frame 3 (density), (b) a generated three-level shell
hierarchy (bench/generated.py, 48^3 base, 969 boxes) holding an analytic field, whose
true image is the field itself integrated along each ray (common.truth_image), (c) the
same shell under a sharp transfer function (two opacity bands 1/100 of the value range
wide, iso-surface-like: the case pre-integration is for), against the reference.

Knobs: samples_per_cell 1..32 with mapping "linear" and "exact"; integration
"preintegrated" with 1..32 pieces per cell crossing (exact mapping); image size; levels
rendered (Mesh(h, max_level=k)) and the progressive passes of one top-down render (time
to pass k); tile_size. Peers: yt 4.4 with and without ghost zones (num_samples 3 and
10), same process, same data (through a plotfile), same camera / transfer function /
size / threads (bench/common.py explains how yt is matched).

Errors: RMSE and max over premultiplied RGBA against amrstitch's converged reference
(quality="reference": 64 samples per cell, exact mapping) at the same image size, and
for (b) against the analytic truth. Times: median of interleaved runs, one thread count.

    PYTHONPATH=native/python .venv/bin/python bench/tradeoff.py [--quick] [--threads 2]

Writes bench/results/tradeoff.csv and bench/results/tradeoff_*.png.
"""

from __future__ import annotations

import argparse
import csv
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
import matplotlib  # noqa: E402
import numpy as np  # noqa: E402

import amrstitch  # noqa: E402

import common  # noqa: E402
import generated  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

SPC = (1, 2, 4, 8, 16, 32)
DEFAULT = dict(samples_per_cell=2, mapping="linear", integration="samples", tile_size=32)
# The knobs of a setting, as its CSV columns.
SETTING_KEYS = (
    "samples_per_cell",
    "mapping",
    "integration",
    "max_level",
    "tile_size",
    "yt_num_samples",
)
# Quadrature knobs swept over SPC: curve name, settings beside samples_per_cell.
QUADRATURE = (
    ("samples_per_cell (linear)", dict(mapping="linear")),
    ("samples_per_cell (exact)", dict(mapping="exact")),
    ("pieces per cell (preintegrated, exact)", dict(mapping="exact", integration="preintegrated")),
)
FIELDS = [
    "case",
    "knob",
    "label",
    "renderer",
    "size",
    *SETTING_KEYS,
    "threads",
    "runs",
    "median_s",
    "min_s",
    "rmse_ref",
    "max_ref",
    "rmse_truth",
    "max_truth",
]


class Setting:
    def __init__(self, knob: str, label: str, fn, size: int, **info) -> None:
        self.knob, self.label, self.fn, self.size, self.info = knob, label, fn, size, info
        self.image = None


def ours(mesh, view, tf, threads, **kw):
    cam = view.camera()
    return lambda: amrstitch.render_image(mesh, cam, tf, threads=threads, **kw).image


def settings_for(h, mesh, plotfile, view, tf, threads, sizes, quick, yt_samples):
    s = []
    for knob, extra in QUADRATURE:
        for spc in SPC:
            kw = dict(DEFAULT, samples_per_cell=spc, **extra)
            s.append(
                Setting(knob, f"{spc}", ours(mesh, view, tf, threads, **kw), view.width_px, **kw)
            )
    for ts in (8, 16, 64, 128):
        kw = dict(DEFAULT, tile_size=ts)
        s.append(
            Setting("tile_size", f"{ts}", ours(mesh, view, tf, threads, **kw), view.width_px, **kw)
        )
    for k in range(h.num_levels - 1):
        m = amrstitch.Mesh(h, max_level=k)
        s.append(
            Setting(
                "levels (Mesh max_level)",
                f"0..{k}",
                ours(m, view, tf, threads),
                view.width_px,
                max_level=k,
                **DEFAULT,
            )
        )
    for size in sizes:
        v = view.resized(size, size)
        s.append(Setting("image size", f"{size}", ours(mesh, v, tf, threads), size, **DEFAULT))
    for ghost in (False, True):
        for ns in yt_samples:
            yv = common.YtView(plotfile, h.field, view, tf, ghost, threads, num_samples=ns)
            yv.build()
            knob = "yt 4.4 ghost zones" if ghost else "yt 4.4 no ghost zones"
            s.append(Setting(knob, f"{ns}", yv.render, view.width_px, yt_num_samples=ns))
    return s


def progressive(mesh, view, tf, threads, runs):
    """Cumulative time to each pass of one top-down render, and the pass images."""
    times, images = None, None
    for _ in range(runs):
        t0 = time.perf_counter()
        ts, ims = [], []
        for p in amrstitch.render(mesh, view.camera(), tf, threads=threads):
            ts.append(time.perf_counter() - t0)
            ims.append(p.image)
        times = (
            [[t] for t in ts]
            if times is None
            else [a + [t] for a, t in zip(times, ts, strict=True)]
        )
        images = ims
    return [statistics.median(t) for t in times], [min(t) for t in times], images


def sharp_tf(h: amrstitch.Hierarchy) -> amrstitch.TransferFunction:
    """tf_for's range, colours and unit with opacity in two narrow bands only (at 40 %
    and 70 % of the range, Gaussian, 1/100 of it wide): shells like iso-surfaces."""
    base = common.tf_for(h)
    s = np.linspace(0.0, 1.0, 1024)
    rgba = np.asarray(base.rgba, float)
    rgba = np.stack([np.interp(s, np.linspace(0, 1, len(rgba)), rgba[:, k]) for k in range(4)], 1)
    bands = np.exp(-(((s - 0.4) / 0.01) ** 2)) + np.exp(-(((s - 0.7) / 0.01) ** 2))
    rgba[:, 3] = np.clip(0.9 * bands, 0.0, 0.9)
    return amrstitch.TransferFunction(rgba, base.vmin, base.vmax, "linear", base.unit)


def run_case(name, h, field, threads, runs, main_size, sizes, quick, tmp, yt_samples, tf=None):
    print(
        f"\n== {name}: {h.num_cells} cells, {h.num_levels} levels, main size "
        f"{main_size}, threads={threads}, median of {runs} interleaved runs ==",
        flush=True,
    )
    plotfile = amrstitch.write_plotfile(h, tmp / name)
    view = common.oblique_view(h, main_size, main_size)
    tf = tf or common.tf_for(h)
    mesh = amrstitch.Mesh(h)
    box = common.bounding_box(h)
    refs, truths = {}, {}
    ref_seconds = 0.0
    for size in {main_size, *sizes}:
        v = view.resized(size, size)
        t = time.perf_counter()
        refs[size] = amrstitch.render_image(
            mesh, v.camera(), tf, quality="reference", threads=threads
        ).image
        if size == main_size:
            ref_seconds = time.perf_counter() - t
        if field is not None:
            truths[size] = common.truth_image(field, box, v, tf, n=1024)
    settings = settings_for(h, mesh, plotfile, view, tf, threads, sizes, quick, yt_samples)
    ref_setting = Setting(
        "reference",
        "64 exact",
        ours(mesh, view, tf, threads, quality="reference"),
        main_size,
        samples_per_cell=64,
        mapping="exact",
    )
    for st in settings:
        st.image = st.fn()  # warm-up; keeps the image
    raw = common.interleaved_times({id(st): st.fn for st in settings}, runs)
    med = {k: statistics.median(v) for k, v in raw.items()}
    low = {k: min(v) for k, v in raw.items()}
    # The reference is timed once (it is slow and only a marker on the plots).
    ref_setting.image = refs[main_size]
    med[id(ref_setting)] = low[id(ref_setting)] = ref_seconds
    settings.append(ref_setting)
    pt, pmin, pims = progressive(mesh, view, tf, threads, runs)
    for k, (t, im) in enumerate(zip(pt, pims, strict=True)):
        st = Setting(
            "progressive pass (time to pass)", f"pass {k}", None, main_size, max_level=k, **DEFAULT
        )
        st.image = im
        med[id(st)] = t
        low[id(st)] = pmin[k]
        settings.append(st)
    rows = []
    for st in settings:
        row = dict(
            case=name,
            knob=st.knob,
            label=st.label,
            size=st.size,
            threads=threads,
            runs=runs,
            median_s=med[id(st)],
            min_s=low[id(st)],
            renderer="yt" if st.knob.startswith("yt") else "amrstitch",
        )
        row.update({k: st.info.get(k, "") for k in SETTING_KEYS})
        row["rmse_ref"], row["max_ref"] = common.errors(st.image, refs[st.size])
        if field is not None:
            row["rmse_truth"], row["max_truth"] = common.errors(st.image, truths[st.size])
        rows.append(row)
        print(
            f"  {st.knob:<34} {st.label:>9} {row['median_s'] * 1e3:9.1f} ms  "
            f"RMSE/ref {row['rmse_ref']:.2e} max/ref {row['max_ref']:.2e}"
            + (
                f"  RMSE/truth {row['rmse_truth']:.2e} max/truth {row['max_truth']:.2e}"
                if field is not None
                else ""
            ),
            flush=True,
        )
    return rows


def pareto(rows, key, tkey="median_s"):
    """Rows not dominated in (time, error) among the same case and image size."""
    pts = sorted(rows, key=lambda r: (r[tkey], r[key]))
    front, best = [], float("inf")
    for r in pts:
        if r[key] < best:
            front.append(r)
            best = r[key]
    return front


def plot(rows, case, key, path, title):
    rs = [r for r in rows if r["case"] == case and r.get(f"rmse_{key}", "") != ""]
    main = max(int(r["size"]) for r in rs if r["knob"].startswith("samples"))
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.2))
    markers = "osD^v<>ph*"
    for ax, metric in zip(axes, (f"rmse_{key}", f"max_{key}"), strict=True):
        knobs = list(dict.fromkeys(r["knob"] for r in rs))
        for i, knob in enumerate(knobs):
            pts = [r for r in rs if r["knob"] == knob and r[metric] > 0]
            if not pts:
                continue
            xs = [r["median_s"] for r in pts]
            ys = [r[metric] for r in pts]
            style = "--" if knob.startswith("yt") else "-"
            ax.loglog(xs, ys, style, marker=markers[i % len(markers)], label=knob)
            for r in pts:
                ax.annotate(
                    r["label"],
                    (r["median_s"], r[metric]),
                    fontsize=6,
                    xytext=(2, 2),
                    textcoords="offset points",
                )
        d = [r for r in rs if r["knob"] == "samples_per_cell (linear)" and r["label"] == "2"]
        if d and d[0][metric] > 0:
            ax.scatter(
                [d[0]["median_s"]],
                [d[0][metric]],
                s=160,
                facecolors="none",
                edgecolors="k",
                zorder=5,
                label="default (spc 2, linear)",
            )
        ax.set_xlabel(f"median render time [s] ({rs[0]['threads']} threads)")
        ax.set_ylabel(
            f"{metric.split('_')[0].upper()} vs {'reference' if key == 'ref' else 'analytic truth'}"
            " (premultiplied RGBA)"
        )
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(f"{title} (main image {main}x{main})")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="128x128 main size, 2 runs")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--runs", type=int, default=None)
    ap.add_argument("--out", default=str(common.RESULTS))
    args = ap.parse_args()
    runs = args.runs or (2 if args.quick else 3)
    main_size = 128 if args.quick else 256
    sizes = (64, 128, 256) if args.quick else (128, 256, 512)
    yt_samples = (10,) if args.quick else (3, 10)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        shell = generated.shell_hierarchy(48, 3)
        cases = [
            ("amrclaw_frame3", amrstitch.load(common.SHARED["amrclaw_frame3"][0], "density"), None),
            ("shell_analytic", shell, generated.blast_field),
            ("shell_sharp", shell, None),
        ]
        for name, hierarchy, field in cases:
            rows += run_case(
                name,
                hierarchy,
                field,
                args.threads,
                runs,
                main_size,
                sizes,
                args.quick,
                tmp,
                yt_samples,
                tf=sharp_tf(hierarchy) if name == "shell_sharp" else None,
            )
    with open(out / "tradeoff.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in FIELDS})
    plot(
        rows,
        "amrclaw_frame3",
        "ref",
        out / "tradeoff_amrclaw_frame3.png",
        "AMRClaw frame 3: error vs amrstitch reference",
    )
    plot(
        rows,
        "shell_analytic",
        "ref",
        out / "tradeoff_shell_ref.png",
        "generated shell: error vs amrstitch reference",
    )
    plot(
        rows,
        "shell_analytic",
        "truth",
        out / "tradeoff_shell_truth.png",
        "generated shell: error vs analytic truth",
    )
    plot(
        rows,
        "shell_sharp",
        "ref",
        out / "tradeoff_shell_sharp.png",
        "generated shell, sharp transfer function: error vs amrstitch reference",
    )
    for case, key in (
        ("amrclaw_frame3", "rmse_ref"),
        ("shell_analytic", "rmse_ref"),
        ("shell_analytic", "rmse_truth"),
        ("shell_sharp", "rmse_ref"),
    ):
        rs = [
            r
            for r in rows
            if r["case"] == case and r["size"] == main_size and r["knob"] not in ("reference",)
        ]
        for tkey in ("median_s", "min_s"):
            print(f"\nPareto front ({case}, {key}, {main_size}x{main_size}, time {tkey}):")
            for r in pareto(rs, key, tkey):
                print(f"  {r['knob']:<34} {r['label']:>9} {r[tkey] * 1e3:9.1f} ms  {r[key]:.2e}")
    print(f"\nwrote {out / 'tradeoff.csv'} and tradeoff_*.png")


if __name__ == "__main__":
    main()
