"""Writing passes: EXR (float RGBA, premultiplied) and a PNG preview, via OpenImageIO.

Blender ships the OpenImageIO Python module (4.x and 5.x). Files are written under a
temporary name in the same folder and renamed when complete, so a cancelled or failed
render never leaves a half-written image behind.
"""

import os

import numpy as np


def _srgb(linear: np.ndarray) -> np.ndarray:
    linear = np.clip(linear, 0.0, 1.0)
    return np.where(
        linear <= 0.0031308, 12.92 * linear, 1.055 * np.power(linear, 1.0 / 2.4) - 0.055
    )


def preview_rgba8(image: np.ndarray) -> np.ndarray:
    """Premultiplied linear RGBA float -> straight-alpha sRGB uint8 (what PNG expects)."""
    alpha = image[..., 3:4]
    colour = np.divide(image[..., :3], alpha, out=np.zeros_like(image[..., :3]), where=alpha > 0)
    out = np.concatenate([_srgb(colour), np.clip(alpha, 0.0, 1.0)], axis=-1)
    return np.round(out * 255.0).astype(np.uint8)


def _write(path: str, pixels: np.ndarray, fmt: str) -> None:
    import OpenImageIO as oiio

    height, width, channels = pixels.shape
    spec = oiio.ImageSpec(width, height, channels, fmt)
    spec.channelnames = ("R", "G", "B", "A")
    spec.attribute("oiio:ColorSpace", "lin_rec709" if fmt == "float" else "srgb_rec709")
    if path.endswith(".exr"):
        spec.attribute("compression", "zip")
    root, ext = os.path.splitext(path)
    partial = f"{root}.partial{ext}"
    out = oiio.ImageOutput.create(partial)
    if out is None:
        raise OSError(f"OpenImageIO cannot write {partial}: {oiio.geterror()}")
    try:
        if not out.open(partial, spec) or not out.write_image(np.ascontiguousarray(pixels)):
            raise OSError(f"OpenImageIO failed writing {partial}: {out.geterror()}")
    finally:
        out.close()
    os.replace(partial, path)


def write_pass(image: np.ndarray, stem: str) -> list[str]:
    """Write `stem`.exr (float, alpha) and `stem`.png (preview); return both paths.

    image is (H, W, 4) float32 premultiplied RGBA, row 0 at the top.
    """
    image = np.asarray(image, dtype=np.float32)
    exr, png = f"{stem}.exr", f"{stem}.png"
    _write(exr, image, "float")
    _write(png, preview_rgba8(image), "uint8")
    return [exr, png]
