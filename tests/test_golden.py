"""Golden images: the renderer against stored reference EXRs (tests/golden/).

Each golden is a scene of oracle_cases.GOLDEN rendered once and stored as half-float EXR.
The test renders it again and requires every pixel and channel within GOLDEN_TOL of the
stored image: half-float storage rounds by at most 4.9e-4 (golden_io.HALF), the rest is
room for compilers and platforms (FMA contraction, libm) that change float32 output by a
few 1e-7. A change of the picture larger than that fails; the test then writes the new
image and the absolute difference beside each other outside the repository (see
golden_io.failure_dir) and names them. If the change is intended, regenerate the goldens
(tests/golden/README.md) and have the new images reviewed.

Each golden is also compared with the oracle (tests/oracle.py) within the oracle test's
tolerance plus the half-float rounding, so a wrong golden cannot pass silently.
"""

from __future__ import annotations

import numpy as np
import pytest
from golden_io import GOLDEN_DIR, HALF, failure_dir, read_exr, write_exr
from oracle_cases import GOLDEN, reference, rendered, tolerance

GOLDEN_TOL = HALF + 1e-4


def golden_path(name: str):
    return GOLDEN_DIR / f"{name}.exr"


@pytest.mark.parametrize("name", list(GOLDEN))
def test_render_matches_golden(name):
    path = golden_path(name)
    assert path.exists(), f"{path} missing: run tests/golden/regenerate.py"
    want = read_exr(path)
    got = rendered(GOLDEN[name]).image
    assert got.shape == want.shape, (got.shape, want.shape)
    diff = np.abs(got - want)
    if diff.max() > GOLDEN_TOL:
        out = failure_dir()
        new, delta = out / f"{name}.new.exr", out / f"{name}.diff.exr"
        write_exr(new, got, half=False)
        write_exr(delta, diff, half=False)
        pytest.fail(
            f"{name}: max difference {diff.max():.3g} > {GOLDEN_TOL:.3g} in "
            f"{int((diff.max(-1) > GOLDEN_TOL).sum())} pixels; new image {new}, "
            f"difference {delta}, golden {path}"
        )


@pytest.mark.parametrize("name", list(GOLDEN))
def test_golden_agrees_with_oracle(name):
    v = GOLDEN[name]
    want = read_exr(golden_path(name))
    diff = float(np.abs(want - reference(v).image).max())
    tol = tolerance(v) + HALF
    assert diff <= tol, (name, diff, tol)
