#!/usr/bin/env python3
"""Build the amrstitch wheels for every platform Blender ships for, with Zig as compiler.

Zig (the `ziglang` package from PyPI) compiles C++ for any target from this machine,
with its own libc++ linked statically and, on Linux, against the glibc 2.28 symbol set,
so the wheels need no container and no libstdc++ of the build machine. Each target
builds with the local CPython 3.11 and 3.13 (`.venv311`, `.venv`): an extension module
only needs the headers of its Python version, and they are the same for every CPU.

    .venv/bin/python .ci/build_wheels.py                 # linux-x64 (what this machine runs)
    .venv/bin/python .ci/build_wheels.py --targets all   # every platform, 5 x 2 wheels

Linux wheels are checked and tagged by `auditwheel repair --plat manylinux_2_28_<arch>`
(it refuses a wheel that needs a newer glibc or any library outside the policy); for
another architecture than this machine's, `auditwheel show` checks and `wheel tags`
writes the tag (repair only knows this machine's policies). The others get their tag
from the target. The finished wheels land in dist/wheels.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import time
from dataclasses import dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import cross_python  # noqa: E402  (.ci/cross_python.py: headers and import library)
import zig_toolchain  # noqa: E402  (.ci/zig_toolchain.py: CMake toolchain files)

ROOT = Path(__file__).resolve().parent.parent
WHEELS = ROOT / "dist" / "wheels"
PYTHONS = {"311": ROOT / ".venv311" / "bin" / "python", "313": ROOT / ".venv" / "bin" / "python"}
MACOS_MIN = "11.0"  # bpy 4.2's own macOS wheels are tagged macosx_11_0 (x86_64 and arm64)


@dataclass(frozen=True)
class Target:
    """One platform of Blender's extension list and how to build for it."""

    platform: str  # Blender's name: linux-x64, macos-arm64, windows-x64, ...
    zig: str  # Zig target triple (with the minimum OS / glibc version)
    system: str  # CMAKE_SYSTEM_NAME
    processor: str  # CMAKE_SYSTEM_PROCESSOR
    wheel_plat: str  # the platform tag of the wheel
    ext_suffix: str  # extension suffix, {v} = 311 / 313

    def owns(self, plat_tag: str) -> bool:
        """Whether a wheel platform tag is this target's (any glibc or macOS version)."""
        os_part, arch = self.wheel_plat.split("_", 1)[0], self.wheel_plat.rsplit("_", 1)[-1]
        if self.system == "Linux":
            os_part, arch = "linux", self.wheel_plat.removeprefix("linux_")
        return plat_tag.endswith("_" + arch) and os_part in plat_tag

    @property
    def audit_plat(self) -> str | None:
        """The manylinux policy auditwheel checks Linux wheels against."""
        if self.system != "Linux":
            return None
        return "manylinux_2_28_" + self.wheel_plat.removeprefix("linux_")


TARGETS = {
    t.platform: t
    for t in (
        Target("linux-x64", "x86_64-linux-gnu.2.28", "Linux", "x86_64", "linux_x86_64",
               ".cpython-{v}-x86_64-linux-gnu.so"),
        Target("linux-arm64", "aarch64-linux-gnu.2.28", "Linux", "aarch64", "linux_aarch64",
               ".cpython-{v}-aarch64-linux-gnu.so"),
        Target("macos-arm64", f"aarch64-macos.{MACOS_MIN}", "Darwin", "arm64",
               f"macosx_{MACOS_MIN.replace('.', '_')}_arm64", ".cpython-{v}-darwin.so"),
        Target("macos-x64", f"x86_64-macos.{MACOS_MIN}", "Darwin", "x86_64",
               f"macosx_{MACOS_MIN.replace('.', '_')}_x86_64", ".cpython-{v}-darwin.so"),
        Target("windows-x64", "x86_64-windows-gnu", "Windows", "AMD64", "win_amd64",
               ".cp{v}-win_amd64.pyd"),
    )
}  # fmt: skip


def build_one(target: Target, py: str, tmp: Path) -> Path:
    """Build the wheel of one (target, Python) into tmp; return its path."""
    python = PYTHONS[py]
    include = Path(
        subprocess.check_output(
            [python, "-c", "import sysconfig; print(sysconfig.get_path('include'))"], text=True
        ).strip()
    )
    toolchain = zig_toolchain.write(ROOT / "build" / "zig" / target.platform, target)
    suffix = target.ext_suffix.format(v=py)
    defines = {"AMRSTITCH_WERROR": "ON"}
    env = dict(os.environ, CMAKE_TOOLCHAIN_FILE=str(toolchain), CMAKE_BUILD_PARALLEL_LEVEL="2")
    if target.platform != host_platform():
        env["_PYTHON_HOST_PLATFORM"] = target.wheel_plat  # the wheel's platform tag
        env["SETUPTOOLS_EXT_SUFFIX"] = suffix  # the module's file name (SKBUILD_SOABI)
        stage = ROOT / "build" / "cross-python" / f"{target.platform}-cp{py}"
        headers = cross_python.include_dir(include, target, stage)
        defines["Python_INCLUDE_DIR"] = str(headers)
        if target.system == "Windows":
            defines["Python_LIBRARY"] = str(
                cross_python.import_library(py, headers, stage, zig_toolchain.zig())
            )
            # FindPython without an interpreter adds the host's -ldl -lm; MinGW has neither
            # (they live in its C runtime), so empty archives satisfy the linker.
            stubs = cross_python.empty_libraries(stage / "stubs", ["dl", "m"], zig_toolchain.zig())
            for kind in ("MODULE", "SHARED"):
                defines[f"CMAKE_{kind}_LINKER_FLAGS"] = f"-s -L{stubs}"
    args = [f"-Ccmake.define.{k}={v}" for k, v in defines.items()]
    args.append(f"-Cbuild-dir={ROOT / 'build' / 'native' / f'{target.platform}-cp{py}'}")
    tmp = tmp / f"{target.platform}-cp{py}"  # one folder per build: builds may run side by side
    tmp.mkdir(parents=True, exist_ok=True)
    for old in tmp.glob("*.whl"):
        old.unlink()
    subprocess.run(
        [python, "-m", "pip", "wheel", "--no-build-isolation", "--no-deps", "-q",
         "-w", str(tmp), *args, str(ROOT / "native")],
        check=True, env=env, cwd=ROOT,
    )  # fmt: skip
    (built,) = tmp.glob("*.whl")
    return built


