"""Mesh build time and memory on the shared datasets and on generated shells.

Prints a table and writes bench/results/mesh_build.png (build time against the number of
explicit boundary cells: a straight line means the build is linear in the size of the
level boundaries, whatever the volume).

    PYTHONPATH=native/python .venv/bin/python bench/bench_mesh.py
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
import amrstitch  # noqa: E402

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
        mesh = amrstitch.Mesh(h)
        times.append(time.perf_counter() - t)
    return statistics.median(times), mesh


def main() -> None:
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
