"""What a cross build of the extension needs of the target's Python: headers, import library.

The public CPython headers are the same on every platform except pyconfig.h. Linux
targets use the host's as they are (x86_64 and aarch64 Linux have the same type sizes);
macOS gets the host's with the Linux-only feature macros dropped; 64-bit Windows gets
.ci/cross/pyconfig-win_amd64.h, since there `long` is 32 bits and the C API is imported
from pythonXY.dll. Windows also needs an import library for that DLL: it is made with
`zig dlltool` from a .def file listing the C API the Python headers declare (data
marked as such).
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path
from typing import Protocol

HERE = Path(__file__).resolve().parent


class _Target(Protocol):
    platform: str
    system: str


def include_dir(host_include: Path, target: _Target, stage: Path) -> Path:
    """The folder of Python headers to compile target's module against."""
    if target.system == "Linux":
        return host_include
    dest = stage / "include"
    if dest.exists():
        shutil.rmtree(dest)
    shutil.copytree(host_include, dest)
    config = dest / "pyconfig.h"
    if target.system == "Windows":
        shutil.copy2(HERE / "cross" / "pyconfig-win_amd64.h", config)
    else:
        # glibc feature-test macros hide BSD/Darwin declarations in Apple's libc headers.
        text = config.read_text()
        text = re.sub(r"^#define (_GNU_SOURCE|_POSIX_C_SOURCE|_XOPEN_SOURCE|_XOPEN_SOURCE_EXTENDED"
                      r"|_FILE_OFFSET_BITS|_LARGEFILE_SOURCE|_NETBSD_SOURCE|__BSD_VISIBLE"
                      r"|_DARWIN_C_SOURCE)\b.*$", r"/* \g<0> (dropped for macOS) */", text,
                      flags=re.M)  # fmt: skip
        config.write_text(text)
    return dest


# `PyAPI_FUNC(type) name(` / `PyAPI_DATA(type) name;` (also `(*name)` for pointers).
_DECLARATION = re.compile(r"\bPyAPI_(FUNC|DATA)\(([^()]*)\)\s*\(?\s*\*?\s*(_*P[yY]\w*)")


def c_api(include: Path) -> dict[str, bool]:
    """Every C API name the headers in include declare, mapped to whether it is data."""
    found: dict[str, bool] = {}
    for header in sorted(include.rglob("*.h")):
        text = re.sub(r"/\*.*?\*/", "", header.read_text(errors="replace"), flags=re.S)
        for m in _DECLARATION.finditer(text):
            found[m[3]] = found.get(m[3], False) or m[1] == "DATA"
    return found


def import_library(py: str, include: Path, stage: Path, zig: Path) -> Path:
    """libpythonXY.dll.a for pythonXY.dll, with every name the headers declare.

    Data (PyExc_*, Py*_Type, _Py_NoneStruct, ...) is marked DATA: it is reached only
    through its __imp_ pointer, there is no call thunk for it. Names a header declares
    but the DLL lacks do no harm unless the module uses them, and then the Windows build
    of CPython would fail the same way.
    """
    stage.mkdir(parents=True, exist_ok=True)
    names = c_api(include)
    if not any(names.values()) or "PyModule_Create2" not in names:
        raise SystemExit(f"cross_python: no Python C API declarations found in {include}")
    dll = f"python{py}.dll"
    definition = stage / f"python{py}.def"
    exports = "".join(f"  {n}{' DATA' if data else ''}\n" for n, data in sorted(names.items()))
    definition.write_text(f"LIBRARY {dll}\nEXPORTS\n{exports}")
    lib = stage / f"libpython{py}.dll.a"
    subprocess.run(
        [zig, "dlltool", "-m", "i386:x86-64", "-d", definition, "-D", dll, "-l", lib], check=True
    )
    return lib


def empty_libraries(folder: Path, names: list[str], zig: Path) -> Path:
    """Empty static archives lib<name>.a in folder (for -l flags with nothing behind them)."""
    folder.mkdir(parents=True, exist_ok=True)
    for name in names:
        lib = folder / f"lib{name}.a"
        if not lib.exists():
            subprocess.run([zig, "ar", "rc", lib], check=True)
    return folder
