"""Load-time benchmark: amrstitch readers against yt 4.4 on the shared real data.

    PYTHONPATH=native/python .venv/bin/python bench/bench_load.py [--runs 5]

For each plotfile and field: amrstitch.load(path, field) (validated Hierarchy, one
field) versus yt.load(path) followed by reading that field of every grid, once through
ds.all_data()[field] and once grid by grid. yt has no AMRClaw reader; for the AMRClaw
frame 3 the baseline is numpy.loadtxt of the fort.q data lines (values only, no grid
structure), and a binary64 copy of the frame (written to a temporary folder) is timed
too. Each number is the median of --runs fresh loads, in milliseconds.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "native" / "python"))
import amrstitch  # noqa: E402
from amrstitch.io.amrclaw import read_amrclaw_grids, write_amrclaw  # noqa: E402


def find_data() -> Path:
    for base in [ROOT.parent, *ROOT.parent.parents]:
        if (base / "shared" / "data" / "README.md").is_file():
            return base / "shared" / "data"
    raise SystemExit("shared/data not found next to the checkout")


def median_ms(fn, runs: int) -> float:
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1000 * statistics.median(times)


def yt_all_data(path: Path, field: str) -> None:
    import yt

    ds = yt.load(str(path))
    ds.all_data()[("boxlib", field)]


def yt_per_grid(path: Path, field: str) -> None:
    import yt

    ds = yt.load(str(path))
    for g in ds.index.grids:
        g[("boxlib", field)]


def loadtxt_values(path: Path) -> None:
    lines = [ln for ln in path.read_text().splitlines() if len(ln.split()) == 5]
    np.loadtxt(lines)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()
    import yt

    yt.set_log_level(50)
    data = find_data()
    rows = []
    for name, field in [("plt_eb_3d", "density"), ("plt2_F", "density"), ("plt2_F", "temp")]:
        path = data / "amrex" / name
        h = amrstitch.load(path, field=field)
        ours = median_ms(lambda p=path, f=field: amrstitch.load(p, field=f), args.runs)
        ya = median_ms(lambda p=path, f=field: yt_all_data(p, f), args.runs)
        yg = median_ms(lambda p=path, f=field: yt_per_grid(p, f), args.runs)
        rows.append((f"{name} {field}", h, ours, [("yt all_data", ya), ("yt per grid", yg)]))
    claw = data / "amrclaw" / "euler_3d_radial_r22"
    h = amrstitch.load(claw / "fort.q0003")
    ours = median_ms(lambda: amrstitch.load(claw / "fort.q0003"), args.runs)
    base = median_ms(lambda: loadtxt_values(claw / "fort.q0003"), max(1, args.runs // 2))
    rows.append(("amrclaw frame 3 ascii density", h, ours, [("np.loadtxt values", base)]))
    with tempfile.TemporaryDirectory() as tmp:
        info, grids = read_amrclaw_grids(claw / "fort.q0003")
        write_amrclaw(grids, tmp, 3, time=info.time, format="binary64")
        path = Path(tmp) / "fort.b0003"
        hb = amrstitch.load(path)
        ours_b = median_ms(lambda: amrstitch.load(path), args.runs)
        rows.append(("amrclaw frame 3 binary64 density", hb, ours_b, []))

    print(f"median of {args.runs} runs, milliseconds (ratio = other / amrstitch)")
    print(f"{'case':34} {'cells':>8} {'MiB held':>9} {'amrstitch':>10}  other")
    for label, hier, t, others in rows:
        mib = hier.memory_bytes / 2**20
        extra = "  ".join(f"{n} {v:8.1f} (x{v / t:5.1f})" for n, v in others)
        print(f"{label:34} {hier.num_cells:8d} {mib:9.2f} {t:10.1f}  {extra}")


if __name__ == "__main__":
    main()
