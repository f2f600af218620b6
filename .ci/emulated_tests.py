#!/usr/bin/env python3
"""Run the core tests on the linux-arm64 cp311 wheel under qemu-user emulation.

This machine is x86_64, so the aarch64 module is run by `qemu-aarch64` (Debian's
`qemu-user`) inside a small arm64 root made from Debian's own arm64 packages of
Python 3.11, NumPy and pytest: `apt-get download`-style fetching with a private apt
state in build/arm64-root (the machine's dpkg and apt configuration are left as they
are), then `dpkg-deb -x` of each package. The wheel is unpacked next to it and the
tests of .ci/ci_test_wheel.py (those that need no shared data set) import it from there.

    .venv/bin/python .ci/emulated_tests.py [PYTEST_ARGS]  # after a linux-arm64 build
"""

from __future__ import annotations

import glob
import os
import shutil
import subprocess
import sys
import time
import tomllib
import zipfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ci_test_wheel import CORE_TESTS  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
WORK = ROOT / "build" / "arm64-root"
SYSROOT = WORK / "root"
PACKAGES = ["python3.11", "python3-numpy", "python3-pytest"]  # Debian 12: 3.11, NumPy 1.24
# A library Debian's postinst scripts would link with update-alternatives.
ALTERNATIVES = {"libblas.so.3": "blas/libblas.so.3", "liblapack.so.3": "lapack/liblapack.so.3"}
QEMU = "qemu-aarch64"


def apt_options() -> list[str]:
    """apt with its own state and cache under WORK, for arm64 only."""
    state, cache, parts = WORK / "apt-state", WORK / "apt-cache", WORK / "apt-sources"
    for d in (state / "lists" / "partial", cache / "archives" / "partial", parts):
        d.mkdir(parents=True, exist_ok=True)
    (state / "status").touch()
    for src in glob.glob("/etc/apt/sources.list.d/*.sources") + glob.glob(
        "/etc/apt/sources.list.d/*.list"
    ):
        shutil.copy2(src, parts)
    if Path("/etc/apt/sources.list").is_file():
        shutil.copy2("/etc/apt/sources.list", parts / "main.list")
    return [
        f"-oDir::State={state}",
        f"-oDir::State::status={state / 'status'}",
        f"-oDir::Cache={cache}",
        "-oDir::Etc::SourceList=/dev/null",
        f"-oDir::Etc::SourceParts={parts}",
        "-oAPT::Architecture=arm64",
        "-oAPT::Architectures::=arm64",
        "-oAPT::Install-Recommends=0",
        "-oDebug::NoLocking=1",
    ]


def make_sysroot() -> Path:
    """The arm64 root with python3.11 (made once; `rm -rf build/arm64-root` to redo)."""
    python = SYSROOT / "usr" / "bin" / "python3.11"
    if python.is_file():
        return python
    opts = apt_options()
    subprocess.run(["apt-get", *opts, "-q", "update"], check=True, stdout=subprocess.DEVNULL)
    subprocess.run(
        ["apt-get", *opts, "-q", "-y", "install", "--download-only", *PACKAGES],
        check=True, stdout=subprocess.DEVNULL,
    )  # fmt: skip
    tmp = WORK / "root.tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    for deb in sorted((WORK / "apt-cache" / "archives").glob("*.deb")):
        subprocess.run(["dpkg-deb", "-x", str(deb), str(tmp)], check=True)
    libdir = tmp / "usr" / "lib" / "aarch64-linux-gnu"
    for name, target in ALTERNATIVES.items():
        if not (libdir / name).exists():
            (libdir / name).symlink_to(target)
    shutil.rmtree(SYSROOT, ignore_errors=True)
    tmp.rename(SYSROOT)
    return python


def launcher(python: Path) -> Path:
    """An x86_64 script standing for the arm64 python: qemu gets it as argv[0], so it is
    also the emulated Python's sys.executable, and tests that start `sys.executable` in
    a subprocess start it under qemu again (no binfmt_misc registration needed)."""
    path = WORK / "bin" / "python3.11"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f'#!/bin/sh\nexec {QEMU} -L "{SYSROOT}" -0 "$0" "{python}" "$@"\n')
    path.chmod(0o755)
    return path


def unpack_wheel() -> Path:
    version = tomllib.loads((ROOT / "blender_manifest.toml").read_text())["version"]
    wheels = sorted((ROOT / "dist" / "wheels").glob(f"amrstitch-{version}-cp311-*_aarch64.whl"))
    if len(wheels) != 1:
        raise SystemExit(f"emulated_tests: want one cp311 aarch64 wheel, found {wheels}")
    site = WORK / "site"
    shutil.rmtree(site, ignore_errors=True)
    with zipfile.ZipFile(wheels[0]) as z:
        z.extractall(site)
    print(f"emulated_tests: {wheels[0].name}")
    return site


def main() -> int:
    if shutil.which(QEMU) is None:
        raise SystemExit(f"emulated_tests: {QEMU} not found (Debian package qemu-user)")
    python = make_sysroot()
    site = unpack_wheel()
    env = dict(os.environ, PYTHONPATH=str(site), PYTHONDONTWRITEBYTECODE="1")
    env.pop("PYTHONHOME", None)
    run = [str(launcher(python))]
    probe = (
        "import platform, numpy, amrstitch; "
        "print(platform.machine(), 'numpy', numpy.__version__, 'amrstitch', "
        "amrstitch.__version__, amrstitch._core.__file__)"
    )
    subprocess.run([*run, "-c", probe], env=env, check=True)
    tests = [str(ROOT / "tests" / t) for t in CORE_TESTS] + sys.argv[1:]
    start = time.monotonic()
    rc = subprocess.run(
        # Debian 12's pytest 7 still has the nose plugin, which would call module-level
        # functions named setup() as module fixtures; pytest 8 (the venvs') has none.
        [*run, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:nose", *tests],
        env=env, cwd=ROOT / "tests",
    ).returncode  # fmt: skip
    print(f"emulated_tests: pytest under {QEMU}: {time.monotonic() - start:.0f} s, rc {rc}")
    return rc


if __name__ == "__main__":
    sys.exit(main())
