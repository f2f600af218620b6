"""What a distributed render needs, as plain data that travels to workers.

Native objects (Camera, TransferFunction, Mesh) are built on the worker from these
dicts, so nothing native is pickled and the client never holds a step's data. The
defaults follow `python -m amrstitch render`: the same framing, transfer function and
quality, so a series frame equals that command's final image for the same step.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np


def _default_density() -> float:
    from ..defaults import DEFAULT_DENSITY

    return float(DEFAULT_DENSITY)


def _default_background() -> tuple[float, float, float]:
    from ..cli import DEFAULT_BACKGROUND

    return tuple(float(v) for v in DEFAULT_BACKGROUND)


@dataclass(frozen=True)
class RenderSettings:
    """Everything but the camera: field, transfer function, quality, image size.

    None / False mean what `python -m amrstitch render` takes from the data: the field,
    the value range (median to 99.5th percentile) and the scale, here from the series'
    first step, so that every frame shares them.
    """

    field: str | int | None = None
    max_level: int | None = None
    size: tuple[int, int] = (640, 480)
    range: tuple[float, float] | None = None
    log: bool = False
    linear: bool = False
    density: float = dataclasses.field(default_factory=_default_density)  # optical depth at alpha 1
    colormap: str | None = None
    contours: int = 0
    background: tuple[float, float, float] | None = dataclasses.field(
        default_factory=_default_background
    )
    opacity: tuple[float, ...] = ()
    saturation: tuple[float, ...] = ()
    samples_per_cell: int = 4
    mapping: str = "exact"
    integration: str = "samples"  # or "preintegrated" (render()'s integration)
    dtype: str = "float64"  # or "float32": how each step's values are stored (load()'s dtype)
    # Per-view level choice (render()'s min_cell_pixels); whole steps only, not bricks.
    min_cell_pixels: float = 0.0
    threads: int = 0  # native threads per task; 0 = every core of the worker's machine

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class Domain:
    """What the client learns about a series from its first step (or headers): world
    bounds, the field and its default range and scale."""

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    value_range: tuple[float, float]
    num_levels: int = 1
    num_cells: int = 0
    field: str | None = None
    scale: str = "linear"


def domain_of(h: object, auto: bool = True) -> Domain:
    """The Domain of a loaded Hierarchy; with `auto`, the render command's default range
    and scale (amrstitch.defaults.value_defaults), else the data's min and max."""
    from .. import defaults

    lo, hi = (np.asarray(v, dtype=np.float64) for v in h.domain(0))
    dx, origin = np.asarray(h.dx(0)), np.asarray(h.origin)
    wlo, whi = origin + lo * dx, origin + (hi + 1) * dx
    if auto:
        d = defaults.value_defaults(h)
        vr, scale = (float(d.vmin), float(d.vmax)), d.scale
    else:
        vr, scale = tuple(float(v) for v in h.value_range), "linear"
    return Domain(
        tuple(float(v) for v in wlo),
        tuple(float(v) for v in whi),
        vr,
        int(h.num_levels),
        int(h.num_cells),
        h.field,
        scale,
    )


# ----------------------------------------------------------------------------- cameras


