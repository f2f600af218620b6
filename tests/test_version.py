"""The version is written once, in blender_manifest.toml; everything else reads it."""

import re
import tomllib
import zipfile
from pathlib import Path

import amrstitch

ROOT = Path(__file__).resolve().parent.parent
MANIFEST = tomllib.loads((ROOT / "blender_manifest.toml").read_text())
VERSION = MANIFEST["version"]


def test_no_other_file_writes_the_version():
    pyproject = tomllib.loads((ROOT / "native" / "pyproject.toml").read_text())
    assert "version" not in pyproject["project"] and "version" in pyproject["project"]["dynamic"]
    assert MANIFEST["wheels"] == []  # filled in from dist/wheels when the zips are staged
    init = (ROOT / "native" / "python" / "amrstitch" / "__init__.py").read_text()
    assert VERSION not in init


def test_package_wheels_and_zips_carry_the_manifest_version():
    assert re.fullmatch(r"\d+\.\d+\.\d+", VERSION)
    assert amrstitch.__version__ == VERSION
    wheels = sorted((ROOT / "dist" / "wheels").glob("amrstitch-*.whl"))
    assert wheels and {w.name.split("-")[1] for w in wheels} == {VERSION}
    for w in wheels:
        with zipfile.ZipFile(w) as z:
            assert f'__version__ = "{VERSION}"' in z.read("amrstitch/_version.py").decode()
            assert (
                f"Version: {VERSION}\n"
                in z.read(f"amrstitch-{VERSION}.dist-info/METADATA").decode()
            )
    zips = sorted((ROOT / "dist").glob(f"{MANIFEST['id']}-*.zip"))
    assert zips and all(z.name.startswith(f"{MANIFEST['id']}-{VERSION}-") for z in zips)
    for path in zips:
        with zipfile.ZipFile(path) as z:
            staged = tomllib.loads(z.read("blender_manifest.toml").decode())
        platform = path.stem.rsplit("-", 1)[1].replace("_", "-")
        assert staged["version"] == VERSION
        assert staged["build"]["generated"]["platforms"] == [platform]
        assert staged["wheels"] and all(f"-{VERSION}-" in w for w in staged["wheels"])
