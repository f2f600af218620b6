"""`python -m amrstitch render INPUT --out DIR ...`: batch renders without Blender.

Also holds what the Blender add-on shares with it: the default transfer function and
the pass writer (EXR float RGBA + PNG preview through OpenImageIO, written under a
temporary name and renamed, so an interrupted render leaves no half-written file).
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from collections.abc import Sequence

import numpy as np

# (position, linear RGBA): transparent deep blue, through teal and amber, to opaque white.
DEFAULT_STOPS = (
    (0.00, (0.02, 0.03, 0.20, 0.00)),
    (0.30, (0.00, 0.35, 0.55, 0.08)),
    (0.60, (0.10, 0.75, 0.55, 0.30)),
    (0.85, (1.00, 0.65, 0.10, 0.65)),
    (1.00, (1.00, 0.97, 0.90, 1.00)),
)


def stops_rgba(stops: Sequence = DEFAULT_STOPS, count: int = 256) -> np.ndarray:
    """Piecewise-linear ramp through (position, rgba) stops: (count, 4) float32."""
    pos = np.array([p for p, _ in stops], dtype=np.float64)
    col = np.array([c for _, c in stops], dtype=np.float64)
    t = np.linspace(0.0, 1.0, count)
    return np.stack([np.interp(t, pos, col[:, c]) for c in range(4)], axis=1).astype(np.float32)


def slab_opacity(alpha: np.ndarray, extinction: float) -> np.ndarray:
    """Opacity of a unit slab for extinction `alpha * extinction` per unit length (the
    ramp's alpha scaled by a density), kept below 1 so the extinction stays finite."""
    opacity = 1.0 - np.exp(-np.clip(alpha, 0.0, None) * extinction)
    return np.minimum(opacity, 1.0 - 1e-6).astype(np.float32)


# ----------------------------------------------------------------------------- images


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
    if path.endswith(".exr"):
        spec.attribute("compression", "zip")
    else:  # the PNG preview holds straight alpha already; OIIO must not divide again
        spec.attribute("oiio:UnassociatedAlpha", 1)
    root, ext = os.path.splitext(path)
    partial = f"{root}.partial{ext}"
    out = oiio.ImageOutput.create(partial)
    if out is None:
        raise OSError(f"OpenImageIO cannot write {partial}: {oiio.geterror()}")
    ok = out.open(partial, spec) and out.write_image(np.ascontiguousarray(pixels))
    error = "" if ok else out.geterror()
    out.close()
    if not ok:
        if os.path.exists(partial):
            os.remove(partial)
        raise OSError(f"OpenImageIO failed writing {path}: {error}")
    os.replace(partial, path)


def file_stem(name: str) -> str:
    """A dataset name as a file name stem: fort.q0003 -> fort_q0003."""
    return re.sub(r"[^A-Za-z0-9_-]", "_", name) or "amr"


def write_pass(image: np.ndarray, stem: str) -> list[str]:
    """Write `stem`.exr (float, premultiplied alpha) and `stem`.png; return both paths.

    image: (H, W, 4) float32 premultiplied RGBA, row 0 at the top.
    """
    image = np.asarray(image, dtype=np.float32)
    exr, png = f"{stem}.exr", f"{stem}.png"
    _write(exr, image, "float")
    _write(png, preview_rgba8(image), "uint8")
    return [exr, png]


# ----------------------------------------------------------------------------- command


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m amrstitch", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("render", help="render every progressive pass of a dataset")
    r.add_argument("input", help="plotfile folder (or Header), AMRClaw fort.q file, .npz")
    r.add_argument("--out", required=True, help="output folder")
    r.add_argument("--field", default=None, help="field to render (default: the first)")
    r.add_argument("--max-level", type=int, default=None, help="finest level to load")
    r.add_argument("--size", type=int, nargs=2, default=(640, 480), metavar=("W", "H"))
    r.add_argument("--eye", type=float, nargs=3, help="camera position (default: framed)")
    r.add_argument("--target", type=float, nargs=3, help="look-at point (default: centre)")
    r.add_argument("--up", type=float, nargs=3, default=(0.0, 0.0, 1.0))
    r.add_argument("--fov", type=float, default=40.0, help="vertical field of view, degrees")
    r.add_argument("--ortho-scale", type=float, help="orthographic view height instead")
    r.add_argument("--range", type=float, nargs=2, metavar=("MIN", "MAX"))
    r.add_argument("--log", action="store_true", help="log scale transfer function")
    r.add_argument("--density", type=float, help="extinction per unit length at alpha 1")
    r.add_argument("--opacity", type=float, nargs="+", help="per-level opacity weights")
    r.add_argument("--saturation", type=float, nargs="+", help="per-level saturation")
    r.add_argument("--samples-per-cell", type=int, default=4)  # bench/TRADEOFF.md
    r.add_argument("--mapping", choices=("linear", "exact"), default="exact")
    r.add_argument("--order", choices=("top-down", "bottom-up"), default="top-down")
    r.add_argument(
        "--check-watertight",
        action="store_true",
        help="also project transparent cells and count pixels whose ray segments do not "
        "chain (exit status 3 if any); the images are the same",
    )
    from .distributed.command import add_series_parser  # needs no Dask until it runs

    add_series_parser(sub)
    return p


def _domain(h: object) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = (np.asarray(v, dtype=np.float64) for v in h.domain(0))
    dx, origin = np.asarray(h.dx(0)), np.asarray(h.origin)
    return origin + lo * dx, origin + (hi + 1) * dx


def render_command(args: argparse.Namespace) -> int:
    import amrstitch

    h = amrstitch.load(args.input, field=args.field, max_level=args.max_level)
    lo, hi = _domain(h)
    centre, radius = (lo + hi) / 2, float(np.linalg.norm(hi - lo) / 2)
    target = np.asarray(args.target) if args.target else centre
    if args.eye:
        eye = np.asarray(args.eye)
    else:
        direction = np.array([1.0, -1.4, 0.9]) / np.linalg.norm([1.0, -1.4, 0.9])
        eye = target + direction * 1.1 * radius / np.sin(np.radians(args.fov) / 2)
    width, height = args.size
    eye, target = [float(v) for v in eye], [float(v) for v in target]
    if args.ortho_scale:
        cam = amrstitch.Camera.orthographic(eye, target, args.up, args.ortho_scale, width, height)
    else:
        cam = amrstitch.Camera.look_at(eye, target, args.up, args.fov, width, height)
    vmin, vmax = args.range if args.range else h.value_range
    rgba = stops_rgba()
    # Ramp alpha times density is extinction per unit length -> opacity of a unit slab.
    density = args.density if args.density else 4.0 / (2 * radius)
    rgba[:, 3] = slab_opacity(rgba[:, 3], density)
    tf = amrstitch.TransferFunction(rgba, vmin, vmax, "log" if args.log else "linear")
    n = h.num_levels
    opacity = (list(args.opacity or []) + [1.0] * n)[:n]
    saturation = (list(args.saturation or []) + [1.0] * n)[:n]
    os.makedirs(args.out, exist_ok=True)
    stem = os.path.join(args.out, file_stem(os.path.basename(os.path.normpath(h.source))))
    last = None
    cracked = False
    for index, rendered in enumerate(
        amrstitch.render(
            amrstitch.Mesh(h),
            cam,
            tf,
            level_opacity=opacity,
            level_saturation=saturation,
            order=args.order,
            samples_per_cell=args.samples_per_cell,
            mapping=args.mapping,
            check_watertight=args.check_watertight,
        )
    ):
        for path in write_pass(rendered.image, f"{stem}_pass{index}"):
            print(f"amrstitch: wrote {path}")
        if args.check_watertight:
            unchained = rendered.stats["unchained_pixels"]
            print(f"amrstitch: pass {index} levels {list(rendered.levels)}: "
                  f"unchained pixels {unchained}")  # fmt: skip
            cracked = cracked or unchained > 0
        last = rendered
    if last is not None:
        for path in write_pass(last.image, stem):
            print(f"amrstitch: wrote {path}")
    if cracked:
        print("amrstitch: error: some pixels' ray segments do not chain", file=sys.stderr)
        return 3
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.command == "render":
            return render_command(args)
        if args.command == "render-series":
            from .distributed.command import series_command

            return series_command(args)
    except (ValueError, OSError) as exc:  # HierarchyError is a ValueError
        print(f"amrstitch: error: {exc}", file=sys.stderr)
        return 1
    return 2


if __name__ == "__main__":
    sys.exit(main())