@dataclass(frozen=True)
class CameraSpec:
    """A camera as data. eye/target None: framed on the domain as the render command does.

    Either look-at (eye, target, up, fov or ortho_scale) or explicit 4x4 matrices
    (world_to_camera, projection, as amrstitch.Camera.from_matrices takes them).
    """

    eye: tuple[float, float, float] | None = None
    target: tuple[float, float, float] | None = None
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    fov: float = 40.0
    ortho_scale: float | None = None
    world_to_camera: tuple[tuple[float, ...], ...] | None = None
    projection: tuple[tuple[float, ...], ...] | None = None

    def _args(self, size: Sequence[int]) -> argparse.Namespace:
        return argparse.Namespace(
            size=(int(size[0]), int(size[1])),
            eye=None if self.eye is None else list(self.eye),
            target=None if self.target is None else list(self.target),
            up=list(self.up),
            fov=self.fov,
            ortho_scale=self.ortho_scale,
        )

    def framed(self, domain: Domain, size: Sequence[int]) -> CameraSpec:
        """The same camera with eye and target filled in as the render command frames
        the domain (amrstitch.cli.default_camera)."""
        from .. import defaults

        if self.world_to_camera is not None or (self.eye is not None and self.target is not None):
            return self
        lo, hi = np.asarray(domain.lo), np.asarray(domain.hi)
        args = self._args(size)
        width, height = args.size
        target = np.asarray(args.target, dtype=np.float64) if args.target else (lo + hi) / 2
        eye = np.asarray(args.eye, dtype=np.float64) if args.eye else None
        if eye is None:
            corners = defaults.box_corners(lo, hi)
            _, up, forward = defaults.look_axes(defaults.DEFAULT_DIRECTION, args.up)
            if args.ortho_scale:
                eye = target - forward * 2.0 * float(np.ptp(corners, axis=0).max())
            else:
                right = defaults.look_axes(defaults.DEFAULT_DIRECTION, args.up)[0]
                ty = float(np.tan(np.radians(args.fov) / 2))
                tx = ty * width / height
                d = defaults.fit_distance(corners, target, right, up, forward, (-tx, tx), (-ty, ty))
                eye = target - forward * d
        return CameraSpec(
            tuple(float(v) for v in eye),
            tuple(float(v) for v in target),
            self.up,
            self.fov,
            self.ortho_scale,
        )

    def build(self, size: Sequence[int], domain: Domain | None = None):  # noqa: ANN201
        """The native camera; what the spec leaves open frames `domain` exactly as
        `python -m amrstitch render` does (the same function builds it)."""
        from .. import Camera
        from ..cli import default_camera

        width, height = int(size[0]), int(size[1])
        if self.world_to_camera is not None:
            if self.projection is None:
                raise ValueError("a camera with world_to_camera also needs projection")
            return Camera.from_matrices(self.world_to_camera, self.projection, width, height)
        if domain is None:
            if self.eye is None or self.target is None:
                raise ValueError("camera has no eye or target and no domain to frame")
            domain = Domain(self.target, self.target, (0.0, 1.0))
        return default_camera(np.asarray(domain.lo), np.asarray(domain.hi), self._args(size))


_CAMERA_KEYS = {"eye", "target", "up", "fov", "ortho_scale", "world_to_camera", "projection"}


def camera_from_dict(d: dict, where: str = "camera") -> CameraSpec:
    """A CameraSpec from a JSON object; unknown keys are an error (typos must not pass)."""
    if not isinstance(d, dict):
        raise ValueError(f"{where}: expected an object with eye/target/up/fov, got {d!r:.60}")
    extra = set(d) - _CAMERA_KEYS - {"step"}
    if extra:
        raise ValueError(f"{where}: unknown keys {sorted(extra)} (known: {sorted(_CAMERA_KEYS)})")

    def vec(key: str, n: int = 3) -> tuple | None:
        if d.get(key) is None:
            return None
        v = np.asarray(d[key], dtype=np.float64)
        if v.shape != (n,) or not np.all(np.isfinite(v)):
            raise ValueError(f"{where}: {key} must be {n} finite numbers, got {d[key]!r}")
        return tuple(float(x) for x in v)

    def mat(key: str) -> tuple | None:
        if d.get(key) is None:
            return None
        m = np.asarray(d[key], dtype=np.float64)
        if m.shape != (4, 4) or not np.all(np.isfinite(m)):
            raise ValueError(f"{where}: {key} must be a finite 4x4 matrix")
        return tuple(tuple(float(x) for x in row) for row in m)

    fov = float(d.get("fov", 40.0))
    if not 0 < fov < 180:
        raise ValueError(f"{where}: fov {fov} is not between 0 and 180 degrees")
    ortho = d.get("ortho_scale")
    if ortho is not None and not float(ortho) > 0:
        raise ValueError(f"{where}: ortho_scale {ortho} is not positive")
    return CameraSpec(
        eye=vec("eye"),
        target=vec("target"),
        up=vec("up") or (0.0, 0.0, 1.0),
        fov=fov,
        ortho_scale=None if ortho is None else float(ortho),
        world_to_camera=mat("world_to_camera"),
        projection=mat("projection"),
    )


