"""What a cross build of the extension needs of the target's Python: headers, import library.

The public CPython headers are the same on every platform except pyconfig.h. Linux
targets use the host's as they are (x86_64 and aarch64 Linux have the same type sizes);
macOS gets the host's with the Linux-only feature macros dropped; 64-bit Windows gets
.ci/cross/pyconfig-win_amd64.h, since there `long` is 32 bits and the C API is imported
from pythonXY.dll. Windows also needs an import library for that DLL: it is made with
`zig dlltool` from a .def file listing the C API symbols the module uses, read from the
linux-x64 build of the same module (same sources, same Python version).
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


def c_api_symbols(linux_module: Path) -> list[str]:
    """The Python C API symbols (functions and data) a linux-x64 module imports."""
    from elftools.elf.elffile import ELFFile

    with linux_module.open("rb") as f:
        dynsym = ELFFile(f).get_section_by_name(".dynsym")
        names = {
            s.name
            for s in dynsym.iter_symbols()
            if s["st_shndx"] == "SHN_UNDEF" and re.match(r"_?Py", s.name)
        }
    return sorted(names)


def import_library(py: str, stage: Path, linux_module: Path, zig: Path) -> Path:
    """libpythonXY.dll.a for pythonXY.dll, exporting what the module uses."""
    stage.mkdir(parents=True, exist_ok=True)
    symbols = c_api_symbols(linux_module)
    if not symbols:
        raise SystemExit(f"cross_python: no Python symbols imported by {linux_module}")
    dll = f"python{py}.dll"
    definition = stage / f"python{py}.def"
    definition.write_text(f"LIBRARY {dll}\nEXPORTS\n" + "".join(f"  {s}\n" for s in symbols))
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
