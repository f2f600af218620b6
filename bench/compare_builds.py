"""Two or more builds of amrstitch side by side: their images bit for bit, and their times.

    # builds: a folder that holds the amrstitch package (native/python of a checkout
    # after `.ci/dev.sh devbuild`); copy one aside before changing the core
    cp -r native/python /tmp/before
    ...change, rebuild...
    .venv/bin/python bench/compare_builds.py images before=/tmp/before after=native/python
    .venv/bin/python bench/compare_builds.py times before=/tmp/before after=native/python

images: every pass of many renders (the 7 test layouts, frame 3 and plt2_F; 3 cameras;
default, chain check, bottom-up, exact mapping, pre-integration, level weights, and a
window transfer function transparent below two thirds of the value range), in float64,
by each build in a process of its own; prints how many differ in any bit. With --large
it adds the 3.7M-cell generated case (slower).

times: for each case, one process per build, the builds alternating, `--rounds` rounds;
each process builds the mesh, renders once to warm up, then takes the best of 5 final
passes and of 3 complete progressive renders. Prints the best over the rounds.
"""

from __future__ import annotations

import argparse
import itertools
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

# A transfer function transparent below two thirds of the value range.
WINDOW = [[0.2, 0.3, 1.0, 0.0], [0.2, 0.3, 1.0, 0.0], [1.0, 0.6, 0.1, 0.0], [1.0, 0.9, 0.3, 0.7]]

SETTINGS = {
    "default": {},
    "check": {"check_watertight": True},
    "bottomup": {"order": "bottom-up"},
    "exact": {"mapping": "exact"},
    "pre": {"integration": "preintegrated"},
    "style": {"level_opacity": [1.0, 0.5, 2.0], "level_saturation": [1.0, 0.3, 1.0]},
}

TIME_CASES = [
    "gen_3.7M:bench:1",
    "gen_3.7M:bench:2",
    "gen_3.7M:window:1",
    "amrclaw_frame3:bench:1",
    "amrclaw_frame3:window:1",
    "plt2_F:bench:1",
]


def _imports():
    sys.path[:0] = [str(HERE), str(ROOT / "tests")]
    import amrstitch

    import amr_cases
    import common
    import generated

    return amrstitch, amr_cases, common, generated


def _window(amrstitch, h, unit: float):
    lo, hi = h.value_range
    return amrstitch.TransferFunction(np.array(WINDOW), lo, hi, unit=unit)


def _views(amrstitch, common, h):
    lo, hi = common.bounding_box(h)
    c, w = 0.5 * (lo + hi), float(np.max(hi - lo))
    for d in [(1.0, 0.7, 0.45), (-0.3, 1.0, 0.2), (0.2, -0.4, -1.0)]:
        d = np.array(d) / np.linalg.norm(d)
        yield amrstitch.Camera.look_at(tuple(c + 2.5 * w * d), tuple(c), (0, 0, 1), 30.0, 96, 80)


def dump_images(out: str, large: bool) -> None:
    amrstitch, amr_cases, common, generated = _imports()
    hs = {n: amr_cases.case(n, amr_cases.smooth_field) for n in amr_cases.CASES}
    for name in ("amrclaw_frame3", "plt2_F"):
        path, field = common.SHARED[name]
        hs[name] = amrstitch.load(path, field)
    if large:
        hs["gen_3.7M"] = generated.production_hierarchy("gen_3.7M")
    images = {}
    for name, h in hs.items():
        m = amrstitch.Mesh(h)
        tf = common.tf_for(h)
        runs = {k: (tf, kw) for k, kw in SETTINGS.items()}
        runs["window"] = (_window(amrstitch, h, tf.unit), {})
        runs["window-bu-check"] = (
            _window(amrstitch, h, tf.unit),
            {"order": "bottom-up", "check_watertight": True},
        )
        for n, cam in enumerate(_views(amrstitch, common, h)):
            for sname, (t, kw) in runs.items():
                kw = {k: v[: h.num_levels] if k.startswith("level_") else v for k, v in kw.items()}
                passes = amrstitch.render(m, cam, t, threads=2, image_dtype="float64", **kw)
                for p, rp in enumerate(passes):
                    images[f"{name}/{n}/{sname}/{p}"] = rp.image
    np.savez_compressed(out, **images)


