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

from . import cli_options, colormaps, defaults

# PNG background of the previews (scene-linear RGB): a dark blue-grey.
DEFAULT_BACKGROUND = (0.010, 0.011, 0.016)

# (position, linear RGBA): a faint deep blue haze (the domain shows even where the
# field is at or below the range's low end), through teal and amber, to opaque white.
DEFAULT_STOPS = (
    (0.00, (0.02, 0.03, 0.20, 0.05)),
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


def ramp_table(colormap: str | None = None, contours: int = 0) -> np.ndarray:
    """The base transfer function (256, 4): a colour map preset (None: the default
    ramp), its alpha replaced by `contours` narrow bands when that is above 0."""
    rgba = stops_rgba(colormaps.preset_stops(colormap)) if colormap else stops_rgba()
    if contours:
        rgba[:, 3] = colormaps.contour_alpha(np.linspace(0, 1, len(rgba)), contours)
    return rgba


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


def preview_rgba8(image: np.ndarray, background: Sequence[float] | None = None) -> np.ndarray:
    """Premultiplied linear RGBA float -> straight-alpha sRGB uint8 (what PNG expects);
    over an opaque scene-linear `background` colour when one is given."""
    if background is not None:
        bg = np.asarray(background, dtype=np.float32)[:3]
        rgb = image[..., :3] + (1.0 - image[..., 3:4]) * bg
        return np.round(np.concatenate([_srgb(rgb), np.ones_like(rgb[..., :1])], -1) * 255).astype(
            np.uint8
        )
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


def write_legend(bar: object, path: str) -> str:
    """A legend as PNG (opaque: its panel is composited over black)."""
    _write(path, preview_rgba8(bar.image, (0.0, 0.0, 0.0)), "uint8")
    return path


def file_stem(name: str) -> str:
    """A dataset name as a file name stem: fort.q0003 -> fort_q0003."""
    return re.sub(r"[^A-Za-z0-9_-]", "_", name) or "amr"


def write_pass(
    image: np.ndarray, stem: str, background: Sequence[float] | None = None
) -> list[str]:
    """Write `stem`.exr (float, premultiplied alpha) and `stem`.png; return both paths.

    image: (H, W, 4) float32 premultiplied RGBA, row 0 at the top. The PNG is the image
    over `background` (scene-linear RGB, opaque), or with its alpha when that is None;
    the EXR always keeps the alpha.
    """
    image = np.asarray(image, dtype=np.float32)
    exr, png = f"{stem}.exr", f"{stem}.png"
    _write(exr, image, "float")
    _write(png, preview_rgba8(image, background), "uint8")
    return [exr, png]


# ----------------------------------------------------------------------------- command


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m amrstitch", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser(
        "render",
        help="render every progressive pass of a dataset",
        description="Without options the field, value range, scale, density and camera come "
        "from the data (amrstitch.defaults), as in the Blender add-on.",
    )
    r.add_argument("input", help="plotfile folder (or Header), AMRClaw fort.q file, .npz")
    r.add_argument("--out", required=True, help="output folder")
    r.add_argument("--field", default=None, help="field to render (default: from the data)")
    r.add_argument("--max-level", type=int, default=None, help="finest level to load")
    cli_options.add_storage_option(r)
    r.add_argument("--size", type=int, nargs=2, default=(640, 480), metavar=("W", "H"))
    r.add_argument("--eye", type=float, nargs=3, help="camera position (default: framed)")
    r.add_argument("--target", type=float, nargs=3, help="look-at point (default: centre)")
    r.add_argument("--up", type=float, nargs=3, default=(0.0, 0.0, 1.0))
    r.add_argument("--fov", type=float, default=40.0, help="vertical field of view, degrees")
    r.add_argument("--ortho-scale", type=float, help="orthographic view height instead")
    cli_options.add_value_options(r, "the cells")
    cli_options.add_style_options(
        r, density=defaults.DEFAULT_DENSITY, background=DEFAULT_BACKGROUND
    )
    cli_options.add_overlay_options(r)
    # 4 samples with the exact mapping: the knee of the measured trade (bench/TRADEOFF.md).
    cli_options.add_quality_options(r, samples_per_cell=4, mapping="exact", order="top-down")
    r.add_argument(
        "--check-watertight",
        action="store_true",
        help="also project transparent cells and count pixels whose ray segments do not "
        "chain (exit status 3 if any); the images are the same",
    )  # fmt: skip
    from .distributed.command import add_series_parser  # needs no Dask until it runs

    add_series_parser(sub)
    return p


def _domain(h: object) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = (np.asarray(v, dtype=np.float64) for v in h.domain(0))
    dx, origin = np.asarray(h.dx(0)), np.asarray(h.origin)
    return origin + lo * dx, origin + (hi + 1) * dx


def load_default_field(
    path: str, field: str | None, max_level: int | None, dtype: str = "float64"
) -> object:
    """The hierarchy of `field`, or of the default field (amrstitch.defaults), stored as
    dtype."""
    import amrstitch
    from amrstitch.layout import read_layout

    def load(name: str) -> object:
        return amrstitch.load(path, field=name, max_level=max_level, dtype=dtype)

    if field is not None:
        return load(field)
    lay = read_layout(path, max_level)
    loaded: dict[str, object] = {}

    def value_range(name: str) -> tuple[float, float]:
        loaded[name] = load(name)
        return loaded[name].value_range

    name = defaults.choose_field(lay.fields, lay.field_ranges, value_range)
    return loaded.get(name) or load(name)


