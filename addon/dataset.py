"""Loading datasets, with a cache so that re-rendering never reloads or rebuilds."""

from collections import OrderedDict
from pathlib import Path

import amrstitch

_MAX_ENTRIES = 4  # a few datasets / fields; older ones are dropped first
_cache: "OrderedDict[tuple, dict]" = OrderedDict()


def normalise_path(filepath: str) -> str:
    """A plotfile is a folder: accept its Header (or any file in it named Header)."""
    p = Path(filepath)
    if p.name == "Header" and p.parent.is_dir():
        p = p.parent
    return str(p.resolve())


def dataset_name(path: str) -> str:
    return Path(path).name or "AMR"


def _key(path: str, field: str | None, max_level: int | None) -> tuple:
    return (normalise_path(path), field or None, None if max_level is None else int(max_level))


def _entry(path: str, field: str | None, max_level: int | None) -> dict:
    key = _key(path, field, max_level)
    entry = _cache.get(key)
    if entry is None:
        hierarchy = amrstitch.load(key[0], field=key[1], max_level=key[2])
        entry = {"hierarchy": hierarchy, "mesh": None}
        _cache[key] = entry
        # Loading the default field also answers for that field by name.
        _cache.setdefault((key[0], hierarchy.field, key[2]), entry)
        while len(_cache) > _MAX_ENTRIES:
            _cache.popitem(last=False)
    _cache.move_to_end(key)
    return entry


def hierarchy(path: str, field: str | None = None, max_level: int | None = None) -> object:
    """The loaded amrstitch.Hierarchy (cached by path, field and max_level)."""
    return _entry(path, field, max_level)["hierarchy"]


def mesh(path: str, field: str | None = None, max_level: int | None = None) -> object:
    """The amrstitch.Mesh of the cached hierarchy (built once, then reused)."""
    entry = _entry(path, field, max_level)
    if entry["mesh"] is None:
        entry["mesh"] = amrstitch.Mesh(entry["hierarchy"])
    return entry["mesh"]


def cache_info() -> dict:
    """What is cached, for tests and the UI: {key: has_mesh}."""
    return {key: entry["mesh"] is not None for key, entry in _cache.items()}


def clear_cache() -> None:
    _cache.clear()


def register() -> None:
    pass


def unregister() -> None:
    clear_cache()
