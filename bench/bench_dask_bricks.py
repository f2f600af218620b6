"""Peak memory per worker as bricks are added, and the per-brick times the scale model
(bench/SCALE.md) is built from.

    PYTHONPATH=native/python .venv/bin/python bench/bench_dask_bricks.py \
        [--n0 168] [--size 384 384] [--bricks 1 2 4] [--workdir /tmp/amrstitch_bricks]

A generated shell hierarchy (bench/generated.py's layout, blocks of 8 cells, 3 levels,
ratio 2; n0=168 gives about 42M cells) is written once as a float32 plotfile (in a
subprocess, so this process never holds it). For each brick count a fresh LocalCluster
of 2 worker processes (1 thread each, no memory limit) renders the frame bricked: each
worker reads only its bricks' boxes plus ghost layer, builds, renders and composites.
Per worker: peak RSS (ru_maxrss of the worker process, which includes its ~0.1 GB of
Python, Dask and NumPy), per brick: cells (ghost included), load, mesh and render
seconds. The 2- and 4-brick images are compared with the 1-brick one. The client's own
peak RSS shows no step is held on it. Results: bench/results/dask_bricks.txt and .json.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.append(str(ROOT / "native" / "python"))  # PYTHONPATH first
sys.path.insert(0, str(ROOT / "bench"))


def generate(path: Path, n0: int) -> None:
    """Write the shell hierarchy as a float32 plotfile, box by box from the field."""
    import amrstitch

    import generated

    boxes = [(0, (0, 0, 0), (n0 - 1,) * 3), *generated.shell_boxes(n0, 3, block=8)]
    items = []
    for level, lo, hi in boxes:
        dx = 1.0 / n0 / 2**level
        axes = [(np.arange(lo[a], hi[a] + 1) + 0.5) * dx for a in range(3)]
        values = generated.blast_field(*np.meshgrid(*axes, indexing="ij"))
        items.append((level, lo, hi, values.astype(np.float32)))
    amrstitch.write_plotfile(
        items,
        path,
        fields=["density"],
        dx0=1.0 / n0,
        ratios=[2, 2],
        dtype="<f4",
        boxes_per_file=512,
        validate=False,
    )


def _rss_now() -> int:
    import psutil

    return psutil.Process().memory_info().rss


def _peak_rss() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def time_over(size: tuple[int, int], runs: int = 7) -> float:
    from amrstitch.distributed.composite import over

    rng = np.random.default_rng(0)
    a = rng.random((size[1], size[0], 4), dtype=np.float32)
    b = rng.random((size[1], size[0], 4), dtype=np.float32)
    times = []
    for _ in range(runs):
        t = time.process_time()
        over(a, b)
        times.append(time.process_time() - t)
    return min(times)  # CPU seconds, the least disturbed run


def _image_of(width: int, height: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).random((height, width, 4), dtype=np.float32)


def _checksum_over(front: np.ndarray, back: np.ndarray) -> float:
    from amrstitch.distributed.composite import over

    return float(over(front, back)[0, 0, 0])


def time_transfer(size: tuple[int, int], runs: int = 5) -> dict:
    """One composite task whose inputs sit on two different worker processes: the
    loopback transfer of one image plus over() (what each reduction step costs here)."""
    from distributed import Client, LocalCluster, wait

    local = dict(n_workers=2, threads_per_worker=1, memory_limit=0, dashboard_address=":0")
    with LocalCluster(**local) as cluster, Client(cluster) as client:
        a, b = sorted(client.scheduler_info()["workers"])
        times = []
        for i in range(runs):
            fa = client.submit(_image_of, *size, i, workers=[a], pure=False)
            fb = client.submit(_image_of, *size, i + 100, workers=[b], pure=False)
            wait([fa, fb])
            t = time.perf_counter()
            client.submit(_checksum_over, fa, fb, workers=[b], pure=False).result()
            times.append(time.perf_counter() - t)
    return {"bytes": size[0] * size[1] * 16, "step_s": min(times)}


def run(path: Path, bricks: list[int], size: tuple[int, int]) -> dict:
    from distributed import Client, LocalCluster

    from amrstitch.distributed import CameraSpec, RenderSettings
    from amrstitch.distributed.bricks import render_bricked

    settings = RenderSettings(
        size=size, range=(1.0, 5.0), samples_per_cell=2, mapping="linear", threads=1
    )
    camera = CameraSpec(eye=(1.9, -1.6, 1.4), target=(0.5, 0.5, 0.5), fov=35.0)
    out, images = {"runs": []}, {}
    for n in bricks:
        local = dict(n_workers=2, threads_per_worker=1, memory_limit=0, dashboard_address=":0")
        with LocalCluster(**local) as cluster, Client(cluster) as client:
            base = client.run(_rss_now)
            t0 = time.perf_counter()
            image, stats = render_bricked(str(path), camera, settings, bricks=n, client=client)
            wall = time.perf_counter() - t0
            peak = client.run(_peak_rss)
            pids = client.run(os.getpid)
        images[n] = image
        workers = [
            {
                "pid": pids[w],
                "baseline_rss": base[w],
                "peak_rss": peak[w],
                "bricks": [s["index"] for s in stats if s["pid"] == pids[w]],
            }
            for w in sorted(peak)
        ]
        for s in stats:
            s["brick"] = [list(s["brick"].lo), list(s["brick"].hi)]
            s["region"] = [list(s["region"].lo), list(s["region"].hi)]
        diff = float(np.abs(image - images[bricks[0]]).max())
        out["runs"].append(
            {
                "bricks": n,
                "wall_s": wall,
                "workers": workers,
                "stats": stats,
                "max_diff_vs_first": diff,
            }
        )
        line = ", ".join(
            f"worker {w['bricks']}: peak {w['peak_rss'] / 2**20:.0f} MiB" for w in workers
        )
        print(f"{n} bricks: wall {wall:.1f} s; {line}; max |diff| {diff:.2e}", flush=True)
    sizes = [size, (1920, 1080)]
    out["over_s"] = {f"{w}x{h}": time_over((w, h)) for w, h in sizes}
    out["transfer"] = {f"{w}x{h}": time_transfer((w, h)) for w, h in [(8, 8), *sizes]}
    out["loadavg"] = os.getloadavg()
    out["client_peak_rss"] = _peak_rss()
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n0", type=int, default=168)
    ap.add_argument("--size", type=int, nargs=2, default=(384, 384))
    ap.add_argument("--bricks", type=int, nargs="+", default=[1, 2, 4])
    ap.add_argument("--workdir", type=Path, default=Path("/tmp/amrstitch_bricks"))
    ap.add_argument("--generate", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results" / "dask_bricks")
    args = ap.parse_args()
    if args.generate:
        generate(args.generate, args.n0)
        return
    path = args.workdir / f"plt_shell_{args.n0}"
    if not (path / "Header").is_file():
        t = time.perf_counter()
        cmd = [sys.executable, __file__, "--n0", str(args.n0), "--generate", str(path)]
        subprocess.run(cmd, check=True)
        print(f"generated {path} in {time.perf_counter() - t:.0f} s", flush=True)
    from amrstitch.distributed.brick_reader import plotfile_layout
    from amrstitch.io.plotfile import read_header

    layout = plotfile_layout(read_header(path))
    cells = layout.num_cells
    nboxes = [len(b) for b in layout.boxes]
    print(f"{path}: {cells / 1e6:.1f}M cells, boxes per level {nboxes}", flush=True)
    result = run(path, args.bricks, tuple(args.size))
    from amrstitch.distributed.kdtree import Brick, brick_cells

    for r in result["runs"]:  # cells a brick owns, beside what it loaded (ghost included)
        for st in r["stats"]:
            st["cells_own"] = brick_cells(layout, Brick(*map(tuple, st["brick"])))
    import common

    commit = common.measured_commit()
    level0 = int(np.prod(layout.boxes[0][:, 1] - layout.boxes[0][:, 0] + 1, axis=1).sum())
    result.update(
        commit=commit,
        cells=cells,
        level0_cells=level0,
        boxes_per_level=nboxes,
        size=list(args.size),
        command=" ".join(["bench/bench_dask_bricks.py", *sys.argv[1:]]),
        cpus=os.cpu_count(),
    )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.with_suffix(".json").write_text(json.dumps(result, indent=1, default=str) + "\n")
    lines = [
        f"# commit {commit}: PYTHONPATH=native/python .venv/bin/python {result['command']}",
        f"# {cells} cells, boxes per level {nboxes}, image {args.size[0]}x{args.size[1]}, "
        f"2-worker LocalCluster, {os.cpu_count()} cores",
        "bricks  wall_s  worker_peak_rss_MiB(bricks)            max_cells_per_brick  "
        "load_s  mesh_s  render_s  (CPU s: load mesh render)  max|diff|",
    ]
    for r in result["runs"]:
        peaks = "  ".join(
            f"{w['peak_rss'] / 2**20:.0f}({','.join(map(str, w['bricks']))})" for w in r["workers"]
        )
        st = r["stats"]
        lines.append(
            f"{r['bricks']:>6}  {r['wall_s']:6.1f}  {peaks:<36}  "
            f"{max(s['cells'] for s in st):>19}  "
            f"{max(s['load_s'] for s in st):6.2f}  {max(s['mesh_s'] for s in st):6.2f}  "
            f"{max(s['render_s'] for s in st):8.2f}  "
            f"({max(s['load_cpu_s'] for s in st):.2f} {max(s['mesh_cpu_s'] for s in st):.2f} "
            f"{max(s['render_cpu_s'] for s in st):.2f})  {r['max_diff_vs_first']:.1e}"
        )
    lines.append(f"over() per image, CPU s (best of 7): {result['over_s']}")
    lines.append(f"one reduction step across two workers (loopback): {result['transfer']}")
    lines.append(f"client peak RSS {result['client_peak_rss'] / 2**20:.0f} MiB")
    lines.append(f"load average at the end (1, 5, 15 min): {result['loadavg']}")
    args.out.with_suffix(".txt").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
