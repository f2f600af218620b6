#!/usr/bin/env python3
"""Build and validate the Blender extension zip with Blender's own tool.

Stages exactly what a user needs (manifest, __init__.py, addon/, wheels/) into
build/extension-stage, then runs `blender_ext.py build` and `blender_ext.py validate`
(shipped in the bpy wheel under scripts/addons_core/bl_pkg/cli/) so the zip lands in
dist/, e.g. dist/amr_stitch-0.1.0-linux_x64.zip.

    .venv/bin/python .ci/build_extension.py
"""

from __future__ import annotations

import importlib.util
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STAGE = ROOT / "build" / "extension-stage"
DIST = ROOT / "dist"
WHEELS = DIST / "wheels"


def bpy_scripts_dir() -> Path:
    spec = importlib.util.find_spec("bpy")
    if spec is None or not spec.submodule_search_locations:
        raise SystemExit("build_extension: the bpy module is not installed in this Python")
    bpy_dir = Path(next(iter(spec.submodule_search_locations)))
    found = sorted(bpy_dir.glob("*/scripts/addons_core/bl_pkg/cli/blender_ext.py"))
    if not found:
        raise SystemExit(f"build_extension: blender_ext.py not found under {bpy_dir}")
    return found[-1].parents[3]


def staged_manifest(text: str, wheels: list[str]) -> str:
    """The manifest with its wheels list replaced by the wheels actually built."""
    listed = ",\n".join(f'  "./wheels/{w}"' for w in wheels)
    new, n = re.subn(r"^wheels\s*=\s*\[.*?\]", f"wheels = [\n{listed},\n]", text, flags=re.S | re.M)
    if n != 1:
        raise SystemExit("build_extension: blender_manifest.toml has no single wheels list")
    return new


def stage() -> dict:
    manifest_text = (ROOT / "blender_manifest.toml").read_text()
    manifest = tomllib.loads(manifest_text)
    version = manifest["version"]
    wheels = sorted(p.name for p in WHEELS.glob(f"amrstitch-{version}-*.whl"))
    pythons = {w.split("-")[2] for w in wheels}
    if pythons != {"cp311", "cp313"} or len(wheels) != 2:
        raise SystemExit(
            f"build_extension: need one cp311 and one cp313 wheel of version {version} "
            f"in {WHEELS}, found {wheels} (run `bash .ci/dev.sh build`)"
        )
    listed = sorted(Path(w).name for w in manifest["wheels"])
    if listed != wheels:
        print(f"build_extension: manifest lists {listed}, staging {wheels}")

    if STAGE.exists():
        shutil.rmtree(STAGE)
    (STAGE / "wheels").mkdir(parents=True)
    (STAGE / "blender_manifest.toml").write_text(staged_manifest(manifest_text, wheels))
    shutil.copy2(ROOT / "__init__.py", STAGE / "__init__.py")
    shutil.copytree(
        ROOT / "addon", STAGE / "addon", ignore=shutil.ignore_patterns("__pycache__", "*.pyc")
    )
    for w in wheels:
        shutil.copy2(WHEELS / w, STAGE / "wheels" / w)
    return manifest


def main() -> int:
    manifest = stage()
    scripts = bpy_scripts_dir()
    tool = scripts / "addons_core" / "bl_pkg" / "cli" / "blender_ext.py"
    # The same tag list `blender --command extension build` validates against.
    tags = scripts / "modules" / "_bpy_internal" / "extensions" / "tags.py"
    zip_name = f"{manifest['id']}-{manifest['version']}-linux_x64.zip"
    DIST.mkdir(exist_ok=True)
    for old in DIST.glob(f"{manifest['id']}-*.zip"):
        old.unlink()
    run = [sys.executable, str(tool)]
    subprocess.run(
        [*run, "build", "--source-dir", str(STAGE), "--output-dir", str(DIST),
         "--split-platforms", "--valid-tags", str(tags)],
        check=True,
    )  # fmt: skip
    out = DIST / zip_name
    if not out.is_file():
        raise SystemExit(f"build_extension: expected {out} was not built")
    subprocess.run([*run, "validate", "--valid-tags", str(tags), str(out)], check=True)
    print(f"build_extension: {out.relative_to(ROOT)} ({out.stat().st_size} bytes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