def host_platform() -> str:
    machine = sysconfig.get_platform()  # e.g. linux-x86_64
    return {"linux-x86_64": "linux-x64", "linux-aarch64": "linux-arm64"}.get(machine, machine)


def finish(built: Path, target: Target) -> Path:
    """Check and tag a Linux wheel with auditwheel; move any wheel into dist/wheels."""
    name, ver, py_tag, abi_tag, _ = built.name[: -len(".whl")].split("-")
    for old in WHEELS.glob(f"{name}-{ver}-{py_tag}-{abi_tag}-*.whl"):
        if target.owns(old.name[: -len(".whl")].split("-")[-1]):
            old.unlink()
    if target.audit_plat is None:
        out = WHEELS / built.name
        shutil.move(built, out)
        return out
    if target.processor == os.uname().machine:
        return repair(built, target.audit_plat)
    return show_and_tag(built, target.audit_plat)


def auditwheel(*args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ)  # auditwheel runs patchelf (pip `patchelf`) from PATH
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    return subprocess.run(
        [sys.executable, "-m", "auditwheel", *args], env=env, capture_output=True, text=True
    )


def repair(built: Path, plat: str) -> Path:
    """This machine's architecture: auditwheel checks the wheel and writes the tag."""
    audit = auditwheel("repair", "--plat", plat, "--only-plat", "-w", str(WHEELS), str(built))
    if audit.returncode != 0:
        raise SystemExit(f"build_wheels: auditwheel refused {built.name}:\n{audit.stderr}")
    name, ver, py_tag, abi_tag, _ = built.name[: -len(".whl")].split("-")
    return WHEELS / f"{name}-{ver}-{py_tag}-{abi_tag}-{plat}.whl"


def show_and_tag(built: Path, plat: str) -> Path:
    """Another architecture: `auditwheel repair` accepts only this machine's policies, but
    `auditwheel show` analyses any wheel. The tag is written (`wheel tags`) only when the
    policy show reports (symbol versions and external libraries together) is plat's or
    an older glibc's, for the same architecture."""
    audit = auditwheel("show", str(built))
    found = re.search(r'platform tag:\s*"manylinux_(\d+)_(\d+)_(\w+)"', audit.stdout)
    want = re.fullmatch(r"manylinux_(\d+)_(\d+)_(\w+)", plat)
    assert want is not None
    if (
        audit.returncode != 0
        or found is None
        or found[3] != want[3]
        or (int(found[1]), int(found[2])) > (int(want[1]), int(want[2]))
    ):
        raise SystemExit(
            f"build_wheels: auditwheel show does not find {built.name} consistent with {plat}:"
            f"\n{audit.stdout}{audit.stderr}"
        )
    moved = WHEELS / built.name
    shutil.move(built, moved)
    subprocess.run(
        [sys.executable, "-m", "wheel", "tags", "--remove", "--platform-tag", plat, str(moved)],
        check=True, capture_output=True,
    )  # fmt: skip
    name, ver, py_tag, abi_tag, _ = built.name[: -len(".whl")].split("-")
    out = WHEELS / f"{name}-{ver}-{py_tag}-{abi_tag}-{plat}.whl"
    if not out.is_file():
        raise SystemExit(f"build_wheels: `wheel tags` did not write {out.name}")
    return out


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument(
        "--targets", default="linux-x64", help=f"comma-separated, or 'all': {', '.join(TARGETS)}"
    )
    parser.add_argument("--pythons", default="311,313", help="comma-separated: 311, 313")
    a = parser.parse_args(argv)
    names = list(TARGETS) if a.targets == "all" else a.targets.split(",")
    unknown = [n for n in names if n not in TARGETS]
    if unknown:
        raise SystemExit(f"build_wheels: unknown target(s) {unknown}; known: {list(TARGETS)}")
    names.sort(key=lambda n: list(TARGETS).index(n))
    # Dev builds drop _core*.so into the package folder; never ship those in a wheel.
    # (_core.pyi, the stubs, is source and stays.)
    package = ROOT / "native" / "python" / "amrstitch"
    for stray in [*package.glob("_core*.so"), *package.glob("_core*.pyd")]:
        stray.unlink()
    WHEELS.mkdir(parents=True, exist_ok=True)
    tmp = ROOT / "build" / "wheel-tmp"
    tmp.mkdir(parents=True, exist_ok=True)
    for name in names:
        for py in a.pythons.split(","):
            start = time.monotonic()
            out = finish(build_one(TARGETS[name], py, tmp), TARGETS[name])
            print(f"build_wheels: {out.relative_to(ROOT)} ({time.monotonic() - start:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
