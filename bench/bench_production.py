"""amrstitch against yt 4.4 on production-shaped hierarchies (issue 16).

Cases: generated hierarchies of 3.7M cells (833 boxes) and 40M cells (9,257 boxes),
three levels, ratios 2 then 4, with structure at every level (generated.production_*),
and the shared datasets of bench_vs_yt.py. For each image size and thread count, in one
process and interleaved (medians): amrstitch's complete progressive render at the Python
API's default quality (every pass, what a user waits for), its final pass alone
(progressive=False), and yt volume rendering (default no ghost zones; with ghost zones
where asked) on the same data (a plotfile by amrstitch.write_plotfile), camera, transfer
function, image size and threads. Also:

- the error of each image against the analytic truth (generated cases; common.truth_image);
- amrstitch's sample rate per core (shaded ray-cell crossings x samples_per_cell over the
  pass's own seconds x threads) against the machine's limit for a coherent
  trilinear-sample-and-composite loop (bench/sample_loop.cpp, built here with the core's
  Release flags: scalar, auto-vectorised, 16-wide vector extensions, and -march=native);
- the peak RSS of each side, each in a child process of its own that loads the plotfile,
  builds and renders once (yt's child runs under an address-space limit, so a case yt
  cannot hold is reported with the reason instead of taking the machine down).

    PYTHONPATH=native/python .venv/bin/python bench/bench_production.py \\
        [--quick] [--cases gen_3.7M plt2_F] [--sizes 512 1920x1080] [--threads 1 2]

Results accumulate per image size in bench/results/bench_production_<size>.json (one
row per case and thread count, each with the commit it measured); every run rewrites
bench_production_<size>.txt and .png from them.
"""

from __future__ import annotations

import argparse
import inspect
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
import numpy as np  # noqa: E402

# yt's OpenMP threads spin at every barrier by default; on this shared 2-core machine
# that made a 2-thread yt render 60x slower than 1 thread (20 s against 0.32 s, 0.36 s
# passive). Set before yt's libgomp loads; amrstitch's own pool does not use OpenMP.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import amrstitch  # noqa: E402

import common  # noqa: E402
import generated  # noqa: E402

HERE = Path(__file__).resolve().parent
GENERATED = ("gen_3.7M", "gen_40M")
DEFAULT_CASES = (*GENERATED, *common.SHARED)


# ------------------------------------------------------------------ the machine's limit
def sample_loop_limits() -> dict:
    """Samples per second of one core in sample_loop.cpp, per build and kernel (best of
    three runs of each binary, the binaries interleaved)."""
    cxx = os.environ.get("CXX") or shutil.which("c++") or shutil.which("g++")
    if cxx is None:
        return {"error": "no C++ compiler found (CXX, c++, g++)"}
    # CMake's Release flags and the core's -ffp-contract=off; the core's headers for the
    # renderer's own series
    base = [cxx, "-std=c++17", "-O3", "-DNDEBUG", "-ffp-contract=off", "-Wno-psabi"]
    base += ["-I", str(HERE.parent / "native" / "src")]
    builds = {
        "portable, no auto-vectorisation": ["-fno-tree-vectorize", "-fno-tree-slp-vectorize"],
        "portable (x86-64 baseline)": [],
        "-march=native": ["-march=native"],
    }
    out: dict = {
        "compiler": subprocess.run(
            [cxx, "--version"], capture_output=True, text=True
        ).stdout.splitlines()[0]
    }
    with tempfile.TemporaryDirectory() as d:
        exes = {}
        for name, flags in builds.items():
            exe = Path(d) / f"loop{len(exes)}"
            subprocess.run(
                [*base, *flags, str(HERE / "sample_loop.cpp"), "-o", str(exe)], check=True
            )
            exes[name] = exe
        rates: dict = {}
        for _ in range(3):
            for name, exe in exes.items():
                lines = subprocess.run([str(exe)], capture_output=True, text=True, check=True)
                for line in lines.stdout.split("\n"):
                    if line.strip():
                        kernel, samples, sec, _ = line.split()
                        key = f"{kernel} [{name}]"
                        rates[key] = max(rates.get(key, 0.0), float(samples) / float(sec))
    out["rates"] = rates
    return out


