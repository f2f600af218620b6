#!/usr/bin/env python3
"""Give a locally built Linux wheel an honest manylinux platform tag.

`pip wheel` tags a local build `linux_x86_64`. Blender's extension tooling maps both
`linux_x86_64` and `manylinux_*_x86_64` to `linux-x64`, but `linux_*` is refused by
package indexes and says nothing about which systems can load the wheel. A wheel
built against glibc 2.N runs on glibc 2.N and later, so `manylinux_2_N_<arch>` with
N = the glibc of the building interpreter is a claim we can stand behind without
auditwheel (the wheel links only against glibc, libstdc++ and libm, which every
such system provides).

    python .ci/retag_wheel.py build/wheel-tmp/amrstitch-...-linux_x86_64.whl dist/wheels

The WHEEL metadata and RECORD are rewritten; the output replaces any older wheel of
the same name in the destination.
"""

from __future__ import annotations

import base64
import hashlib
import platform
import re
import sys
import zipfile
from pathlib import Path


def manylinux_tag(linux_tag: str) -> str:
    """linux_x86_64 -> manylinux_2_36_x86_64 for the glibc this interpreter runs on."""
    libc, version = platform.libc_ver()
    if libc != "glibc" or not version:
        raise SystemExit(f"retag_wheel: not a glibc system ({libc!r}), cannot tag honestly")
    major, minor = (int(x) for x in version.split(".")[:2])
    if not linux_tag.startswith("linux_"):
        raise SystemExit(f"retag_wheel: unexpected platform tag {linux_tag!r}")
    return f"manylinux_{major}_{minor}_{linux_tag[len('linux_') :]}"


def record_hash(data: bytes) -> str:
    digest = hashlib.sha256(data).digest()
    return "sha256=" + base64.urlsafe_b64encode(digest).rstrip(b"=").decode()


def retag(src: Path, dest_dir: Path) -> Path:
    name, version, py_tag, abi_tag, plat_tag = src.name[: -len(".whl")].split("-")
    if plat_tag.startswith("manylinux"):
        new_plat = plat_tag
    else:
        new_plat = manylinux_tag(plat_tag)
    out = dest_dir / f"{name}-{version}-{py_tag}-{abi_tag}-{new_plat}.whl"

    with zipfile.ZipFile(src) as zin:
        infos = zin.infolist()
        files = {info.filename: zin.read(info) for info in infos}
    wheel_name = next(n for n in files if re.fullmatch(r"[^/]+\.dist-info/WHEEL", n))
    record_name = wheel_name[: -len("WHEEL")] + "RECORD"

    wheel_lines = [
        line
        for line in files[wheel_name].decode().splitlines()
        if line.strip() and not line.startswith("Tag:")
    ]
    wheel_lines.append(f"Tag: {py_tag}-{abi_tag}-{new_plat}")
    files[wheel_name] = ("\n".join(wheel_lines) + "\n").encode()

    record = []
    for line in files[record_name].decode().splitlines():
        path = line.rsplit(",", 2)[0]
        if path == wheel_name:
            data = files[wheel_name]
            line = f"{path},{record_hash(data)},{len(data)}"
        record.append(line)
    files[record_name] = ("\n".join(record) + "\n").encode()

    dest_dir.mkdir(parents=True, exist_ok=True)
    # One wheel per Python tag: drop ones left by a build on another glibc.
    for old in dest_dir.glob(f"{name}-{version}-{py_tag}-{abi_tag}-*.whl"):
        if old != out:
            old.unlink()
    tmp = out.with_suffix(".whl.tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in infos:  # keep order and permissions; RECORD stays last
            zout.writestr(info, files[info.filename])
    tmp.replace(out)
    return out


def main(argv: list[str]) -> int:
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    out = retag(Path(argv[1]), Path(argv[2]))
    print(f"retag_wheel: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
