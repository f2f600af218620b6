#!/usr/bin/env python3
"""cibuildwheel's test step: the installed wheel next to this platform's bpy, core tests.

Installs bpy 4.5 (Python 3.11) or 5.2 (Python 3.13) when PyPI has it for this platform
(none for Linux arm64, none of 5.x for Intel macOS), imports both in one process (the
way Blender loads the extension's wheel), then runs the core tests that need no shared
data set against the installed wheel.

    python .ci/ci_test_wheel.py PROJECT_DIR
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

CORE_TESTS = [
    "test_camera.py",
    "test_hierarchy_validation.py",
    "test_mesh_invariants.py",
    "test_readers_corrupt.py",
    "test_readers_npz.py",
    "test_render_cases.py",
    "test_render_extremes.py",
    "test_render_progressive.py",
    "test_render_quality.py",
    "test_render_watertight.py",
    "test_transfer_function.py",
]
BPY = {(3, 11): "bpy==4.5.*", (3, 13): "bpy==5.2.*"}


def main(project: Path) -> int:
    pip = [sys.executable, "-m", "pip", "install", "-q"]
    spec = BPY.get(sys.version_info[:2])
    has_bpy = spec is not None and subprocess.run([*pip, spec]).returncode == 0
    probe = "import amrstitch; print('amrstitch', amrstitch.__version__, amrstitch._core.__file__)"
    if has_bpy:
        probe = "import bpy; print('bpy', bpy.app.version_string); " + probe
    else:
        print(f"ci_test_wheel: no {spec} for this platform on PyPI; testing without bpy")
    subprocess.run([sys.executable, "-c", probe], check=True)
    tests = [str(project / "tests" / t) for t in CORE_TESTS]
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *tests],
                          cwd=project / "tests").returncode  # fmt: skip


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1])))
