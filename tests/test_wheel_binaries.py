"""Every built wheel's compiled module is for the platform its tag names, and imports
only what every machine of that platform has.

The headers are read with maintained parsers (pyelftools for ELF, pefile for PE, LIEF
for Mach-O), never by loading the module, so wheels for other systems are checked here
too: Linux modules need only glibc <= 2.28 symbol versions and no C++ runtime library;
Windows modules import only pythonXY.dll of their Python and system DLLs; macOS modules
link only system dylibs, leave the Python C API to dynamic (flat) lookup (no libpython)
and name macOS 11.0 as their minimum, as Blender 4.2's own bpy wheels do. Each zip holds
one platform and exactly its two wheels.
"""

from __future__ import annotations

import re
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
WHEELS = ROOT / "dist" / "wheels"
VERSION = tomllib.loads((ROOT / "blender_manifest.toml").read_text())["version"]
GLIBC_MAX = (2, 28)
LINUX_LIBS = {"libc.so.6", "libm.so.6", "libpthread.so.0", "libdl.so.2", "librt.so.1"}
LINUX_LOADERS = {"x86_64": "ld-linux-x86-64.so.2", "aarch64": "ld-linux-aarch64.so.1"}
ELF_MACHINES = {"x86_64": "EM_X86_64", "aarch64": "EM_AARCH64"}
# What Windows itself provides (the Universal CRT comes with Windows 10).
WINDOWS_DLLS = re.compile(
    r"(kernel32|advapi32|user32|ntdll|bcrypt|ws2_32|shell32|ole32|ucrtbase|msvcrt"
    r"|api-ms-win-[a-z0-9-]+)\.dll"
)
MACOS_LIBS = {"/usr/lib/libSystem.B.dylib"}
MACOS_MIN = (11, 0)  # bpy 4.2's own macOS wheels need macOS 11.0


def built_wheels() -> list[Path]:
    return sorted(WHEELS.glob(f"amrstitch-{VERSION}-*.whl"))


def wheel_ids() -> list[str]:
    return [w.name.split("-", 2)[2][: -len(".whl")] for w in built_wheels()]


def module_of(wheel: Path, tmp_path: Path) -> tuple[str, Path]:
    """The one compiled module in a wheel: its name in the wheel and an extracted copy."""
    with zipfile.ZipFile(wheel) as z:
        # The compiled module only (the wheel also carries the stubs, _core.pyi).
        (name,) = [n for n in z.namelist() if re.fullmatch(r"amrstitch/_core\.[^/]+\.(so|pyd)", n)]
        out = tmp_path / Path(name).name
        out.write_bytes(z.read(name))
    return name, out


def test_linux_x64_wheels_for_both_pythons_are_built():
    tags = {w.name.split("-")[2] for w in built_wheels() if "manylinux_2_28_x86_64" in w.name}
    assert tags == {"cp311", "cp313"}


@pytest.mark.parametrize("wheel", built_wheels(), ids=wheel_ids())
def test_module_matches_its_wheel_tag(wheel: Path, tmp_path: Path):
    _, _, py, abi, plat = wheel.name[: -len(".whl")].split("-")
    assert py == abi and re.fullmatch(r"cp3\d+", py)
    v = py[2:]
    name, module = module_of(wheel, tmp_path)
    if plat.startswith("manylinux_"):
        m = re.fullmatch(r"manylinux_(\d+)_(\d+)_(x86_64|aarch64)", plat)
        assert m and (int(m[1]), int(m[2])) == GLIBC_MAX, plat
        assert name == f"amrstitch/_core.cpython-{v}-{m[3]}-linux-gnu.so"
        check_elf(module, m[3])
    elif plat.startswith("macosx_"):
        m = re.fullmatch(r"macosx_(\d+)_(\d+)_(arm64|x86_64)", plat)
        assert m and (int(m[1]), int(m[2])) == MACOS_MIN, plat
        assert name == f"amrstitch/_core.cpython-{v}-darwin.so"
        check_macho(module, m[3])
    elif plat == "win_amd64":
        assert name == f"amrstitch/_core.cp{v}-win_amd64.pyd"
        check_pe(module, f"python{v}.dll")
    else:
        pytest.fail(f"unexpected platform tag {plat}")


# Blender's platform names and the wheel platform tags that belong to each.
BLENDER_PLATFORMS = {
    "linux-x64": r"manylinux_2_28_x86_64",
    "linux-arm64": r"manylinux_2_28_aarch64",
    "macos-x64": r"macosx_11_0_x86_64",
    "macos-arm64": r"macosx_11_0_arm64",
    "windows-x64": r"win_amd64",
}


def built_zips() -> list[Path]:
    return sorted((ROOT / "dist").glob(f"amr_stitch-{VERSION}-*.zip"))


@pytest.mark.parametrize("path", built_zips(), ids=[z.stem for z in built_zips()])
def test_each_zip_is_one_platform_with_only_its_wheels(path: Path):
    platform = path.stem.rsplit("-", 1)[1].replace("_", "-")
    assert platform in BLENDER_PLATFORMS
    with zipfile.ZipFile(path) as z:
        manifest = tomllib.loads(z.read("blender_manifest.toml").decode())
        inside = sorted(n for n in z.namelist() if n.startswith("wheels/") and n.endswith(".whl"))
    # --split-platforms writes what Blender uses for this zip into [build.generated].
    generated = manifest["build"]["generated"]
    assert generated["platforms"] == [platform]
    assert sorted(w.removeprefix("./") for w in generated["wheels"]) == inside
    tags = [(w.split("-")[2], w[: -len(".whl")].split("-")[4]) for w in inside]
    assert sorted(py for py, _ in tags) == ["cp311", "cp313"]  # Blender 4.2-5.0 and 5.1+
    assert all(re.fullmatch(BLENDER_PLATFORMS[platform], plat) for _, plat in tags), tags


