"""`python -m amrstitch render-series STEPS... --out DIR [--scheduler ADDR | --workers N]`."""

from __future__ import annotations

import argparse
import sys

from .. import cli_options, defaults
from ..cli import DEFAULT_BACKGROUND

HELP = "render every step of a series over Dask workers (pip install 'amrstitch[dask]')"


def add_series_parser(sub: argparse._SubParsersAction) -> None:
    s = sub.add_parser("render-series", help=HELP, description=HELP)
    s.add_argument("inputs", nargs="+", help="steps, quoted globs, or folders holding a series")
    s.add_argument(
        "--all-steps",
        action="store_true",
        help="each step given stands for its whole numbered series (pltNNNNN, fort.qNNNN, .npz)",
    )
    s.add_argument("--out", required=True, help="output folder (one <step>.exr/.png each)")
    where = s.add_mutually_exclusive_group()
    where.add_argument("--scheduler", help="address of a running Dask scheduler")
    where.add_argument(
        "--workers", type=int, help="local worker processes (default: cores/2; 0: serial)"
    )
    s.add_argument("--timeout", type=float, default=10.0, help="seconds to reach the scheduler")
    s.add_argument("--retries", type=int, default=2, help="reruns of a step that raised")
    s.add_argument("--skip-existing", action="store_true", help="keep frames already written")
    s.add_argument("--field", default=None, help="field to render (default: the first)")
    s.add_argument("--max-level", type=int, default=None, help="finest level to load")
    cli_options.add_storage_option(s)
    s.add_argument("--size", type=int, nargs=2, default=(640, 480), metavar=("W", "H"))
    s.add_argument(
        "--camera",
        help="camera JSON (one camera, a list per step, or keyframes) or a .blend (its scene "
        "camera at each frame of its frame range, one per step; needs bpy)",
    )
    s.add_argument("--eye", type=float, nargs=3, help="camera position (default: framed)")
    s.add_argument("--target", type=float, nargs=3, help="look-at point (default: centre)")
    s.add_argument("--up", type=float, nargs=3, default=(0.0, 0.0, 1.0))
    s.add_argument("--fov", type=float, default=40.0, help="vertical field of view, degrees")
    s.add_argument("--ortho-scale", type=float, help="orthographic view height instead")
    s.add_argument("--orbit", type=float, default=0.0, help="turn the eye by DEG over the series")
    cli_options.add_value_options(s, "step 1")
    cli_options.add_style_options(
        s, density=defaults.DEFAULT_DENSITY, background=DEFAULT_BACKGROUND
    )
    cli_options.add_quality_options(s, samples_per_cell=4, mapping="exact", with_order=False)
    s.add_argument("--threads", type=int, default=0, help="native threads per step (0: auto)")
    s.add_argument(
        "--bricks",
        type=int,
        default=1,
        help="split every step into this many spatial bricks over the workers, composited "
        "in view order (for steps too large for one worker; plotfiles read only each "
        "brick's boxes)",
    )


def series_command(args: argparse.Namespace) -> int:
    from .cluster import SchedulerUnreachable
    from .series import SeriesError, render_series
    from .settings import CameraPath, CameraSpec, RenderSettings, load_camera_path

    try:
        if args.camera:
            if args.eye or args.target or args.ortho_scale:
                raise ValueError("give --camera or --eye/--target/--ortho-scale, not both")
            cameras = load_camera_path(args.camera, tuple(args.size))
            cameras = CameraPath(cameras.cameras, cameras.keyframes, args.orbit)
        else:
            cam = CameraSpec(
                eye=tuple(args.eye) if args.eye else None,
                target=tuple(args.target) if args.target else None,
                up=tuple(args.up),
                fov=args.fov,
                ortho_scale=args.ortho_scale,
            )
            cameras = CameraPath(cameras=(cam,), orbit_deg=args.orbit)
        settings = RenderSettings(
            field=args.field,
            max_level=args.max_level,
            size=tuple(args.size),
            range=tuple(args.range) if args.range else None,
            log=args.log,
            linear=args.linear,
            density=args.density,
            colormap=args.colormap,
            contours=args.contours,
            background=None if args.transparent else tuple(args.background),
            opacity=tuple(args.opacity or ()),
            saturation=tuple(args.saturation or ()),
            samples_per_cell=args.samples_per_cell,
            mapping=args.mapping,
            integration=args.integration,
            dtype=args.dtype,
            min_cell_pixels=args.min_cell_pixels,
            threads=args.threads,
        )
        results = render_series(
            args.inputs,
            args.out,
            cameras,
            settings,
            scheduler=args.scheduler,
            workers=args.workers,
            retries=args.retries,
            timeout=args.timeout,
            skip_existing=args.skip_existing,
            bricks=args.bricks,
            whole_series=args.all_steps,
        )
    except SchedulerUnreachable as e:
        print(f"amrstitch: error: {e}", file=sys.stderr)
        return 4
    except (ImportError, ValueError, OSError, SeriesError) as e:
        print(f"amrstitch: error: {e}", file=sys.stderr)
        return 1
    print(f"amrstitch: {len(results)} frames in {args.out}", file=sys.stderr)
    return 0
