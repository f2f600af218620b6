#!/usr/bin/env python3
"""Build and validate one Blender extension zip per platform with Blender's own tool.

Stages exactly what a user needs (manifest, __init__.py, addon/, wheels/) into
build/extension-stage, then runs `blender_ext.py build --split-platforms` and
`blender_ext.py validate` (shipped in the bpy wheel under scripts/addons_core/bl_pkg/cli/),
so one zip per platform lands in dist/, e.g. dist/amr_stitch-0.1.0-linux_x64.zip, each
holding only its own wheels. The platforms are those with a cp311 and a cp313 wheel in
dist/wheels (linux-x64 is required: it is what the tests install); the staged manifest
gets that platform list and wheel list.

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


PYTHONS = {"cp311", "cp313"}  # Blender 4.2-5.0 and 5.1+


def blender_platform(wheel: str) -> str:
    """amrstitch-0.1.0-cp313-cp313-manylinux_2_28_aarch64.whl -> linux-arm64."""
    tag = wheel[: -len(".whl")].split("-")[-1]
    system = "linux" if "linux" in tag else "macos" if tag.startswith("macosx") else "windows"
    arch = "x64" if tag.endswith(("x86_64", "amd64")) else "arm64"
    if not tag.endswith(("x86_64", "amd64", "aarch64", "arm64")):
        raise SystemExit(f"build_extension: unknown platform tag in {wheel}")
    return f"{system}-{arch}"


def complete_platforms(wheels: list[str]) -> list[str]:
    """The platforms that have a wheel for every Python Blender uses."""
    have: dict[str, set[str]] = {}
    for w in wheels:
        have.setdefault(blender_platform(w), set()).add(w.split("-")[2])
    return sorted(p for p, pys in have.items() if pys == PYTHONS)


def replace_list(text: str, key: str, items: list[str]) -> str:
    listed = "".join(f'  "{i}",\n' for i in items)
    new, n = re.subn(rf"^{key}\s*=\s*\[.*?\]", f"{key} = [\n{listed}]", text, flags=re.S | re.M)
    if n != 1:
        raise SystemExit(f"build_extension: blender_manifest.toml has no single {key} list")
    return new


def staged_manifest(text: str, wheels: list[str], platforms: list[str]) -> str:
    """The manifest with its platforms and wheels lists set to what was built."""
    text = replace_list(text, "platforms", platforms)
    return replace_list(text, "wheels", [f"./wheels/{w}" for w in wheels])


def stage() -> tuple[dict, list[str]]:
    manifest_text = (ROOT / "blender_manifest.toml").read_text()
    manifest = tomllib.loads(manifest_text)
    version = manifest["version"]
    found = sorted(p.name for p in WHEELS.glob(f"amrstitch-{version}-*.whl"))
    platforms = complete_platforms(found)
    if "linux-x64" not in platforms:
        raise SystemExit(
            f"build_extension: need a cp311 and a cp313 linux-x64 wheel of version {version} "
            f"in {WHEELS}, found {found} (run `bash .ci/dev.sh build`)"
        )
    wheels = [w for w in found if blender_platform(w) in platforms]
    for w in wheels:
        if sum(blender_platform(o) == blender_platform(w) and o.split("-")[2] == w.split("-")[2]
               for o in wheels) != 1:  # fmt: skip
            raise SystemExit(f"build_extension: more than one wheel like {w} in {WHEELS}")

    if STAGE.exists():
        shutil.rmtree(STAGE)
    (STAGE / "wheels").mkdir(parents=True)
    (STAGE / "blender_manifest.toml").write_text(staged_manifest(manifest_text, wheels, platforms))
    shutil.copy2(ROOT / "__init__.py", STAGE / "__init__.py")
    shutil.copytree(
        ROOT / "addon", STAGE / "addon", ignore=shutil.ignore_patterns("__pycache__", "*.pyc")
    )
    for w in wheels:
        shutil.copy2(WHEELS / w, STAGE / "wheels" / w)
    return manifest, platforms


def main() -> int:
    manifest, platforms = stage()
    scripts = bpy_scripts_dir()
    tool = scripts / "addons_core" / "bl_pkg" / "cli" / "blender_ext.py"
    # The same tag list `blender --command extension build` validates against.
    tags = scripts / "modules" / "_bpy_internal" / "extensions" / "tags.py"
    DIST.mkdir(exist_ok=True)
    for old in DIST.glob(f"{manifest['id']}-*.zip"):
        old.unlink()
    run = [sys.executable, str(tool)]
    subprocess.run(
        [*run, "build", "--source-dir", str(STAGE), "--output-dir", str(DIST),
         "--split-platforms", "--valid-tags", str(tags)],
        check=True,
    )  # fmt: skip
    for platform in platforms:
        out = DIST / f"{manifest['id']}-{manifest['version']}-{platform.replace('-', '_')}.zip"
        if not out.is_file():
            raise SystemExit(f"build_extension: expected {out} was not built")
        subprocess.run([*run, "validate", "--valid-tags", str(tags), str(out)], check=True)
        print(f"build_extension: {out.relative_to(ROOT)} ({out.stat().st_size} bytes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
