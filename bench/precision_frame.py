"""Issue 12's precision measurements: the same scene scaled by dx (camera and opacity unit
with it) and moved to far-off origins, against the unit scene.

    PYTHONPATH=native/python python bench/precision_frame.py

Prints, per case, the largest image difference from the unit case (max over RGBA) and the
smallest stitch-cell Jacobian of the mesh (relative to the cell volume), or the error
raised. Uses tests/test_render_cases.py's two-level layout (ratio 3 and 2)."""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from test_render_cases import ramp_tf, two_level  # noqa: E402

import amrstitch  # noqa: E402

EYE, TARGET = np.array([-4.0, -6.5, -9.0]), np.array([4.0, 4.0, 4.0])


def render(scale, origin, ratio):
    origin = np.asarray(origin, float)
    h = two_level(ratio=ratio, origin=tuple(origin), dx0=scale)
    mesh = amrstitch.Mesh(h)
    jac = mesh.jacobian_range()[0]
    cam = amrstitch.Camera.look_at(
        origin + EYE * scale, origin + TARGET * scale, (0, 0, 1), 40, 64, 64
    )
    base = ramp_tf()
    tf = amrstitch.TransferFunction(base.rgba, base.vmin, base.vmax, unit=scale)
    img = amrstitch.render_image(mesh, cam, tf, check_watertight=True)
    return img.image, jac, img.stats["unchained_pixels"]


def main() -> None:
    cases = [(s, (0, 0, 0)) for s in (1e-300, 1e-200, 1e-103, 1e-3, 1e103, 1e200, 1e300)]
    cases += [(1e-6, (1e6, -1e6, 5e5)), (1e-3, (2e11, 2e11, 2e11)), (1e-3, (1e12, 0, 0))]
    for ratio in (2, 3):
        ref, jac_ref, _ = render(1.0, (0, 0, 0), ratio)
        print(f"ratio {ratio}: unit case min Jacobian {jac_ref:.6g}")
        for scale, origin in cases:
            label = f"  dx {scale:g} origin {origin}"
            try:
                h = two_level(ratio=ratio, origin=tuple(float(v) for v in origin), dx0=scale)
                jac = amrstitch.Mesh(h).jacobian_range()[0]
            except Exception as e:  # noqa: BLE001
                print(f"{label}: mesh: {type(e).__name__}: {str(e)[:150]}")
                continue
            try:
                img, _, unchained = render(scale, origin, ratio)
                diff = float(np.abs(img.astype(np.float64) - ref).max())
                print(
                    f"{label}: max image diff {diff:.3g}, min Jacobian {jac:.6g}, "
                    f"unchained {unchained}"
                )
            except Exception as e:  # noqa: BLE001
                print(
                    f"{label}: min Jacobian {jac:.6g}; render: {type(e).__name__}: {str(e)[:200]}"
                )


if __name__ == "__main__":
    main()