# ------------------------------------------------------------------------- the cases
def load_case(name: str, tmp: Path):
    """(hierarchy, analytic field or None, plotfile for yt and the memory children)."""
    if name in generated.PRODUCTION:
        h = generated.production_hierarchy(name)
        return h, generated.production_field, amrstitch.write_plotfile(h, tmp / name)
    path, field = common.SHARED[name]
    h = amrstitch.load(path, field)
    plotfile = path
    if path.name.startswith("fort."):  # yt has no AMRClaw 3D reader
        plotfile = amrstitch.write_plotfile(h, tmp / name)
    return h, None, plotfile


def parse_size(s: str) -> tuple[int, int]:
    w, _, h = s.partition("x")
    return int(w), int(h or w)


def save_scene(path: Path, view: common.View, tf: amrstitch.TransferFunction) -> None:
    x = np.linspace(tf.vmin, tf.vmax, 4096)
    np.savez(
        path,
        eye=view.eye,
        target=view.target,
        up=view.up,
        geom=[view.height, view.width_px, view.height_px, view.depth],
        rgba=tf(x),
        vmin=tf.vmin,
        vmax=tf.vmax,
        unit=tf.unit,
    )


def load_scene(path: Path) -> tuple[common.View, amrstitch.TransferFunction]:
    z = np.load(path)
    height, w, hp, depth = z["geom"]
    view = common.View(z["eye"], z["target"], z["up"], float(height), int(w), int(hp), float(depth))
    tf = amrstitch.TransferFunction(
        z["rgba"], float(z["vmin"]), float(z["vmax"]), "linear", float(z["unit"])
    )
    return view, tf


# ------------------------------------------------------------------ memory children
def memory_child(side: str, plotfile: str, field: str, scene: str, threads: int) -> None:
    """Runs in a child process: load, build, render once; prints one JSON line."""
    view, tf = load_scene(Path(scene))
    base = common.proc_status_kb("VmRSS")
    t = time.perf_counter()
    if side == "ours":
        h = amrstitch.load(plotfile, field)
        mesh = amrstitch.Mesh(h)
        list(amrstitch.render(mesh, view.camera(), tf, threads=threads))
    else:
        yv = common.YtView(Path(plotfile), field, view, tf, side == "yt ghost", threads)
        yv.build()
        yv.render_raw()
    peak = common.proc_status_kb("VmHWM")
    print(
        json.dumps(
            {
                "peak_mb": peak / 1024,
                "import_mb": base / 1024,
                "probe": "VmHWM",
                "seconds": time.perf_counter() - t,
            }
        )
    )


def measure_memory(
    side: str,
    plotfile: Path,
    field: str,
    scene: Path,
    threads: int,
    limit_gb: float,
    timeout_s: float,
) -> dict:
    """Peak RSS of `side` in a fresh process; on failure the reason, exactly."""
    cmd = [
        sys.executable,
        __file__,
        "--memory-child",
        side,
        str(plotfile),
        field,
        str(scene),
        str(threads),
    ]

    def limit():  # address space, not RSS: the closest limit the kernel enforces
        b = int(limit_gb * 2**30)
        resource.setrlimit(resource.RLIMIT_AS, (b, b))

    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s, preexec_fn=limit)
    except subprocess.TimeoutExpired:
        return {"error": f"did not finish one load + build + render in {timeout_s:.0f} s"}
    if p.returncode != 0:
        tail = (p.stderr.strip().splitlines() or ["(no message)"])[-1]
        return {
            "error": f"exit {p.returncode} under a {limit_gb:g} GiB address-space "
            f"limit: {tail[:200]}"
        }
    return json.loads(p.stdout.strip().splitlines()[-1])


# ----------------------------------------------------------------------- measurement
def pass_rate(stats: list[dict], spc: int, threads: int, cpu_s: float) -> dict:
    """Samples per second per core by the passes' own wall seconds, and per CPU second
    of the process (what the load of other jobs on a shared machine does not change)."""
    samples = sum(s["shaded_crossings"] for s in stats) * spc
    seconds = sum(s["seconds"] for s in stats)
    return {
        "samples": samples,
        "crossings": sum(s["cell_crossings"] for s in stats),
        "seconds": seconds,
        "cpu_s": cpu_s,
        "per_core": samples / (seconds * threads) if seconds > 0 else float("nan"),
        "per_cpu_s": samples / cpu_s if cpu_s > 0 else float("nan"),
    }


