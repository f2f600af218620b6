"""Which OpenVDB module volume export takes: Blender 4.4+ names it `openvdb`, Blender 4.2
and 4.3 `pyopenvdb` (the same bindings). Stand-in modules in sys.modules decide what
imports; the bindings themselves are exercised inside Blender by test_addon_volume.py."""

import sys
import types

import pytest

from amrstitch import volume_export


def test_openvdb_comes_first(monkeypatch):
    new, old = types.ModuleType("openvdb"), types.ModuleType("pyopenvdb")
    monkeypatch.setitem(sys.modules, "openvdb", new)
    monkeypatch.setitem(sys.modules, "pyopenvdb", old)
    assert volume_export.blender_openvdb() is new


def test_pyopenvdb_where_openvdb_is_missing(monkeypatch):
    old = types.ModuleType("pyopenvdb")
    monkeypatch.setitem(sys.modules, "openvdb", None)  # None: importing it raises ImportError
    monkeypatch.setitem(sys.modules, "pyopenvdb", old)
    assert volume_export.blender_openvdb() is old


def test_without_either_module_or_bpy_the_error_says_what_to_do(monkeypatch):
    for name in ("openvdb", "pyopenvdb", "bpy"):
        monkeypatch.setitem(sys.modules, name, None)
    with pytest.raises(ImportError, match="openvdb=<module>"):
        volume_export.blender_openvdb()