def default_camera(lo: np.ndarray, hi: np.ndarray, args: argparse.Namespace) -> object:
    """The camera of the arguments; what they leave open frames the whole domain."""
    import amrstitch

    width, height = args.size
    target = np.asarray(args.target, dtype=np.float64) if args.target else (lo + hi) / 2
    corners = defaults.box_corners(lo, hi)
    direction = np.asarray(args.eye) - target if args.eye else defaults.DEFAULT_DIRECTION
    right, up, forward = defaults.look_axes(direction, args.up)
    aspect = width / height
    if args.ortho_scale:
        size = float(np.ptp(corners, axis=0).max())
        eye = np.asarray(args.eye) if args.eye else target - forward * 2.0 * size
        return amrstitch.Camera.orthographic(
            [float(v) for v in eye], [float(v) for v in target], args.up, args.ortho_scale,
            width, height,
        )  # fmt: skip
    if args.eye:
        eye = np.asarray(args.eye, dtype=np.float64)
    else:
        ty = float(np.tan(np.radians(args.fov) / 2))
        tx = ty * aspect
        distance = defaults.fit_distance(corners, target, right, up, forward, (-tx, tx), (-ty, ty))
        eye = target - forward * distance
    return amrstitch.Camera.look_at(
        [float(v) for v in eye], [float(v) for v in target], args.up, args.fov, width, height
    )


def render_command(args: argparse.Namespace) -> int:
    import amrstitch

    h = load_default_field(args.input, args.field, args.max_level, args.dtype)
    lo, hi = _domain(h)
    cam = default_camera(lo, hi, args)
    height = args.size[1]
    auto = defaults.value_defaults(h) if not (args.range and (args.log or args.linear)) else None
    vmin, vmax = args.range if args.range else (auto.vmin, auto.vmax)
    scale = "log" if args.log else "linear" if args.linear else auto.scale
    rgba = ramp_table(args.colormap, args.contours)
    ramp = rgba.copy()  # what the legend shows (ramp alpha as the opacity profile)
    # Alpha is the opacity of a slab one mean chord of the domain thick (any data size).
    rgba[:, 3] = slab_opacity(rgba[:, 3], args.density)
    tf = amrstitch.TransferFunction(rgba, vmin, vmax, scale, defaults.domain_size(lo, hi))
    n = h.num_levels
    opacity = (list(args.opacity or []) + [1.0] * n)[:n]
    saturation = (list(args.saturation or []) + [1.0] * n)[:n]
    os.makedirs(args.out, exist_ok=True)
    stem = os.path.join(args.out, file_stem(os.path.basename(os.path.normpath(h.source))))
    background = None if args.transparent else tuple(args.background)
    print(f"amrstitch: field {h.field}, range {vmin:.6g} .. {vmax:.6g} ({scale})")
    last = None
    cracked = False
    mesh = amrstitch.Mesh(h)
    settings = dict(
        level_opacity=opacity,
        level_saturation=saturation,
        order=args.order,
        samples_per_cell=args.samples_per_cell,
        mapping=args.mapping,
        integration=args.integration,
        min_cell_pixels=args.min_cell_pixels,
    )
    full = None
    for index, rendered in enumerate(
        amrstitch.render(mesh, cam, tf, check_watertight=args.check_watertight, **settings)
    ):
        full = rendered.image
        image = rendered.image
        if args.boxes:
            from . import overlay

            edges = [(lev, overlay.box_edges(h, lev)) for lev in rendered.levels]
            image = overlay.draw_boxes(image, cam, edges, args.boxes, 0.8)
        for path in write_pass(image, f"{stem}_pass{index}", background):
            print(f"amrstitch: wrote {path}")
        if args.check_watertight:
            unchained = rendered.stats["unchained_pixels"]
            print(f"amrstitch: pass {index} levels {list(rendered.levels)}: "
                  f"unchained pixels {unchained}")  # fmt: skip
            cracked = cracked or unchained > 0
        last = image
    if last is not None:
        final = last
        if args.boxes:  # the complete image: lines dimmed by the volume in front of them
            from . import overlay

            edges = [(lev, overlay.box_edges(h, lev)) for lev in range(n)]
            layer, depth = overlay.line_layer(full.shape[:2], cam, edges, args.boxes, 0.8)
            front = amrstitch.render_image(mesh, cam, tf, depth=depth, **settings).image
            final = overlay.composite_at_depth(full, front, layer)
        if args.legend or args.legend_in_image:
            from . import legend

            def bar(rows: int) -> legend.Legend:
                return legend.colour_bar(h.field, vmin, vmax, scale, ramp, rows, levels=n)

            if args.legend:  # readable even beside a thumbnail
                write_legend(bar(max(height, 160)), f"{stem}_legend.png")
                print(f"amrstitch: wrote {stem}_legend.png")
            if args.legend_in_image:
                try:
                    final = legend.composite(final, bar(height))
                except ValueError as exc:  # no room for a bar in so small an image
                    print(f"amrstitch: no legend in the image: {exc}")
        for path in write_pass(final, stem, background):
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