@dataclass(frozen=True)
class CameraPath:
    """One camera per step: a fixed camera, a list, keyframes, or an orbit.

    keyframes: (step index, CameraSpec) sorted by step; cameras between two keyframes
    are interpolated linearly in eye, target, up and fov (clamped before the first and
    after the last). orbit_deg turns the eye about the up axis through the target by
    that many degrees over the series (first step at 0, last at orbit_deg).
    """

    cameras: tuple[CameraSpec, ...] = (CameraSpec(),)
    keyframes: tuple[tuple[int, CameraSpec], ...] = ()
    orbit_deg: float = 0.0

    def at(self, index: int, count: int, domain: Domain, size: Sequence[int]) -> CameraSpec:
        """The camera of step `index` of `count` (framed on `domain` where it has to be)."""
        if self.keyframes:
            cam = _interpolate(self.keyframes, index, domain, size)
        elif len(self.cameras) == 1:
            cam = self.cameras[0]
        else:
            if len(self.cameras) != count:
                raise ValueError(
                    f"camera path has {len(self.cameras)} cameras for {count} steps (a .blend "
                    "gives one per frame of its frame range: make it as long as the series)"
                )
            cam = self.cameras[index]
        if self.orbit_deg:
            cam = _orbit(cam.framed(domain, size), self.orbit_deg * index / max(1, count - 1))
        return cam


def _interpolate(
    keys: Sequence[tuple[int, CameraSpec]], index: int, domain: Domain, size: Sequence[int]
) -> CameraSpec:
    framed = [(s, c.framed(domain, size)) for s, c in keys]
    if any(c.world_to_camera is not None for _, c in framed):
        raise ValueError("keyframes must be look-at cameras (eye/target/up/fov), not matrices")
    if index <= framed[0][0]:
        return framed[0][1]
    if index >= framed[-1][0]:
        return framed[-1][1]
    for (s0, a), (s1, b) in zip(framed, framed[1:], strict=False):
        if s0 <= index <= s1:
            w = (index - s0) / (s1 - s0)

            def mix(x: Sequence[float], y: Sequence[float], w: float = w) -> tuple:
                return tuple(float((1 - w) * p + w * q) for p, q in zip(x, y, strict=True))

            ortho = None
            if a.ortho_scale and b.ortho_scale:
                ortho = (1 - w) * a.ortho_scale + w * b.ortho_scale
            return CameraSpec(
                mix(a.eye, b.eye),
                mix(a.target, b.target),
                mix(a.up, b.up),
                (1 - w) * a.fov + w * b.fov,
                ortho,
            )
    raise AssertionError("unreachable: keyframes are sorted")


def _orbit(cam: CameraSpec, degrees: float) -> CameraSpec:
    if cam.world_to_camera is not None:
        raise ValueError("an orbit needs a look-at camera, not matrices")
    axis = np.asarray(cam.up, dtype=np.float64)
    axis /= np.linalg.norm(axis)
    v = np.asarray(cam.eye) - np.asarray(cam.target)
    a = math.radians(degrees)
    # Rodrigues' rotation of the eye offset about the up axis.
    v = v * math.cos(a) + np.cross(axis, v) * math.sin(a) + axis * (axis @ v) * (1 - math.cos(a))
    eye = np.asarray(cam.target) + v
    return CameraSpec(tuple(float(x) for x in eye), cam.target, cam.up, cam.fov, cam.ortho_scale)


