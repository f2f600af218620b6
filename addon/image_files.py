"""Writing a pass to EXR + PNG inside Blender, with or without OpenImageIO.

The batch CLI writes through OpenImageIO (`amrstitch.cli.write_pass`). Blender builds
need not ship its Python module, so when it cannot be imported the same two files are
written by Blender's own image API: the EXR from a float image (premultiplied, linear,
32-bit, uncompressed),
the PNG from a byte image holding the straight-alpha sRGB preview, both under a
temporary name and renamed like the CLI's. A format this Blender cannot write either is
skipped and named once in the console.
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Sequence

import bpy
import numpy as np

from amrstitch.cli import preview_rgba8
from amrstitch.cli import write_pass as write_pass_oiio

_told = False


def have_oiio() -> bool:
    try:
        return importlib.util.find_spec("OpenImageIO") is not None
    except (ImportError, ValueError):  # a None entry in sys.modules raises ValueError
        return False


def missing_formats() -> list[str]:
    """The formats Blender's image API cannot write in this build (OpenImageIO absent)."""
    return [] if getattr(bpy.app.build_options, "openexr", True) else ["EXR"]


def write_pass(
    image: np.ndarray, stem: str, background: Sequence[float] | None = None
) -> list[str]:
    """Write `stem`.exr and `stem`.png (as many as this Blender can); return the paths.

    The same files as `amrstitch.cli.write_pass` (the PNG over `background` if given)."""
    if have_oiio():
        return write_pass_oiio(image, stem, background)
    global _told
    missing = missing_formats()
    if not _told:
        _told = True
        lacks = f"; {', '.join(missing)} cannot be written" if missing else ""
        print(f"AMR Stitch: OpenImageIO is not importable, images are written by Blender{lacks}")
    image = np.asarray(image, dtype=np.float32)
    written = []
    if "EXR" not in missing:
        written.append(_save(image, f"{stem}.exr", "OPEN_EXR", float_buffer=True))
    preview = preview_rgba8(image, background).astype(np.float32) / 255.0
    written.append(_save(preview, f"{stem}.png", "PNG", float_buffer=False))
    return written


def _save(pixels: np.ndarray, path: str, file_format: str, *, float_buffer: bool) -> str:
    height, width = pixels.shape[:2]
    root, ext = os.path.splitext(path)
    partial = f"{root}.partial{ext}"
    img = bpy.data.images.new("AMR Stitch file", width, height, alpha=True,
                              float_buffer=float_buffer)  # fmt: skip
    try:
        if float_buffer:  # scene-linear values stored as they are (no view transform)
            img.colorspace_settings.is_data = True
        else:
            img.colorspace_settings.name = "sRGB"  # the bytes are sRGB already
        img.pixels.foreach_set(np.ascontiguousarray(pixels[::-1]).ravel())  # Blender: bottom-up
        img.filepath_raw = partial
        img.file_format = file_format
        img.save()
    except RuntimeError as e:
        if os.path.exists(partial):
            os.remove(partial)
        raise OSError(f"Blender failed writing {path}: {e}") from e
    finally:
        bpy.data.images.remove(img)
    os.replace(partial, path)
    return path
