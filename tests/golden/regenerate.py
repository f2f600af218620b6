"""Regenerate the golden images of tests/test_golden.py (a reviewed change).

    .venv/bin/python tests/golden/regenerate.py            # all of oracle_cases.GOLDEN
    .venv/bin/python tests/golden/regenerate.py plt_eb_3d  # some of them

Renders each scene with the amrstitch that Python imports (set PYTHONPATH=native/python
for a dev build), checks it against the oracle first (refusing to write a golden that
disagrees with it beyond the oracle test's tolerance) and writes <name>.exr (half float,
zip) beside this script.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402
from golden_io import GOLDEN_DIR, write_exr  # noqa: E402
from oracle_cases import GOLDEN, reference, rendered, tolerance  # noqa: E402


def main(names: list[str]) -> int:
    unknown = set(names) - set(GOLDEN)
    if unknown:
        print("unknown goldens:", *sorted(unknown), "; known:", *GOLDEN)
        return 2
    bad = 0
    for name in names or list(GOLDEN):
        v = GOLDEN[name]
        img = rendered(v).image
        diff = float(np.abs(img - reference(v).image).max())
        tol = tolerance(v)
        if diff > tol:
            print(f"{name}: differs from the oracle by {diff:.3g} > {tol:.3g}; not written")
            bad += 1
            continue
        path = GOLDEN_DIR / f"{name}.exr"
        write_exr(path, img)
        print(
            f"{name}: written {path} ({path.stat().st_size} bytes; oracle {diff:.2g} <= {tol:.2g})"
        )
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