def load_blend_cameras(path: str | os.PathLike, size: Sequence[int]) -> CameraPath:
    """The scene camera of a .blend at every frame of its frame range, one per step
    (step i at frame_start + i), as Blender's matrices for a `size` image.

    Needs the ``bpy`` module (pip ``bpy``, or run inside Blender) on the client only; the
    file is opened read-only and never saved. With the AMR add-on's dataset in the file,
    the cameras are in the dataset's coordinates (its root object's transform applied),
    as the add-on renders; without it, world coordinates are the data's.
    """
    try:
        import bpy  # noqa: PLC0415
    except ImportError:
        raise ValueError(
            f"{path}: a camera path from a .blend needs the bpy module (pip install bpy, "
            "or run inside Blender), or give the cameras as JSON"
        ) from None
    if not os.path.isfile(path):
        raise OSError(f"{path}: no such .blend file")
    bpy.ops.wm.open_mainfile(filepath=str(path), load_ui=False)
    scene = bpy.context.scene
    if scene.camera is None or scene.camera.type != "CAMERA":
        raise ValueError(f"{path}: scene {scene.name!r} has no camera")
    root = None
    settings = getattr(scene, "amr", None)
    if settings is not None and getattr(settings, "dataset", None) is not None:
        root = settings.dataset.amr.root
    width, height = int(size[0]), int(size[1])
    cams = []
    for frame in range(scene.frame_start, scene.frame_end + 1):
        scene.frame_set(frame)
        depsgraph = bpy.context.evaluated_depsgraph_get()
        cam = scene.camera.evaluated_get(depsgraph)
        projection = cam.calc_matrix_camera(
            depsgraph, x=width, y=height,
            scale_x=scene.render.pixel_aspect_x, scale_y=scene.render.pixel_aspect_y,
        )  # fmt: skip
        view = cam.matrix_world.inverted()
        if root is not None:
            view = view @ root.evaluated_get(depsgraph).matrix_world
        cams.append(
            CameraSpec(
                world_to_camera=tuple(tuple(float(x) for x in row) for row in view),
                projection=tuple(tuple(float(x) for x in row) for row in projection),
            )
        )
    return CameraPath(cameras=tuple(cams))


def load_camera_path(path: str | os.PathLike, size: Sequence[int] = (640, 480)) -> CameraPath:
    """Read a camera path: a .blend (load_blend_cameras), or JSON: one camera object, a
    list with one camera per step, or {"keyframes": [{"step": 0, "eye": ...}, ...]}."""
    if str(path).lower().endswith(".blend"):
        return load_blend_cameras(path, size)
    try:
        with open(path) as f:
            data = json.load(f)
    except OSError as e:
        raise OSError(f"{path}: cannot read the camera file: {e.strerror or e}") from None
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: not valid JSON: {e}") from None
    if isinstance(data, list):
        if not data:
            raise ValueError(f"{path}: the camera list is empty")
        cams = [camera_from_dict(d, f"{path}: camera {i}") for i, d in enumerate(data)]
        return CameraPath(cameras=tuple(cams))
    if isinstance(data, dict) and "keyframes" in data:
        keys = data["keyframes"]
        if not isinstance(keys, list) or not keys:
            raise ValueError(f"{path}: keyframes must be a non-empty list")
        out = []
        for i, d in enumerate(keys):
            if not isinstance(d, dict) or not isinstance(d.get("step"), int) or d["step"] < 0:
                raise ValueError(f"{path}: keyframe {i} needs an integer step >= 0")
            out.append((d["step"], camera_from_dict(d, f"{path}: keyframe {i}")))
        out.sort(key=lambda k: k[0])
        if len({s for s, _ in out}) != len(out):
            raise ValueError(f"{path}: two keyframes share a step")
        return CameraPath(keyframes=tuple(out))
    return CameraPath(cameras=(camera_from_dict(data, str(path)),))


# ------------------------------------------------------------------ worker-side builders


def transfer_function(settings: RenderSettings, domain: Domain):  # noqa: ANN201
    """The native TransferFunction, built as `python -m amrstitch render` builds it."""
    from .. import TransferFunction, defaults
    from ..cli import ramp_table, slab_opacity

    vmin, vmax = settings.range if settings.range else domain.value_range
    scale = "log" if settings.log else "linear" if settings.linear else domain.scale
    rgba = ramp_table(settings.colormap, settings.contours)
    rgba[:, 3] = slab_opacity(rgba[:, 3], settings.density)
    return TransferFunction(rgba, vmin, vmax, scale, defaults.domain_size(domain.lo, domain.hi))


def level_weights(values: Sequence[float], num_levels: int) -> list[float]:
    """Per-level weights padded with 1 (or cut) to the step's number of levels."""
    return (list(values) + [1.0] * num_levels)[:num_levels]


def refuse_level_choice(settings: RenderSettings) -> None:
    """Bricks cannot take the per-view level choice: each brick would choose its levels
    from its own boxes, and neighbours that chose differently would meet at a seam."""
    if settings.min_cell_pixels:
        raise ValueError(
            "min_cell_pixels needs whole steps: with bricks each brick would choose its "
            "levels from its own boxes (use max_level to leave levels out of a bricked render)"
        )