def cpu_timed(fn):
    t = time.process_time()
    out = fn()
    return out, time.process_time() - t


def measure(
    name: str,
    h,
    field,
    plotfile: Path,
    size: tuple[int, int],
    threads: list[int],
    runs: int,
    ghost: bool,
    args,
    tmp: Path,
) -> list[dict]:
    w, hp = size
    view = common.oblique_view(h, w, hp)
    box = common.bounding_box(h)
    tf = common.tf_for(h) if field is None else common.tf_by_volume(field, box)
    cam = view.camera()
    # The Python API's default quality: render()'s own default samples_per_cell.
    spc = inspect.signature(amrstitch.render).parameters["samples_per_cell"].default
    scene = tmp / f"{name}_{w}x{hp}.npz"
    save_scene(scene, view, tf)
    yt_sides = ["yt", "yt ghost"] if ghost else ["yt"]
    mem = {
        side: measure_memory(
            side,
            plotfile,
            h.field,
            scene,
            max(threads),
            args.yt_mem_gb if side != "ours" else 64,
            args.child_timeout,
        )
        for side in ["ours", *yt_sides]
    }
    truth = conv = None
    if field is not None:
        t = time.perf_counter()
        truth = common.truth_image(field, box, view, tf, n=1024)
        small = view.resized(64, 64)
        conv = common.errors(
            common.truth_image(field, box, small, tf, n=1024),
            common.truth_image(field, box, small, tf, n=2048),
        )
        print(
            f"  truth {time.perf_counter() - t:.0f} s; n=1024 vs 2048 at 64^2: RMSE {conv[0]:.1e}"
        )
    t = time.perf_counter()
    mesh = amrstitch.Mesh(h)
    mesh_s = time.perf_counter() - t
    yts, yt_setup, yt_skip = {}, {}, {}
    for side in yt_sides:
        if "error" in mem[side]:
            yt_skip[side] = mem[side]["error"]
            continue
        yv = common.YtView(plotfile, h.field, view, tf, side == "yt ghost", threads[0])
        t = time.perf_counter()
        yv.build()
        yt_setup[side] = time.perf_counter() - t
        yts[side] = yv
    rows = []
    for th in threads:
        for yv in yts.values():
            yv.set_threads(th)
        fns = {
            "ours all passes": lambda th=th: list(amrstitch.render(mesh, cam, tf, threads=th)),
            "ours final pass": lambda th=th: amrstitch.render_image(mesh, cam, tf, threads=th),
            **{side: yv.render_raw for side, yv in yts.items()},
        }
        warm, cpu = {}, {}
        for k, fn in fns.items():  # warm-up, and the images compared
            warm[k], cpu[k] = cpu_timed(fn)
        images = {
            "ours all passes": warm["ours all passes"][-1].image,
            "ours final pass": warm["ours final pass"].image,
            **{side: common.to_our_layout(warm[side]) for side in yts},
        }
        raw = common.interleaved_times(fns, runs)
        row = dict(
            case=name,
            cells=h.num_cells,
            boxes=[h.num_boxes(lv) for lv in range(h.num_levels)],
            threads=th,
            runs=runs,
            commit=args.commit,
            spc=spc,
            mesh_s=mesh_s,
            median={k: statistics.median(v) for k, v in raw.items()},
            min={k: min(v) for k, v in raw.items()},
            pass_seconds=[p.stats["seconds"] for p in warm["ours all passes"]],
            rate_final=pass_rate([warm["ours final pass"].stats], spc, th, cpu["ours final pass"]),
            rate_all=pass_rate(
                [p.stats for p in warm["ours all passes"]], spc, th, cpu["ours all passes"]
            ),
            cpu_s=cpu,
            progressive_equals_final=bool(
                np.array_equal(images["ours all passes"], images["ours final pass"])
            ),
            yt_setup=yt_setup,
            yt_skipped=yt_skip,
            memory=mem,
            alpha_mean=float(images["ours final pass"][..., 3].mean()),
            load=os.getloadavg()[0],
        )
        if truth is not None:
            row["truth_convergence"] = conv
            row["truth"] = {k: common.errors(im, truth) for k, im in images.items()}
        rows.append(row)
        print_row(row)
    return rows


