"""Make the demo .blend: AMRClaw blast wave (frame 3), camera, transfer function, weights.

Run inside a Blender that has the AMR Stitch extension enabled, e.g.
    blender -b --factory-startup --python sample_scenes/make_demo_scene.py -- --out demo.blend
(sample_scenes/render_demo.py does this in a bare Blender for you.)
"""

import argparse
import sys
from pathlib import Path

import bpy


def data_file() -> Path:
    here = Path(__file__).resolve().parent
    for parent in here.parents:
        candidate = parent / "shared" / "data" / "amrclaw" / "euler_3d_radial_r22" / "fort.q0003"
        if candidate.is_file():
            return candidate
    raise FileNotFoundError("shared/data/amrclaw/euler_3d_radial_r22/fort.q0003 not found")


def addon_module(name: str) -> object:
    """A module of the installed add-on (its package name depends on the repository)."""
    import importlib

    for pkg in bpy.context.preferences.addons.keys():
        if pkg.endswith("amr_stitch"):
            return importlib.import_module(f"{pkg}.addon.{name}")
    raise RuntimeError("the AMR Stitch extension is not enabled")


# Density of the blast wave at t = 1.5: ambient gas is 1.0 (kept transparent), the
# rarefied region behind the shock dips to 0.85 (faint blue), the shell peaks near 1.12
# (teal to amber) and the dense core at the corner reaches 3.35 (orange to white).
STOPS = (
    (0.84, (0.15, 0.35, 1.00, 0.50)),
    (0.95, (0.15, 0.35, 1.00, 0.00)),
    (1.03, (1.00, 0.45, 0.05, 0.00)),
    (1.10, (1.00, 0.45, 0.05, 0.60)),
    (1.50, (1.00, 0.75, 0.30, 0.50)),
    (3.35, (1.00, 1.00, 0.90, 1.00)),
)

# Optical depth of an average ray through the domain (mean chord 4/3 of [0, 2]^3) where
# the ramp's alpha is 1: 3 per unit length.
DENSITY = 4.0
VIEW = (-1.0, -1.2, 0.9)  # camera direction from the centre: the cut faces x=0, y=0


def transfer_stops(vmin: float, vmax: float) -> tuple:
    """STOPS on the ramp's [0, 1] for the value range [vmin, vmax]."""
    return tuple((min(max((v - vmin) / (vmax - vmin), 0.0), 1.0), rgba) for v, rgba in STOPS)


def make_scene(size: tuple[int, int] = (640, 480)) -> bpy.types.Collection:
    # Start light-free and empty (resetting to factory settings would disable add-ons).
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    status = bpy.ops.import_scene.amr_hierarchy(filepath=str(data_file()), field="density")
    if status != {"FINISHED"}:
        raise RuntimeError("import failed")
    coll = scene.amr.dataset
    s = coll.amr
    bpy.ops.amr.reset_range(mode="MINMAX")  # the stops below are placed on min..max
    addon_module("transfer").set_ramp(s.ramp.color_ramp, transfer_stops(s.value_min, s.value_max))
    s.density = DENSITY
    # Coarse levels a little desaturated, so the refinement reads at a glance.
    for level, (opacity, saturation) in zip(
        s.levels, ((1.0, 0.55), (1.0, 0.8), (1.0, 1.0)), strict=False
    ):
        level.opacity, level.saturation = opacity, saturation
    # The blast sits in the corner at the origin: look at it, not at the domain's centre.
    addon_module("framing").frame_camera(
        scene, coll, direction=VIEW, lens=50.0, fill=0.7, target=(0.75, 0.75, 0.6)
    )
    scene.world = scene.world or bpy.data.worlds.new("World")
    scene.amr.output_dir = "//render"
    return coll


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--out", required=True, help="where to save the .blend")
    parser.add_argument("--size", type=int, nargs=2, default=(640, 480))
    args = parser.parse_args(argv)
    make_scene(tuple(args.size))
    bpy.ops.wm.save_as_mainfile(filepath=str(Path(args.out).resolve()))
    print(f"make_demo_scene: saved {args.out}")


if __name__ == "__main__":
    main(sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else [])
