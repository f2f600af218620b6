"""The README's main job: render the demo scene headless, one image per pass.

    .venv/bin/python sample_scenes/render_demo.py --out out

Starts a bare Blender (the `bpy` module, fresh temporary user folders) with the built
extension zip from dist/ installed, exactly as tests/blender_harness.py does, makes the
demo scene (sample_scenes/make_demo_scene.py), saves it as out/amr_demo.blend and renders
it with bpy.ops.amr.render: out/<dataset>_pass<N>.exr/.png per pass plus the final image.
"""

import argparse
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))
from blender_harness import run_in_blender  # noqa: E402

SCRIPT = """
import runpy, time
demo = runpy.run_path(ARGS["make_scene"], run_name="make_demo_scene")
demo["make_scene"](tuple(ARGS["size"]))
bpy.ops.wm.save_as_mainfile(filepath=ARGS["blend"])
t0 = time.perf_counter()
status = bpy.ops.amr.render(output_dir=ARGS["out"])
RESULT["render_s"] = time.perf_counter() - t0
RESULT["status"] = sorted(status)
"""


def write_montage(out: Path, passes: list[Path], target: Path) -> None:
    """The passes side by side over dark grey (the README's picture)."""
    import numpy as np
    import OpenImageIO as oiio

    straight = oiio.ImageSpec()
    straight.attribute("oiio:UnassociatedAlpha", 1)
    tiles = []
    for png in passes:
        inp = oiio.ImageInput.open(str(png), straight)
        tiles.append(inp.read_image("uint8").astype(np.float32) / 255.0)
        inp.close()
    rgba = np.concatenate(tiles, axis=1)
    rgb = rgba[..., :3] * rgba[..., 3:] + 0.12 * (1.0 - rgba[..., 3:])
    pixels = np.round(rgb * 255).astype(np.uint8)
    image = oiio.ImageOutput.create(str(target))
    image.open(str(target), oiio.ImageSpec(pixels.shape[1], pixels.shape[0], 3, "uint8"))
    image.write_image(pixels)
    image.close()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="out", help="output folder (default: out)")
    parser.add_argument("--size", type=int, nargs=2, default=(640, 480), metavar=("W", "H"))
    parser.add_argument("--blender", default="5.2", choices=("5.2", "4.5"))
    parser.add_argument("--montage", type=Path, help="also write the passes side by side")
    args = parser.parse_args()
    out = Path(args.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob("*_pass*.*"):
        old.unlink()  # a fresh set of passes, not a mix with an older run
    t0 = time.perf_counter()
    result = run_in_blender(
        SCRIPT,
        blender=args.blender,
        args={
            "make_scene": str(HERE / "make_demo_scene.py"),
            "size": list(args.size),
            "blend": str(out / "amr_demo.blend"),
            "out": str(out),
        },
        timeout=1800,
    )
    if result.get("status") != ["FINISHED"]:
        print(result["_stdout"][-3000:])
        print("render_demo: the render failed", file=sys.stderr)
        return 1
    files = sorted(p.name for p in out.iterdir() if p.suffix in (".exr", ".png"))
    print(f"render_demo: {len(files)} images in {out} (render {result['render_s']:.1f} s, "
          f"total {time.perf_counter() - t0:.1f} s)")  # fmt: skip
    for name in files:
        print(f"  {name}")
    if args.montage:
        write_montage(out, sorted(out.glob("*_pass*.png")), args.montage)
    return 0


if __name__ == "__main__":
    sys.exit(main())