# ------------------------------------------------------------------------- reporting
SIDES = ("ours all passes", "ours final pass", "yt", "yt ghost")


def mem_mb(m: dict) -> str:
    if "peak_mb" not in m:
        return "-"
    if m.get("probe") != "VmHWM" and m["peak_mb"] <= m["import_mb"] + 1:
        return "n/a"  # an old ru_maxrss probe that only saw the parent's size
    return f"{m['peak_mb']:.0f}"


def fmt_s(v) -> str:
    return f"{v:.3f}" if v is not None else "-"


def print_row(r: dict) -> None:
    m = r["median"]
    print(
        f"  {r['case']} threads={r['threads']}: "
        + ", ".join(f"{k} {v:.3f} s" for k, v in m.items())
        + f" (load {r['load']:.1f})"
    )


def table(rows: list[dict], size: str, limits: dict) -> str:
    out = [
        f"bench_production at {size}: medians of interleaved runs (seconds); "
        "ratios are yt's time over ours",
        "",
    ]
    hdr = (
        "| case | cells (boxes per level) | threads | ours all passes | ours final | yt "
        "| yt ghost | yt / all passes | yt / final | yt ghost / all passes | "
        "RMSE vs truth: ours / yt / yt ghost | final pass samples/s: per core, per CPU s | "
        "peak RSS MB: ours / yt / yt ghost | commit |"
    )
    out += [hdr, "|" + "---|" * (hdr.count("|") - 1)]
    for r in rows:
        m = r["median"]
        a, f = m["ours all passes"], m["ours final pass"]
        yt, ytg = m.get("yt"), m.get("yt ghost")

        def ratio(y, o):
            return f"{y / o:.1f}x" if y is not None else "-"

        tr = r.get("truth")
        err = (
            "-"
            if tr is None
            else " / ".join(
                f"{tr[k][0]:.2e}" if k in tr else "-" for k in ("ours final pass", "yt", "yt ghost")
            )
        )
        mem = " / ".join(mem_mb(r["memory"].get(k, {})) for k in ("ours", "yt", "yt ghost"))
        out.append(
            f"| {r['case']} | {r['cells'] / 1e6:.2f}M ({'/'.join(map(str, r['boxes']))}) | "
            f"{r['threads']} | {a:.3f} | {f:.3f} | {fmt_s(yt)} | {fmt_s(ytg)} | "
            f"{ratio(yt, a)} | {ratio(yt, f)} | {ratio(ytg, a)} | {err} | "
            f"{r['rate_final']['per_core']:.2e}, {r['rate_final'].get('per_cpu_s', np.nan):.2e} "
            f"| {mem} | "
            f"{r['commit']} |"
        )
    out.append("")
    for r in rows:
        notes = []
        for side, why in r["yt_skipped"].items():
            notes.append(f"{side} not run: {why}")
        for side, m in r["memory"].items():
            if "error" in m and side not in r["yt_skipped"]:
                notes.append(f"{side} memory child failed: {m['error']}")
        rf, ra = r["rate_final"], r["rate_all"]
        notes.append(
            f"final pass {rf['samples'] / r['spc']:.3g} shaded of "
            f"{rf.get('crossings', np.nan):.3g} ray-cell crossings; all passes "
            f"{ra['per_core']:.2e} samples/s per core, {ra.get('per_cpu_s', np.nan):.2e} "
            "per CPU s"
        )
        if not r["progressive_equals_final"]:
            notes.append("the last progressive pass differs from the final pass alone")
        notes.append(
            f"passes {[round(s, 3) for s in r['pass_seconds']]} s, mesh build "
            f"{r['mesh_s']:.2f} s, yt setup "
            + ", ".join(f"{k} {v:.2f} s" for k, v in r["yt_setup"].items())
            + f", mean image alpha {r['alpha_mean']:.3f}, load average {r['load']:.1f}, "
            f"{r['runs']} runs, samples_per_cell {r['spc']}"
        )
        if "truth_convergence" in r:
            notes.append(f"truth n=1024 vs 2048 at 64^2: RMSE {r['truth_convergence'][0]:.1e}")
        out.append(f"- {r['case']}, threads {r['threads']}: " + "; ".join(notes))
    out.append("")
    if "rates" in limits:
        out.append(f"sample_loop.cpp ({limits['compiler']}), samples/s on one core:")
        for k, v in limits["rates"].items():
            out.append(f"  {k:<52} {v:.2e}")
    elif limits:
        out.append(f"sample_loop.cpp: {limits.get('error')}")
    return "\n".join(out) + "\n"


