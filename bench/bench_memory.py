"""Peak memory of a progressive 1920x1080 render of the shared AMRClaw frame 3.

    PYTHONPATH=native/python .venv/bin/python bench/bench_memory.py [--threads 0]

Prints, per pass, the time, the number of ray segments, the peak segment storage (all
tiles in flight together) and the tile bins, then the process's peak RSS growth.
"""

from __future__ import annotations

import argparse
import resource
from pathlib import Path

import numpy as np

import amrstitch

FRAME3 = Path(__file__).resolve().parents[1].parent / (
    "shared/data/amrclaw/euler_3d_radial_r22/fort.q0003"
)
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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--threads", type=int, default=0)
    threads = ap.parse_args().threads
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    h = amrstitch.load(FRAME3)
    mesh = amrstitch.Mesh(h)
    lo, hi = (np.array(v) for v in h.domain(0))
    dx, o = np.array(h.dx(0)), np.array(h.origin)
    lo, hi = o + (lo + 0.5) * dx, o + (hi + 0.5) * dx
    c, ext = (lo + hi) / 2, float(np.max(hi - lo))
    tf = amrstitch.TransferFunction(TABLE, *h.value_range, unit=ext / 10)
    eye = c + np.array([1.3, -1.7, 1.1]) * ext
    camera = amrstitch.Camera.look_at(eye, c, (0, 0, 1), 35, 1920, 1080)
    print(f"1920x1080, AMRClaw frame 3, top-down, threads={threads or 'all'}")
    print(
        f"hierarchy {h.memory_bytes / 1e6:.2f} MB, mesh {mesh.memory_bytes / 1e6:.2f} MB, "
        f"dual blocks {mesh.dual_block_bytes / 1e6:.2f} MB"
    )
    print("check | levels | seconds | segments | peak segment MB | bins MB | unchained")
    for check in (True, False):  # checked: every cell projected, the most segments
        for p in amrstitch.render(mesh, camera, tf, threads=threads, check_watertight=check):
            s = p.stats
            print(
                f"{check} | {p.levels} | {s['seconds']:.2f} | {s['segments']} | "
                f"{s['peak_segment_bytes'] / 1e6:.2f} | {s['bin_bytes'] / 1e6:.2f} | "
                f"{s['unchained_pixels']}"
            )
    rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(f"peak RSS growth {(rss1 - rss0) / 1024:.0f} MB (each float32 RGBA image is 33 MB)")


if __name__ == "__main__":
    main()
