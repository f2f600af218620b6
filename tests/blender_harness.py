"""Run a script inside a bare headless Blender with the built extension zip installed.

The parent side (`run_in_blender`) starts a fresh Python subprocess of a venv that has
the `bpy` module (.venv: bpy 5.2 / Python 3.13; .venv311: bpy 4.5 and .venv42: bpy 4.2,
both Python 3.11), with its own temporary user folders and without the developer's
PYTHONPATH. The child side
(this file run as a script) imports bpy, installs dist/amr_stitch-*.zip into the
`user_default` repository, enables it, runs the given script and writes a JSON result.

Inside the script these names exist: `bpy`, `ADDON` (the add-on's module name,
`bl_ext.user_default.amr_stitch`), `ARGS` (extra arguments, a dict) and `RESULT` (a
dict that is written back as JSON).

`amrstitch` is only importable from the extension's bundled wheel: a meta-path finder
refuses any other copy (a venv install or a dev build), so a passing test proves the
zip works on its own.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VENVS = {
    "5.2": ROOT / ".venv" / "bin" / "python",
    "4.5": ROOT / ".venv311" / "bin" / "python",
    "4.2": ROOT / ".venv42" / "bin" / "python",
}
USER_DIRS = ("CONFIG", "SCRIPTS", "EXTENSIONS", "RESOURCES", "DATAFILES")
REPO = "user_default"
ADDON_ID = "amr_stitch"


def data_dir() -> Path:
    """The shared real datasets: ../shared/data from the project root (or a parent's)."""
    for parent in (ROOT, *ROOT.parents):
        candidate = parent.parent / "shared" / "data"
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"no shared/data next to {ROOT} or its parents")


class BlenderError(RuntimeError):
    """The child Blender failed; the message holds its output."""


def extension_zip() -> Path:
    # One zip per platform is built; this machine runs the linux-x64 one.
    found = sorted((ROOT / "dist").glob(f"{ADDON_ID}-*-linux_x64.zip"))
    if len(found) != 1:
        raise FileNotFoundError(
            f"expected one {ADDON_ID}-*-linux_x64.zip in dist/, found {found} "
            "(build it: bash .ci/dev.sh build)"
        )
    return found[0]


def child_env(tmp: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("BLENDER_", "PYTHON"))}
    for name in USER_DIRS:
        path = tmp / name.lower()
        path.mkdir(parents=True, exist_ok=True)
        env[f"BLENDER_USER_{name}"] = str(path)
    env["HOME"] = str(tmp / "home")  # nothing from ~/.config/blender leaks in
    (tmp / "home").mkdir(exist_ok=True)
    return env


def run_in_blender(
    script: str | Path,
    *,
    blender: str = "5.2",
    args: dict | None = None,
    zip_path: Path | None = None,
    timeout: float = 180.0,
    workdir: Path | None = None,
) -> dict:
    """Run `script` (source text or a .py path) in a bare Blender; return its RESULT dict."""
    python = VENVS[blender]
    zip_path = Path(zip_path) if zip_path else extension_zip()
    with tempfile.TemporaryDirectory(prefix="amr-blender-") as tmp_name:
        tmp = Path(tmp_name)
        source = Path(script).read_text() if isinstance(script, Path) else script
        script_file = tmp / "script.py"
        script_file.write_text(source)
        result_file = tmp / "result.json"
        cmd = [
            str(python), str(Path(__file__).resolve()), "--zip", str(zip_path),
            "--script", str(script_file), "--result", str(result_file),
            "--args", json.dumps(args or {}),
        ]  # fmt: skip
        proc = subprocess.run(
            cmd,
            env=child_env(tmp),
            cwd=workdir or tmp,
            capture_output=True,
            text=True,
            timeout=timeout,
        )
        if proc.returncode != 0 or not result_file.exists():
            raise BlenderError(
                f"Blender {blender} child failed (rc={proc.returncode})\n"
                f"--- stdout\n{proc.stdout[-4000:]}\n--- stderr\n{proc.stderr[-4000:]}"
            )
        result = json.loads(result_file.read_text())
        result["_stdout"], result["_stderr"] = proc.stdout, proc.stderr
        return result


# ----------------------------------------------------------------------------- child side


def _guard_amrstitch(site_dir: str) -> None:
    """Let `import amrstitch` find only the copy under the extension's site-packages."""
    import importlib.abc
    import importlib.machinery

    class OnlyBundled(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):  # noqa: ANN001, ANN201
            if name != "amrstitch":
                return None
            spec = importlib.machinery.PathFinder.find_spec(name, [site_dir])
            if spec is None:
                raise ImportError(f"amrstitch is not in the extension's wheels ({site_dir})")
            return spec

    sys.meta_path.insert(0, OnlyBundled())


def _child_main(argv: list[str]) -> int:
    import argparse
    import runpy
    import sysconfig

    parser = argparse.ArgumentParser()
    parser.add_argument("--zip", required=True)
    parser.add_argument("--script", required=True)
    parser.add_argument("--result", required=True)
    parser.add_argument("--args", default="{}")
    opts = parser.parse_args(argv)

    sys.modules.pop("amrstitch", None)
    import bpy

    ext_root = bpy.utils.user_resource("EXTENSIONS")
    py = "python{}.{}".format(*sys.version_info[:2])
    _guard_amrstitch(os.path.join(ext_root, ".local", "lib", py, "site-packages"))
    info = {
        "blender_version": bpy.app.version_string,
        "python_version": sysconfig.get_python_version(),
        "background": bpy.app.background,
        "user_dirs": {
            r: bpy.utils.user_resource(r) for r in ("CONFIG", "SCRIPTS", "EXTENSIONS", "DATAFILES")
        },
        "user_resource_root": bpy.utils.resource_path("USER"),
        "addons_before": sorted(bpy.context.preferences.addons.keys()),
    }
    status = bpy.ops.extensions.package_install_files(
        filepath=opts.zip, repo=REPO, enable_on_install=True
    )
    info["install_status"] = sorted(status)
    addon = f"bl_ext.{REPO}.{ADDON_ID}"
    info["addon_enabled"] = addon in bpy.context.preferences.addons
    # Blender itself must put the wheels' folder on sys.path (the guard only narrows).
    site_dir = os.path.join(ext_root, ".local", "lib", py, "site-packages")
    info["wheel_site_on_path"] = os.path.normpath(site_dir) in map(os.path.normpath, sys.path)
    result: dict = {"info": info}
    runpy.run_path(
        opts.script,
        init_globals={"bpy": bpy, "ADDON": addon, "ARGS": json.loads(opts.args), "RESULT": result},
        run_name="__amr_test__",
    )
    with open(opts.result, "w") as fh:
        json.dump(result, fh, default=str)
    return 0


if __name__ == "__main__":
    sys.exit(_child_main(sys.argv[1:]))
