"""Wall time and memory per worker for 1e9 and 1e10 cells over 16-1024 workers, from the
per-brick rates measured by bench_dask_bricks.py (see bench/SCALE.md for the model).

    .venv/bin/python bench/scale_model.py [bench/results/dask_bricks.json]

Prints the measured inputs and the Markdown tables that SCALE.md quotes.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# Not measurable on one machine: stated assumptions (SCALE.md says why these values).
NETWORKS = {"10 GbE": (1.25e9, 50e-6), "HDR InfiniBand": (25e9, 2e-6)}  # bytes/s, latency
DASK_TASK_S = 2e-3  # scheduler round trip per task (order of magnitude of Dask's docs)
GHOST = 2  # level-0 cells per brick face
IMAGE = (1920, 1080)
FS_BYTES_PER_S = 20e9  # aggregate parallel file system read rate
COVERAGE = 0.5  # fraction of the image the whole domain covers
STORED_BYTES_PER_CELL = 8  # float64 plotfiles


def inputs(path: Path) -> dict:
    r = json.loads(path.read_text())
    px = json.loads((path.parent / "dask_brick_pixels.json").read_text())
    per = []
    for run in r["runs"]:
        for st in run["stats"]:
            per.append(st)
    # Rates from CPU seconds (one native thread per worker): the measuring machine was
    # shared, so wall seconds there include other processes' time.
    cells = sum(s["cells"] for s in per)
    load = cells / sum(s["load_cpu_s"] for s in per)
    mesh = cells / sum(s["mesh_cpu_s"] for s in per)
    render = cells / sum(s["render_cpu_s"] for s in per)
    # Memory per loaded cell above the worker's idle footprint, worst worker of each run.
    mem = []
    for run in r["runs"]:
        for w in run["workers"]:
            mine = [s for s in run["stats"] if s["index"] in w["bricks"]]
            if mine:
                mem.append((w["peak_rss"] - w["baseline_rss"]) / max(s["cells"] for s in mine))
    baseline = max(w["baseline_rss"] for run in r["runs"] for w in run["workers"])
    size = r["size"]
    over_px = r["over_s"]["1920x1080"] / (1920 * 1080)
    t = r["transfer"]["1920x1080"]
    task = r["transfer"]["8x8"]["step_s"]  # a reduction step with nothing to move
    loopback = t["bytes"] / max(t["step_s"] - task - r["over_s"]["1920x1080"], 1e-9)
    level0 = r.get("level0_cells")
    return dict(
        load=load,
        mesh=mesh,
        render=render,
        render_size=size,
        bytes_per_cell=max(mem),
        baseline=baseline,
        over_px=over_px,
        loopback=loopback,
        task_here=task,
        cells=r["cells"],
        refined=r["cells"] / level0 if level0 else 9.0,
        commit=r["commit"],
        per_cell=px["per_cell_s"],
        per_pixel=px["pixel_s"],
        pixel_cells=px["cells"],
    )


def ghost_factor(cells: float, workers: int, refined: float) -> float:
    """Loaded / owned cells of an interior brick: a cube of L level-0 cells a side grown
    by GHOST on every face (L from the level-0 cells per worker)."""
    side = (cells / refined / workers) ** (1 / 3)
    return ((side + 2 * GHOST) / side) ** 3


def composite_s(workers: int, net: tuple[float, float], over_px: float, kind: str) -> float:
    bw, lat = net
    px = IMAGE[0] * IMAGE[1]
    s = 16 * px  # float32 premultiplied RGBA
    rounds = math.ceil(math.log2(workers))
    step = lat + DASK_TASK_S
    if kind == "tree":  # what render_bricked does: one full image per level of the tree
        return rounds * (step + s / bw + px * over_px) + s / bw
    if kind == "binary-swap":  # halves exchanged per round, then the pieces gathered
        frac = 1 - 1 / workers
        return rounds * step + s / bw * frac + px * over_px * frac + s / bw
    if kind == "radix-8":  # rounds of 8-way exchanges: fewer latencies, same bytes
        k = 8
        r8 = math.ceil(math.log(workers, k))
        frac = 1 - 1 / workers
        return r8 * (k - 1) * lat + r8 * DASK_TASK_S + s / bw * frac + px * over_px * frac + s / bw
    raise ValueError(kind)


def render_s(n: float, workers: int, m: dict) -> float:
    """Per-brick render: a part per cell, and a part per covered pixel that grows with the
    brick's depth (cells a ray crosses ~ n^(1/3)); a brick covers ~P^(-2/3) of the
    domain's image."""
    pixels = IMAGE[0] * IMAGE[1] * COVERAGE * workers ** (-2 / 3)
    depth = (n / m["pixel_cells"]) ** (1 / 3)
    return n * m["per_cell"] + pixels * m["per_pixel"] * depth


