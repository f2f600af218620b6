"""Mesh build time and memory on the shared datasets and on generated shells.

Prints a table and writes bench/results/mesh_build.png (build time against the number of
explicit boundary cells: a straight line means the build is linear in the size of the
level boundaries, whatever the volume). Then threads 1 against 2 on a generated shell of
a few million cells: the fastest of several interleaved builds each (other work on the
machine only ever slows a run down) and the growth of the resident set during one build,
each in a fresh process.

    PYTHONPATH=native/python .venv/bin/python bench/bench_mesh.py [--parallel-only]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
import amrstitch  # noqa: E402

import common  # noqa: E402
import generated  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT.parent / "shared" / "data"
CASES = {
    "AMRClaw frame 3": DATA / "amrclaw/euler_3d_radial_r22/fort.q0003",
    "plt2_F": DATA / "amrex/plt2_F",
    "plt_eb_3d": DATA / "amrex/plt_eb_3d",
}


def median_build(h: amrstitch.Hierarchy, runs: int = 5) -> tuple[float, amrstitch.Mesh]:
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        mesh = amrstitch.Mesh(h, threads=1)
        times.append(time.perf_counter() - t)
    return statistics.median(times), mesh


def rss_growth_mb(n0: int, threads: int) -> float:
    """Peak resident set during one build minus the resident set before it (Linux)."""
    h = generated.shell_hierarchy(n0)
    before = common.proc_status_kb("VmRSS")
    Path("/proc/self/clear_refs").write_text("5")  # restart the peak (VmHWM) from now
    mesh = amrstitch.Mesh(h, threads=threads)
    peak = common.proc_status_kb("VmHWM")
    del mesh
    return (peak - before) / 1024


def parallel_table(n0: int = 64, runs: int = 7) -> None:
    h = generated.shell_hierarchy(n0)
    best = {1: float("inf"), 2: float("inf")}
    cpu = dict(best)  # CPU seconds of the fastest build: the work done, on all threads
    for _ in range(runs):
        for threads in best:
            t, c = time.perf_counter(), time.process_time()
            mesh = amrstitch.Mesh(h, threads=threads)
            seconds = time.perf_counter() - t
            if seconds < best[threads]:
                best[threads], cpu[threads] = seconds, time.process_time() - c
    growth = {}
    for threads in best:
        code = (
            f"import sys; sys.path.insert(0, {str(Path(__file__).parent)!r}); "
            f"import bench_mesh, json; print(json.dumps(bench_mesh.rss_growth_mb({n0}, {threads})))"
        )
        out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)
        growth[threads] = json.loads(out.stdout)
    print(
        f"\nshell n0={n0}: {h.num_cells} cells, {mesh.num_explicit_cells} explicit, "
        f"mesh {mesh.memory_bytes / 1e6:.1f} MB; fastest of {runs} builds per thread count"
    )
    print(
        f"{'threads':>7} {'build s':>8} {'cpu s':>6} {'ns/cell':>8} {'speed-up':>8} "
        f"{'RSS growth MB':>14}"
    )
    for threads, seconds in best.items():
        print(
            f"{threads:>7} {seconds:>8.3f} {cpu[threads]:>6.3f} "
            f"{seconds * 1e9 / h.num_cells:>8.0f} {best[1] / seconds:>8.2f} "
            f"{growth[threads]:>14.2f}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--parallel-only", action="store_true", help="only threads 1 vs 2")
    parser.add_argument("--n0", type=int, default=64, help="base grid of the generated shell")
    args = parser.parse_args()
    if not args.parallel_only:
        serial_table()
    parallel_table(args.n0)


def serial_table() -> None:
    rows = []
    for name, path in CASES.items():
        rows.append((name, amrstitch.load(path)))
    for n0 in (32, 48, 64, 80):
        rows.append((f"shell n0={n0}", generated.shell_hierarchy(n0)))
    print(
        f"{'case':<18} {'cells':>9} {'boxes':>6} {'explicit':>9} {'build ms':>9} "
        f"{'ns/expl':>8} {'mesh MB':>8} {'data MB':>8} {'mesh/data':>9}"
    )
    xs, ys = [], []
    for name, h in rows:
        seconds, mesh = median_build(h)
        boxes = sum(h.num_boxes(level) for level in range(h.num_levels))
        explicit = mesh.num_explicit_cells
        print(
            f"{name:<18} {h.num_cells:>9} {boxes:>6} {explicit:>9} {seconds * 1e3:>9.1f} "
            f"{seconds * 1e9 / max(explicit, 1):>8.0f} {mesh.memory_bytes / 1e6:>8.2f} "
            f"{h.num_cells * 8 / 1e6:>8.2f} {mesh.memory_bytes / (h.num_cells * 8):>9.2f}"
        )
        xs.append(explicit)
        ys.append(seconds)
    out = ROOT / "bench" / "results"
    out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.loglog(xs, ys, "o")
    for (name, _), x, y in zip(rows, xs, ys, strict=True):
        ax.annotate(name, (x, y), fontsize=7)
    ax.set_xlabel("explicit (border and stitch) cells")
    ax.set_ylabel("mesh build time [s]")
    ax.set_title("amrstitch mesh build (1 thread)")
    fig.tight_layout()
    fig.savefig(out / "mesh_build.png", dpi=120)
    print(f"plot: {out / 'mesh_build.png'}")


if __name__ == "__main__":
    main()
