"""Pre-integrated pieces against Riemann-sum samples on a production-shaped hierarchy.

gen_3.7M (bench/generated.py), bench_production's oblique view and transfer function,
final pass only: samples_per_cell 1 / 2 (the default) / 4 and pre-integrated 1 / 2
pieces per cell, rendered in turn (medians of interleaved runs), with the RMSE and max
error of each image against the analytic truth (common.truth_image).

    PYTHONPATH=native/python .venv/bin/python bench/bench_preintegration.py [--size 512]

Prints a table and writes bench/results/bench_preintegration.txt.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
import amrstitch  # noqa: E402

import common  # noqa: E402
import generated  # noqa: E402

SETTINGS = [
    ("samples", 1),
    ("samples", 2),
    ("samples", 4),
    ("preintegrated", 1),
    ("preintegrated", 2),
]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--out", default=str(common.RESULTS / "bench_preintegration.txt"))
    args = ap.parse_args()
    h = generated.production_hierarchy("gen_3.7M")
    box = common.bounding_box(h)
    view = common.oblique_view(h, args.size, args.size)
    tf = common.tf_by_volume(generated.production_field, box)
    cam = view.camera()
    mesh = amrstitch.Mesh(h)
    truth = common.truth_image(generated.production_field, box, view, tf, n=1024)
    times: dict[tuple[str, int], list[float]] = {s: [] for s in SETTINGS}
    images = {}
    for _ in range(args.runs):
        for integration, n in SETTINGS:
            t = time.perf_counter()
            p = amrstitch.render_image(
                mesh, cam, tf, threads=args.threads, integration=integration, samples_per_cell=n
            )
            times[(integration, n)].append(time.perf_counter() - t)
            images[(integration, n)] = p.image
    lines = [
        f"# bench on commit {common.measured_commit()}, gen_3.7M {args.size}^2, final pass, "
        f"threads={args.threads}, median of {args.runs} interleaved runs",
        "integration     per cell  median s     min s  RMSE truth   max truth",
    ]
    for integration, n in SETTINGS:
        ts = times[(integration, n)]
        rmse, mx = common.errors(images[(integration, n)], truth)
        lines.append(
            f"{integration:<15} {n:>8} {statistics.median(ts):9.3f} {min(ts):9.3f}"
            f"  {rmse:10.2e}  {mx:10.2e}"
        )
    text = "\n".join(lines) + "\n"
    print(text, end="")
    Path(args.out).write_text(text)


if __name__ == "__main__":
    main()
