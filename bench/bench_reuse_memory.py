"""What progressive reuse costs in memory and saves in time, per reuse_memory_mb budget.

    PYTHONPATH=native/python .venv/bin/python bench/bench_reuse_memory.py \
        [--case gen_3.7M] [--size 1920x1080] [--threads 2] [--budgets 0 128 256 512]

For each budget, a child process builds the case's mesh, renders every progressive pass
three times (bench_production's view and transfer function) and reports the median time
and its peak RSS (VmHWM) before and after rendering. A table goes to stdout.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time

import amrstitch

import common
import generated


def child(case: str, size: str, threads: int, budget: float) -> None:
    w, _, hp = size.partition("x")
    h = generated.production_hierarchy(case)
    tf = common.tf_by_volume(generated.production_field, common.bounding_box(h))
    mesh = amrstitch.Mesh(h)
    cam = common.oblique_view(h, int(w), int(hp or w)).camera()
    before = common.proc_status_kb("VmHWM") / 1024
    times = []
    for _ in range(3):
        t = time.perf_counter()
        passes = list(amrstitch.render(mesh, cam, tf, threads=threads, reuse_memory_mb=budget))
        times.append(time.perf_counter() - t)
        kept = max(p.stats["reuse_bytes"] for p in passes) / 2**20
        del passes
    peak = common.proc_status_kb("VmHWM") / 1024
    row = dict(all_s=statistics.median(times), before_mb=before, peak_mb=peak, kept=kept)
    print(json.dumps(row))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--case", default="gen_3.7M", choices=sorted(generated.PRODUCTION))
    ap.add_argument("--size", default="1920x1080")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--budgets", type=float, nargs="+", default=[0, 128, 256, 512])
    ap.add_argument("--child", type=float, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child is not None:
        child(a.case, a.size, a.threads, a.child)
        return
    print(f"{a.case}, {a.size}, threads={a.threads}: all passes (median of 3), peak RSS")
    print("| reuse_memory_mb | all passes s | segments kept MB | RSS before render MB | peak MB |")
    print("|---|---|---|---|---|")
    for b in a.budgets:
        cmd = [sys.executable, __file__, "--case", a.case, "--size", a.size]
        cmd += ["--threads", str(a.threads), "--child", str(b)]
        r = json.loads(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)
        print(
            f"| {b:g} | {r['all_s']:.2f} | {r['kept']:.0f} | {r['before_mb']:.0f} "
            f"| {r['peak_mb']:.0f} |"
        )


if __name__ == "__main__":
    main()
