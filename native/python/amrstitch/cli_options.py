"""Command-line options shared by `python -m amrstitch render`, `render-series` and
Blender's `amr_render`, so the three spell and parse them alike.

Each function takes the defaults its command needs: the Blender command passes None
wherever the .blend's own setting is to be kept.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from . import colormaps
from .io._common import VALUE_DTYPES


def add_value_options(p: argparse.ArgumentParser, source: str = "the data") -> None:
    """--range MIN MAX, --log, --linear: the value mapping, chosen from `source` when
    left open (amrstitch.defaults)."""
    p.add_argument(
        "--range",
        type=float,
        nargs=2,
        metavar=("MIN", "MAX"),
        help=f"value range (default: median to 99.5th percentile of {source})",
    )
    p.add_argument("--log", action="store_true", help=f"log scale (default: from {source})")
    p.add_argument("--linear", action="store_true", help=f"linear scale (default: from {source})")


def add_style_options(
    p: argparse.ArgumentParser,
    *,
    density: float | None,
    background: Sequence[float] | None,
    colormap_default: str = "the blue-teal-amber default ramp",
) -> None:
    """The transfer function's look: density, colour map, contours, PNG background and
    alpha, per-level weights."""
    p.add_argument(
        "--density",
        type=float,
        default=density,
        help="optical depth of an average ray through the domain at ramp alpha 1",
    )
    p.add_argument(
        "--colormap",
        choices=colormaps.COLORMAPS,
        help=f"colour map (default: {colormap_default})",
    )
    p.add_argument(
        "--contours",
        type=int,
        default=0,
        metavar="N",
        help="N narrow Gaussian opacity bands across the range instead of a ramp",
    )
    p.add_argument(
        "--background",
        type=float,
        nargs=3,
        default=background,
        metavar=("R", "G", "B"),
        help="PNG background, scene-linear RGB",
    )
    p.add_argument(
        "--transparent", action="store_true", help="PNG with alpha instead of the background colour"
    )
    p.add_argument("--opacity", type=float, nargs="+", help="per-level opacity weights")
    p.add_argument("--saturation", type=float, nargs="+", help="per-level saturation")


def add_overlay_options(p: argparse.ArgumentParser) -> None:
    """--legend, --legend-in-image, --boxes [WIDTH]: what is drawn beside or into the image."""
    p.add_argument(
        "--legend",
        action="store_true",
        help="also write a colour bar (<name>_legend.png) beside the render",
    )
    p.add_argument(
        "--legend-in-image",
        action="store_true",
        help="composite the colour bar into the final image's PNG",
    )
    p.add_argument(
        "--boxes",
        type=float,
        nargs="?",
        const=1.0,
        default=None,
        metavar="WIDTH",
        help="draw the grid boxes into the images, lines WIDTH pixels wide (1)",
    )


def add_storage_option(p: argparse.ArgumentParser, default: str | None = "float64") -> None:
    """How the loaded values are stored (amrstitch.load's dtype)."""
    p.add_argument(
        "--dtype",
        choices=VALUE_DTYPES,
        default=default,
        help="value storage: float32 halves the values' memory and renders the "
        "float32-rounded values exactly (bench/PRODUCTION.md)",
    )


def add_quality_options(
    p: argparse.ArgumentParser,
    *,
    samples_per_cell: int | None,
    mapping: str | None,
    order: str | None = None,
    with_order: bool = True,
    min_cell_pixels: float | None = 0.0,
    integration: str | None = "samples",
) -> None:
    """Riemann samples per cell, the linear or exact mapping, samples or pre-integrated
    pieces, the per-view level choice and the pass order."""
    p.add_argument(
        "--samples-per-cell",
        type=int,
        default=samples_per_cell,
        help="Riemann samples (or pre-integrated pieces) per cell",
    )
    p.add_argument("--mapping", choices=("linear", "exact"), default=mapping)
    p.add_argument(
        "--integration",
        choices=("samples", "preintegrated"),
        default=integration,
        help="midpoint samples per cell crossing, or pre-integrated pieces (for sharp "
        "transfer functions; bench/TRADEOFF.md)",
    )
    p.add_argument(
        "--min-cell-pixels",
        type=float,
        default=min_cell_pixels,
        metavar="PX",
        help="leave out the levels whose cells all appear smaller than PX pixels (0: none)",
    )
    if with_order:
        p.add_argument("--order", choices=("top-down", "bottom-up"), default=order)
