"""How far each oracle comparison's difference exceeds its sampling tolerance, that is,
the allowance it needs (oracle_cases.py's docstring quotes these). Not a test.

    PYTHONPATH=native/python .venv/bin/python tests/measure_allowances.py   # ~1 min
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
import oracle  # noqa: E402
import test_render_oracle as cases  # noqa: E402
from oracle_cases import FLOAT32, GOLDEN, View, compare  # noqa: E402

import amrstitch  # noqa: E402

from amr_cases import CASES, linear_field  # noqa: E402

WEIGHTS = {"level_opacity": (0.4, 1.6, 0.7), "level_saturation": (0.2, 1.0, 3.0)}


def views() -> list[tuple[str, View]]:
    out = [(f"{n} {m}", View(n, mapping=m)) for n in CASES for m in ("exact", "linear")]
    out.append(("background", View("lshape_r2", background=(0.2, 0.3, 0.4, 1.0))))
    for order in ("top-down", "bottom-up"):
        for k in (0, 1):
            out.append((f"pass {order} {k}", View("mixed_2_4", order=order, pass_index=k)))
    for order, k in (("top-down", -1), ("bottom-up", 1)):
        v = View("mixed_2_4", order=order, pass_index=k, **WEIGHTS)
        out.append((f"weights {order} {k}", v))
    for v in cases.SHARED:
        out.append((f"{v.data} {v.mapping} {v.scale} {v.order} {v.pass_index}", v))
    out += [(f"golden {k}", v) for k, v in GOLDEN.items()]
    return [(label, dataclasses.replace(v, allowance=0.0)) for label, v in out]


def main() -> None:
    print(f"{'view':60s} {'diff':>9s} {'sampling':>9s} {'needs':>9s}")
    for label, v in views():
        diff, tol, _ = compare(v)
        print(f"{label:60s} {diff:9.2e} {tol:9.2e} {max(0.0, diff - tol):9.2e}", flush=True)
    for name, axis in (("mixed_2_4", 0), ("mixed_2_4", 1), ("lshape_r3", 2)):
        h, (lo, hi), cam, tf = cases._axis_view(name, axis)
        scene = oracle.analytic_scene(linear_field, lo, hi)
        ref = oracle.render(scene, cam, tf, step=0.001)
        mesh = amrstitch.Mesh(h)
        img = amrstitch.render_image(mesh, cam, tf, samples_per_cell=64, mapping="exact")
        diff = float(np.abs(img.image - ref.image).max())
        tol = 4 * float(ref.error.max()) + FLOAT32
        print(
            f"{'linear field ' + name + ' axis ' + str(axis):60s} {diff:9.2e} {tol:9.2e} "
            f"{max(0.0, diff - tol):9.2e}"
        )


if __name__ == "__main__":
    main()
