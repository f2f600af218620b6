"""How long finding a 100-step plotfile series and reading its times takes (headers only).

    .venv/bin/python bench/bench_series_import.py

The Blender side (import of the same kind of series, boxes of one step included) is
timed by tests/test_addon_engine.py, which prints it with `pytest -s`.
"""

import shutil
import sys
import tempfile
import time
from pathlib import Path

from amrstitch import series

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from series_data import write_series  # noqa: E402


def main(steps: int = 100, repeats: int = 5) -> None:
    tmp = Path(tempfile.mkdtemp(prefix="amr-series-"))
    try:
        write_series(tmp, steps=1)
        for n in range(1, steps):
            shutil.copytree(tmp / "plt00000", tmp / f"plt{n:05d}")
        best = float("inf")
        for _ in range(repeats):
            start = time.perf_counter()
            found = series.discover(tmp / f"plt{steps // 2:05d}")
            [series.step_time(s.path) for s in found]
            best = min(best, time.perf_counter() - start)
        print(f"{len(found)} plotfile steps: discover + header times, best of {repeats}: "
              f"{best * 1e3:.1f} ms")  # fmt: skip
    finally:
        shutil.rmtree(tmp)


if __name__ == "__main__":
    main()
