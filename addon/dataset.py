"""Loading datasets through amrstitch.series.StepCache, so re-rendering never reloads or
rebuilds, a file rewritten on disk is reloaded, and memory stays within the add-on
preferences' limit."""

from pathlib import Path

import bpy

from amrstitch.series import StepCache

_cache = StepCache()


def resolve(path: str) -> str:
    """An absolute path: '//' is the .blend's folder (the cwd for an unsaved file)."""
    # Only "//" needs the .blend (render threads call this with absolute paths).
    return str(Path(bpy.path.abspath(path) if path.startswith("//") else path).absolute())


def normalise_path(filepath: str) -> str:
    """A plotfile is a folder: accept its Header (or any file in it named Header)."""
    p = Path(resolve(filepath))
    if p.name == "Header" and p.parent.is_dir():
        p = p.parent
    return str(p.resolve())


def dataset_name(path: str) -> str:
    return Path(path).name or "AMR"


def hierarchy(
    path: str, field: str | None = None, max_level: int | None = None, dtype: str = "float64"
) -> object:
    """The loaded amrstitch.Hierarchy (cached by path, field, max_level and dtype)."""
    return _cache.hierarchy(resolve(path), field or None, max_level, dtype)


def mesh(
    path: str, field: str | None = None, max_level: int | None = None, dtype: str = "float64"
) -> object:
    """The amrstitch.Mesh of the cached hierarchy (built once, then reused)."""
    return _cache.mesh(resolve(path), field or None, max_level, dtype)


def cache() -> StepCache:
    return _cache


def cache_info() -> dict:
    """What is cached, for tests and the UI: {(path, field, max_level, dtype): has_mesh}."""
    return _cache.keys()


def set_memory_limit(num_bytes: int) -> None:
    _cache.max_bytes = num_bytes


def clear_cache(path: str | None = None) -> int:
    """Forget one step (or everything): the next render reads it from disk again."""
    return _cache.invalidate(None if path is None else resolve(path))


def register() -> None:
    pass


def unregister() -> None:
    clear_cache()