def plot(rows: list[dict], size: str, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(10, 4.5))
    labels = [f"{r['case']}\nthreads {r['threads']}" for r in rows]
    x = np.arange(len(rows))
    for i, side in enumerate(SIDES):
        vals = [r["median"].get(side, np.nan) for r in rows]
        ax.bar(x + (i - 1.5) * 0.2, vals, 0.2, label=side)
    ax.set_yscale("log")
    ax.set_xticks(x, labels, fontsize=8)
    ax.set_ylabel("seconds (median)")
    ax.set_title(f"amrstitch vs yt 4.4 at {size}")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def publish(new_rows: list[dict], size: str, limits: dict, results: Path) -> None:
    store = results / f"bench_production_{size}.json"
    data = json.loads(store.read_text()) if store.exists() else {"rows": [], "limits": {}}
    keep = {(r["case"], r["threads"]) for r in new_rows}
    data["rows"] = [r for r in data["rows"] if (r["case"], r["threads"]) not in keep]
    data["rows"] += new_rows
    order = {c: i for i, c in enumerate((*DEFAULT_CASES, "gen_small"))}
    data["rows"].sort(key=lambda r: (order.get(r["case"], 99), r["threads"]))
    if limits:
        data["limits"] = limits
    store.write_text(json.dumps(data, indent=1))
    text = table(data["rows"], size, data["limits"])
    (results / f"bench_production_{size}.txt").write_text(text)
    plot(data["rows"], size, results / f"bench_production_{size}.png")
    print("\n" + text)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument(
        "--quick",
        action="store_true",
        help="smoke run: the small generated case at 128^2, threads 2, 1 run",
    )
    ap.add_argument("--cases", nargs="+", default=None)
    ap.add_argument("--sizes", nargs="+", default=None, help="512, 1920x1080, ...")
    ap.add_argument("--threads", nargs="+", type=int, default=None)
    ap.add_argument("--runs", type=int, default=None)
    ap.add_argument("--yt-ghost", action="store_true", help="also yt with ghost zones")
    ap.add_argument(
        "--yt-mem-gb",
        type=float,
        default=16.0,
        help="address-space limit of the yt memory probe (default 16 GiB)",
    )
    ap.add_argument("--child-timeout", type=float, default=1200.0)
    ap.add_argument("--no-limits", action="store_true", help="skip sample_loop.cpp")
    ap.add_argument("--memory-child", nargs=5, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.memory_child:
        side, plotfile, field, scene, threads = args.memory_child
        memory_child(side, plotfile, field, scene, int(threads))
        return
    cases = args.cases or (["gen_small"] if args.quick else list(DEFAULT_CASES))
    sizes = args.sizes or (["128"] if args.quick else ["512", "1920x1080"])
    threads = args.threads or ([2] if args.quick else [1, 2])
    runs = args.runs or (1 if args.quick else 3)
    args.commit = common.measured_commit()
    results = Path(tempfile.mkdtemp()) if args.quick else common.RESULTS
    limits = {} if args.no_limits else sample_loop_limits()
    for k, v in limits.get("rates", {}).items():
        print(f"sample loop {k}: {v:.2e} samples/s")
    print(
        f"commit {args.commit}, cores {os.cpu_count()}, cases {cases}, sizes {sizes}, "
        f"threads {threads}, runs {runs}"
    )
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        per_size: dict[str, list] = {s: [] for s in sizes}
        for name in cases:
            h, field, plotfile = load_case(name, tmp)
            print(
                f"{name}: {h.num_cells} cells, boxes "
                f"{[h.num_boxes(lv) for lv in range(h.num_levels)]}"
            )
            for s in sizes:
                rows = measure(
                    name, h, field, plotfile, parse_size(s), threads, runs, args.yt_ghost, args, tmp
                )
                per_size[s] += rows
                label = "x".join(map(str, parse_size(s))) if "x" in s else s
                publish(rows, label, limits, results)
            del h
    if args.quick:
        print(f"(quick run: results in {results}, not in bench/results)")


if __name__ == "__main__":
    main()
