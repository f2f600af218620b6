"""Reading and writing the golden EXR images (OpenImageIO); no tests here."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

GOLDEN_DIR = Path(__file__).resolve().parent / "golden"
# Stored as half floats: rounding is at most 2^-11 relative, 4.9e-4 for values <= 1
# (premultiplied colours and alpha of these images are <= 1).
HALF = 4.9e-4


def read_exr(path: Path) -> np.ndarray:
    import OpenImageIO as oiio

    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        raise FileNotFoundError(f"{path}: {oiio.geterror()}")
    try:
        return np.asarray(inp.read_image("float"), np.float32)
    finally:
        inp.close()


def write_exr(path: Path, image: np.ndarray, half: bool = True) -> None:
    """RGBA (H, W, 4), premultiplied, row 0 on top; zip-compressed EXR."""
    import OpenImageIO as oiio

    h, w, c = image.shape
    spec = oiio.ImageSpec(w, h, c, "half" if half else "float")
    spec.channelnames = ("R", "G", "B", "A")
    spec.attribute("compression", "zip")
    out = oiio.ImageOutput.create(str(path))
    if out is None or not out.open(str(path), spec):
        raise OSError(f"{path}: {oiio.geterror()}")
    try:
        out.write_image(np.ascontiguousarray(image, np.float32))
    finally:
        out.close()


def failure_dir() -> Path:
    """Where a failing golden test writes its new image and difference image: outside
    the repository ($AMRSTITCH_GOLDEN_OUT, default <tmp>/amrstitch-golden)."""
    d = Path(
        os.environ.get("AMRSTITCH_GOLDEN_OUT", Path(tempfile.gettempdir()) / "amrstitch-golden")
    )
    d.mkdir(parents=True, exist_ok=True)
    return d