def check_elf(path: Path, arch: str) -> None:
    from elftools.elf.dynamic import DynamicSection
    from elftools.elf.elffile import ELFFile
    from elftools.elf.gnuversions import GNUVerNeedSection

    with path.open("rb") as f:
        elf = ELFFile(f)
        assert elf["e_machine"] == ELF_MACHINES[arch]
        assert elf.elfclass == 64 and elf["e_type"] == "ET_DYN"
        dynamic = next(s for s in elf.iter_sections() if isinstance(s, DynamicSection))
        needed = {t.needed for t in dynamic.iter_tags() if t.entry.d_tag == "DT_NEEDED"}
        assert needed <= LINUX_LIBS | {LINUX_LOADERS[arch]}, needed  # no libstdc++, libpython
        versions = set()
        for section in elf.iter_sections():
            if isinstance(section, GNUVerNeedSection):
                for lib, auxes in section.iter_versions():
                    assert lib.name in LINUX_LIBS | {LINUX_LOADERS[arch]}, lib.name
                    versions |= {a.name for a in auxes}
        assert versions, "no versioned glibc symbols: not a glibc module?"
        for v in versions:  # GLIBCXX_*, CXXABI_*, GCC_* would mean a C++ runtime
            m = re.fullmatch(r"GLIBC_(\d+)\.(\d+)(?:\.\d+)?", v)
            assert m and (int(m[1]), int(m[2])) <= GLIBC_MAX, v
        dynsym = elf.get_section_by_name(".dynsym")
        undefined = {s.name for s in dynsym.iter_symbols() if s["st_shndx"] == "SHN_UNDEF"}
        exported = {s.name for s in dynsym.iter_symbols() if s["st_shndx"] != "SHN_UNDEF"}
    assert "PyModule_Create2" in undefined or "PyModuleDef_Init" in undefined
    assert "PyInit__core" in exported


def check_pe(path: Path, python_dll: str) -> None:
    import pefile

    pe = pefile.PE(str(path), fast_load=True)
    pe.parse_data_directories(
        directories=[pefile.DIRECTORY_ENTRY[d] for d in ("IMAGE_DIRECTORY_ENTRY_IMPORT",
                                                         "IMAGE_DIRECTORY_ENTRY_EXPORT")]
    )  # fmt: skip
    assert pe.FILE_HEADER.Machine == pefile.MACHINE_TYPE["IMAGE_FILE_MACHINE_AMD64"]
    assert pe.OPTIONAL_HEADER.Magic == pefile.OPTIONAL_HEADER_MAGIC_PE_PLUS
    assert pe.FILE_HEADER.Characteristics & pefile.IMAGE_CHARACTERISTICS["IMAGE_FILE_DLL"]
    dlls = {e.dll.decode().lower() for e in pe.DIRECTORY_ENTRY_IMPORT}
    assert python_dll in dlls
    others = {d for d in dlls - {python_dll} if not WINDOWS_DLLS.fullmatch(d)}
    assert not others, f"imports DLLs Windows does not ship: {others}"
    exports = {s.name.decode() for s in pe.DIRECTORY_ENTRY_EXPORT.symbols if s.name}
    assert "PyInit__core" in exports


def check_macho(path: Path, arch: str) -> None:
    import lief

    binary = lief.MachO.parse(str(path)).at(0)  # a thin file: one binary
    cpu = {"arm64": lief.MachO.Header.CPU_TYPE.ARM64, "x86_64": lief.MachO.Header.CPU_TYPE.X86_64}
    assert binary.header.cpu_type == cpu[arch]
    # A dylib, not a bundle (Zig's linker cannot write those); Python dlopens either.
    assert binary.header.file_type == lief.MachO.Header.FILE_TYPE.DYLIB
    loads = {
        c.name
        for c in binary.commands
        if c.command
        in (lief.MachO.LoadCommand.TYPE.LOAD_DYLIB, lief.MachO.LoadCommand.TYPE.LOAD_WEAK_DYLIB)
    }
    assert loads <= MACOS_LIBS, loads  # no libc++ of the build machine, no libpython
    assert binary.build_version.platform == lief.MachO.BuildVersion.PLATFORMS.MACOS
    assert tuple(binary.build_version.minos[:2]) == MACOS_MIN  # what the wheel tag says
    bindings = (
        binary.dyld_chained_fixups.bindings
        if binary.has_dyld_chained_fixups
        else binary.dyld_info.bindings
    )
    # Weak binds (ordinal 0, this image) only coalesce C++ inline definitions.
    weak = lief.MachO.DyldBindingInfo.CLASS.WEAK
    ordinals = {
        b.symbol.name: b.library_ordinal
        for b in bindings
        if b.has_symbol and getattr(b, "binding_class", None) != weak
    }
    python = {name: o for name, o in ordinals.items() if re.match(r"__?Py", name)}
    assert "_PyModule_Create2" in python or "_PyModuleDef_Init" in python, sorted(python)
    # Flat lookup (BIND_SPECIAL_DYLIB_FLAT_LOOKUP, -2): found in the loading process,
    # whichever Python binary or libpython that is; everything else from libSystem (1).
    assert set(python.values()) == {-2}, {n: o for n, o in python.items() if o != -2}
    assert {o for n, o in ordinals.items() if n not in python} <= {1}
    assert "_PyInit__core" in {s.name for s in binary.exported_symbols}
