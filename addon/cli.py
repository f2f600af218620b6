"""`blender -b [scene.blend] -c amr_render [input] --out DIR ...`: batch renders."""

import argparse
import os

import bpy

from amrstitch import cli_options

from . import framing, ops_render, render_job


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="blender -b [scene.blend] -c amr_render",
        description="Render an AMR dataset headless: every pass and the final image as "
        "EXR (float, alpha) and PNG. INPUT is a .blend holding an imported dataset and a "
        "camera, or a data file / plotfile folder (imported and framed by a new camera). "
        "Without INPUT the already loaded .blend is used.",
    )
    p.add_argument("input", nargs="?", help=".blend, plotfile folder or AMR data file")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--field", default="", help="field to render")
    p.add_argument("--max-level", type=int, default=-1, help="finest level (-1: all)")
    cli_options.add_storage_option(p, default=None)  # None: the .blend's
    p.add_argument("--size", type=int, nargs=2, metavar=("W", "H"), help="image size")
    # Left open, an option keeps what the .blend holds (None: not given).
    cli_options.add_quality_options(
        p, samples_per_cell=None, mapping=None, order=None, min_cell_pixels=None, integration=None
    )
    cli_options.add_value_options(p)
    cli_options.add_style_options(
        p, density=None, background=None, colormap_default="the .blend's ramp"
    )
    cli_options.add_overlay_options(p)
    p.add_argument(
        "--frame",
        type=int,
        help="scene frame to render (a series shows that frame's step; default: current)",
    )
    p.add_argument(
        "--check-watertight",
        action="store_true",
        help="count pixels whose ray segments do not chain (exit status 3 if any)",
    )
    return p


def _apply(args: argparse.Namespace, scene: bpy.types.Scene) -> None:
    s = render_job.active_dataset(scene).amr
    if args.field:
        s.field = args.field
    if args.range:
        s.value_min, s.value_max = args.range
    if args.log or args.linear:
        s.value_scale = "LOG" if args.log else "LINEAR"
    if args.density is not None:
        s.density = args.density
    look = s.look
    if args.colormap:
        look.colormap = args.colormap.upper()
    if args.contours:
        look.style, look.contour_count = "CONTOURS", args.contours
    if args.background:
        look.background = args.background
    look.transparent = look.transparent or args.transparent
    look.legend = look.legend or args.legend
    look.legend_in_image = look.legend_in_image or args.legend_in_image
    if args.boxes:
        look.boxes_in_render, look.box_line_width = True, args.boxes
    for name in ("samples_per_cell", "mapping", "integration", "order", "min_cell_pixels"):
        value = getattr(args, name)
        if value is not None:
            value = value.upper().replace("-", "_") if isinstance(value, str) else value
            setattr(s, name, value)
    for attr, values in (("opacity", args.opacity), ("saturation", args.saturation)):
        for level, value in zip(s.levels, values or (), strict=False):
            setattr(level, attr, value)
    if args.check_watertight:
        s.check_watertight = True
    if args.dtype:
        s.value_storage = args.dtype.upper()


def _apply_size(args: argparse.Namespace, scene: bpy.types.Scene) -> None:
    if args.size:
        scene.render.resolution_x, scene.render.resolution_y = args.size
        scene.render.resolution_percentage = 100
    if args.frame is not None:
        scene.frame_set(args.frame)


def amr_render(argv: list[str]) -> int:
    args = _parser().parse_args(argv)
    try:
        return _render(args)
    except (RuntimeError, ValueError, OSError) as exc:  # bpy.ops raise RuntimeError
        print(f"amr_render: {exc}".strip())
        return 1


def _render(args: argparse.Namespace) -> int:
    if args.input and args.input.endswith(".blend"):
        bpy.ops.wm.open_mainfile(filepath=os.path.abspath(args.input))
        _apply_size(args, bpy.context.scene)
    elif args.input:
        _apply_size(args, bpy.context.scene)  # the framing needs the final aspect
        bpy.ops.import_scene.amr_hierarchy(
            filepath=os.path.abspath(args.input), field=args.field, max_level=args.max_level
        )
        # As `python -m amrstitch render`: the default direction, the domain in frame.
        framing.frame_camera(bpy.context.scene, bpy.context.scene.amr.dataset)
    else:
        _apply_size(args, bpy.context.scene)
    scene = bpy.context.scene
    if render_job.active_dataset(scene) is None:
        print("amr_render: no AMR dataset (give a data file or a .blend with one)")
        return 1
    _apply(args, scene)
    unchained: list[int | None] = []
    written = ops_render.render_to_files(
        scene,
        os.path.abspath(args.out),
        on_pass=lambda _i, p: unchained.append(p.stats["unchained_pixels"]),
    )
    for path in written:
        print(f"amr_render: wrote {path}")
    report = render_job.watertight_report(unchained)
    if report is not None:
        print(report[1].replace("AMR render", "amr_render"))
        return 3 if report[0] == "WARNING" else 0
    return 0


_handle = None


def register() -> None:
    global _handle
    if hasattr(bpy.utils, "register_cli_command"):  # Blender 4.2+
        _handle = bpy.utils.register_cli_command("amr_render", amr_render)


def unregister() -> None:
    global _handle
    if _handle is not None:
        bpy.utils.unregister_cli_command(_handle)
        _handle = None
