"""Cost and error of exact faces against the triangle split (render(faces=...)).

For each shared dataset and the generated shell (bench/generated.py): the final
pass at SIZE^2, threads 1 and 2, faces "triangles" and "exact", median of interleaved
runs; the error of both against quality="reference" (64 samples per cell, exact
mapping, exact faces). Writes bench/results/bench_faces.txt.

    PYTHONPATH=native/python .venv/bin/python bench/bench_faces.py [--size 512] [--runs 3]
"""

from __future__ import annotations

import argparse

import numpy as np

import amrstitch

import common
import generated


def cases():
    for name, (path, field) in common.SHARED.items():
        yield name, amrstitch.load(str(path), field=field)
    yield "shell_48x3", generated.shell_hierarchy(48, 3)


def render_fn(mesh, cam, tf, faces: str, threads: int):
    return lambda: amrstitch.render_image(mesh, cam, tf, faces=faces, threads=threads)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args()
    commit = common.measured_commit()
    lines = [f"# bench_faces.py --size {args.size} --runs {args.runs}, commit {commit}"]
    lines.append("case threads faces median_s ratio rmse_vs_ref max_vs_ref")
    for name, h in cases():
        mesh = amrstitch.Mesh(h)
        tf = common.tf_for(h)
        cam = common.oblique_view(h, args.size, args.size).camera()
        ref = amrstitch.render_image(mesh, cam, tf, quality="reference").image
        for threads in (2, 1):
            fns = {f: render_fn(mesh, cam, tf, f, threads) for f in ("triangles", "exact")}
            med = common.interleaved_medians(fns, args.runs)
            for f in fns:
                img = fns[f]().image
                rmse, mx = common.errors(img, ref)
                lines.append(
                    f"{name} {threads} {f} {med[f]:.4f} {med[f] / med['triangles']:.3f} "
                    f"{rmse:.2e} {mx:.2e}"
                )
                print(lines[-1], flush=True)
    out = common.RESULTS / "bench_faces.txt"
    out.write_text("\n".join(lines) + "\n")
    print("wrote", out)


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