def time_case(spec: str) -> None:
    amrstitch, _, common, generated = _imports()
    name, tfname, threads = spec.split(":")
    th = int(threads)
    if name.startswith("gen_"):
        h = generated.production_hierarchy(name)
        tf = common.tf_by_volume(generated.production_field, common.bounding_box(h))
    else:
        path, field = common.SHARED[name]
        h = amrstitch.load(path, field)
        tf = common.tf_for(h)
    if tfname == "window":
        tf = _window(amrstitch, h, tf.unit)
    cam = common.oblique_view(h, 512, 512).camera()
    m = amrstitch.Mesh(h)
    amrstitch.render_image(m, cam, tf, threads=th)

    def best(fn, n):
        ts = []
        for _ in range(n):
            t = time.perf_counter()
            fn()
            ts.append(time.perf_counter() - t)
        return min(ts)

    final = best(lambda: amrstitch.render_image(m, cam, tf, threads=th), 5)
    progressive = best(lambda: list(amrstitch.render(m, cam, tf, threads=th)), 3)
    print(f"{final:.4f} {progressive:.4f}")


def _child(path: str, *args: str) -> str:
    env = dict(os.environ, PYTHONPATH=os.path.abspath(path))
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", *args]
    return subprocess.run(cmd, env=env, check=True, capture_output=True, text=True).stdout


def compare_images(builds: dict[str, str], large: bool) -> int:
    with tempfile.TemporaryDirectory() as d:
        files = {}
        for name, path in builds.items():
            files[name] = Path(d) / f"{name}.npz"
            _child(path, "images", str(files[name]), "large" if large else "small")
        first, *rest = builds
        ref = np.load(files[first])
        worst = 0
        for other in rest:
            img = np.load(files[other])
            if sorted(img.files) != sorted(ref.files):
                print(f"{other}: other images than {first}")
                return 1
            differ = [k for k in ref.files if not np.array_equal(ref[k], img[k])]
            print(f"{other} against {first}: {len(differ)} of {len(ref.files)} images differ")
            for k in differ[:10]:
                print(f"  {k}: max |difference| {np.abs(ref[k] - img[k]).max():.3e}")
            worst = max(worst, len(differ))
        return 1 if worst else 0


def compare_times(builds: dict[str, str], cases: list[str], rounds: int) -> None:
    best: dict[tuple[str, str], list[float]] = {}
    for case, _, (name, path) in itertools.product(cases, range(rounds), builds.items()):
        final, progressive = (float(v) for v in _child(path, "time", case).split())
        b = best.setdefault((case, name), [final, progressive])
        best[(case, name)] = [min(b[0], final), min(b[1], progressive)]
    names = list(builds)
    print("| case (data:transfer function:threads) | " + " | ".join(names) + " |")
    print("|---" * (len(names) + 1) + "|")
    for case in cases:
        cells = [f"{best[(case, n)][0]:.4f} / {best[(case, n)][1]:.4f}" for n in names]
        print(f"| {case} | " + " | ".join(cells) + " |")
    print("(seconds: best final pass / best complete progressive render, 512^2)")


def main() -> None:
    if len(sys.argv) > 1 and sys.argv[1] == "--child":
        if sys.argv[2] == "images":
            dump_images(sys.argv[3], sys.argv[4] == "large")
        else:
            time_case(sys.argv[3])
        return
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("what", choices=["images", "times"])
    ap.add_argument("builds", nargs="+", help="NAME=FOLDER holding the amrstitch package")
    ap.add_argument("--large", action="store_true", help="images: add the 3.7M-cell case")
    ap.add_argument("--cases", nargs="+", default=TIME_CASES, help="data:bench|window:threads")
    ap.add_argument("--rounds", type=int, default=2)
    args = ap.parse_args()
    builds = dict(b.split("=", 1) for b in args.builds)
    if len(builds) < 2:
        ap.error("give at least two builds")
    if args.what == "images":
        sys.exit(compare_images(builds, args.large))
    compare_times(builds, args.cases, args.rounds)


if __name__ == "__main__":
    main()