def table(m: dict) -> str:
    out = []
    head = "| cells | workers | cells/worker (ghost incl.) | load s | mesh s | render s |"
    head += " composite s: tree / binary-swap / radix-8 (10 GbE) | wall s | memory/worker GB |"
    out += [head, "|" + "---|" * 9]
    for cells in (1e9, 1e10):
        for workers in (16, 64, 256, 1024):
            n = cells / workers * ghost_factor(cells, workers, m["refined"])
            load = max(n / m["load"], cells * STORED_BYTES_PER_CELL / FS_BYTES_PER_S)
            mesh, render = n / m["mesh"], render_s(n, workers, m)
            net = NETWORKS["10 GbE"]
            comp = [
                composite_s(workers, net, m["over_px"], k)
                for k in ("tree", "binary-swap", "radix-8")
            ]
            wall = load + mesh + render + min(comp)
            mem = (m["baseline"] + n * m["bytes_per_cell"] + 3 * 16 * IMAGE[0] * IMAGE[1]) / 1e9
            out.append(
                f"| {cells:.0e} | {workers} | {n:.3g} | {load:.1f} | {mesh:.1f} | {render:.1f} |"
                f" {comp[0]:.2f} / {comp[1]:.2f} / {comp[2]:.2f} | {wall:.1f} | {mem:.1f} |"
            )
    return "\n".join(out)


def composite_table(m: dict) -> str:
    out = ["| workers | network | tree s | binary-swap s | radix-8 s |", "|---|---|---|---|---|"]
    for workers in (16, 32, 64, 256, 1024):
        for name, net in NETWORKS.items():
            c = [
                composite_s(workers, net, m["over_px"], k)
                for k in ("tree", "binary-swap", "radix-8")
            ]
            out.append(f"| {workers} | {name} | {c[0]:.3f} | {c[1]:.3f} | {c[2]:.3f} |")
    return "\n".join(out)


def main() -> None:
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "bench/results/dask_bricks.json"
    m = inputs(path)
    print(f"measured inputs (commit {m['commit']}, {m['cells']} cells):")
    print(
        f"  load {m['load'] / 1e6:.2f} M cells/s, mesh {m['mesh'] / 1e6:.2f} M cells/s, "
        f"render {m['render'] / 1e6:.2f} M cells/s at {m['render_size']} (1 thread each)"
    )
    print(
        f"  memory {m['bytes_per_cell']:.0f} bytes per loaded cell + "
        f"{m['baseline'] / 2**20:.0f} MiB per idle worker"
    )
    print(
        f"  over() {m['over_px'] * 1e9:.2f} ns/pixel, loopback transfer "
        f"{m['loopback'] / 1e9:.2f} GB/s; cells per level-0 cell {m['refined']:.1f}"
    )
    print(
        f"  render {m['per_cell'] * 1e9:.0f} ns/cell + {m['per_pixel'] * 1e6:.1f} us per "
        f"covered pixel of a {m['pixel_cells'] / 1e6:.1f}M-cell brick (bench_brick_pixels.py)"
    )
    print()
    print(table(m))
    print()
    print(composite_table(m))


if __name__ == "__main__":
    main()
