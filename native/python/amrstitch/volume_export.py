"""Sampling the crack-free interpolant onto a sparse voxel grid, written as OpenVDB.

This is the approximate way into Cycles and EEVEE: a voxel grid interpolates between
voxel centres, so it only approaches the mesh's interpolant as voxels shrink (the
voxel size is the knob; bench/bench_vdb.py measures its cost and error). Values come
from ``Mesh.sample`` at voxel centres, so at those points the grid is the interpolant.

Only what the transfer function can show is stored: the grid is processed in slabs
of OpenVDB leaf nodes (8^3 voxels); a leaf is kept when any voxel in it or next to it
is visible (alpha > 0 after the level weight), so trilinear lookups at the edge of the
visible region still see real values. Everything else is the background, which the
material treats as empty.

The ``openvdb`` module is not a dependency of amrstitch: Blender ships one (inside
Blender it imports as is; with the pip ``bpy`` module call :func:`blender_openvdb`
first, or pass any OpenVDB Python module as ``openvdb=``).
"""

from __future__ import annotations

import glob
import importlib
import math
import os
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import numpy as np

from ._core import Hierarchy, Mesh, TransferFunction

__all__ = [
    "VoxelPlan",
    "VolumeExport",
    "plan_voxels",
    "sample_voxels",
    "export_vdb",
    "blender_openvdb",
    "background_value",
    "data_min",
    "DEFAULT_MEMORY_BUDGET",
]

LEAF = 8  # OpenVDB's leaf node edge (voxels)
# Dense bytes per voxel while planning: float32 value + float32 level.
_BYTES_PER_VOXEL = 8
DEFAULT_MEMORY_BUDGET = 1 << 30  # 1 GiB of (dense, worst case) grid
VALUE_GRID = "value"
LEVEL_GRID = "level"


@dataclass(frozen=True)
class VoxelPlan:
    """Where the voxels are: voxel (i, j, k) has its centre at origin + (i, j, k) * size."""

    origin: tuple[float, float, float]
    voxel_size: float
    shape: tuple[int, int, int]
    reason: str

    @property
    def voxels(self) -> int:
        return int(np.prod(self.shape, dtype=np.int64))

    def centres(self, k0: int, k1: int) -> np.ndarray:
        """World centres of voxel layers k0..k1-1 as (nx, ny, k1 - k0, 3)."""
        nx, ny, _ = self.shape
        o = np.asarray(self.origin)
        i = o[0] + np.arange(nx) * self.voxel_size
        j = o[1] + np.arange(ny) * self.voxel_size
        k = o[2] + np.arange(k0, k1) * self.voxel_size
        x, y, z = np.meshgrid(i, j, k, indexing="ij")
        return np.stack([x, y, z], axis=-1)


@dataclass(frozen=True)
class VolumeExport:
    """What an export wrote and what it cost."""

    path: Path
    plan: VoxelPlan
    active_voxels: int
    leaves_kept: int
    leaves_total: int
    seconds: float
    grid_bytes: int  # OpenVDB's own memory estimate of the written grids


def _domain_box(h: Hierarchy) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = (np.asarray(v, dtype=float) for v in h.domain(0))
    dx = np.asarray(h.dx(0), dtype=float)
    o = np.asarray(h.origin, dtype=float)
    return o + lo * dx, o + (hi + 1.0) * dx


def plan_voxels(
    h: Hierarchy, voxel_size: float | None = None, memory_budget: int = DEFAULT_MEMORY_BUDGET
) -> VoxelPlan:
    """Voxels covering the level-0 domain.

    voxel_size None: the finest level's smallest dx when the dense grid fits
    ``memory_budget`` bytes, else that dx doubled until it fits; the reason says which.
    """
    wlo, whi = _domain_box(h)
    extent = whi - wlo
    finest = float(np.min(h.dx(h.num_levels - 1)))
    if voxel_size is not None:
        size = float(voxel_size)
        if not (math.isfinite(size) and size > 0):
            raise ValueError(f"voxel_size must be a positive number, got {voxel_size!r}")
        reason = f"voxel size {size:.6g} as asked (finest dx {finest:.6g})"
    else:
        size = finest
        doublings = 0
        while _BYTES_PER_VOXEL * np.prod(np.ceil(extent / size)) > memory_budget:
            size *= 2.0
            doublings += 1
        budget = f"{memory_budget / 2**20:.0f} MiB"
        if doublings == 0:
            reason = f"finest level dx {finest:.6g}: its grid fits the {budget} budget"
        else:
            reason = (
                f"finest level dx {finest:.6g} would exceed the {budget} budget; "
                f"using {2**doublings}x coarser voxels ({size:.6g})"
            )
    shape = tuple(int(max(1, math.ceil(e / size - 1e-9))) for e in extent)
    voxels = int(np.prod(shape, dtype=np.int64))
    if voxels > 2**40:
        raise ValueError(f"{voxels} voxels of size {size:.6g} is too many: use a larger voxel")
    # Centre the grid on the domain so the margins on both sides are equal.
    origin = wlo + 0.5 * (extent - (np.asarray(shape) - 1) * size)
    return VoxelPlan(tuple(float(v) for v in origin), size, shape, reason)


def _level_weight(levels: np.ndarray, weights: list[float] | None) -> np.ndarray:
    w = np.ones(levels.shape)
    if weights:
        table = np.ones(max(len(weights), int(levels.max(initial=0)) + 1))
        table[: len(weights)] = weights
        inside = levels >= 0
        w[inside] = table[levels[inside]]
    return w


def _dilate(mask: np.ndarray) -> np.ndarray:
    """Voxels visible or face/edge/corner-adjacent to a visible one (3x3x3)."""
    out = mask.copy()
    for axis in range(3):
        grown = out.copy()
        src = [slice(None)] * 3
        dst = [slice(None)] * 3
        src[axis], dst[axis] = slice(1, None), slice(None, -1)
        grown[tuple(dst)] |= out[tuple(src)]
        src[axis], dst[axis] = slice(None, -1), slice(1, None)
        grown[tuple(dst)] |= out[tuple(src)]
        out = grown
    return out


def sample_voxels(
    mesh: Mesh,
    tf: TransferFunction,
    plan: VoxelPlan,
    level_opacity: list[float] | None = None,
    background: float | None = None,
) -> Iterator[tuple[int, np.ndarray, np.ndarray, int, int]]:
    """Yield (k0, values, levels, kept_leaves, leaves) per slab of LEAF voxel layers.

    values: float32 (nx, ny, nk), the interpolant at voxel centres where kept, else
    ``background``; levels: float32 level of the cell there (-1 where not kept).
    """
    nx, ny, nz = plan.shape
    if background is None:
        background = background_value(tf)
    for k0 in range(0, nz, LEAF):
        k1 = min(nz, k0 + LEAF)
        # One voxel layer of halo on each side for the dilation across slabs.
        h0, h1 = max(0, k0 - 1), min(nz, k1 + 1)
        pts = plan.centres(h0, h1).reshape(-1, 3)
        values, levels = mesh.sample_with_levels(pts)
        alpha = tf(values)[..., 3] * _level_weight(levels, level_opacity)
        visible = (alpha > 0) & np.isfinite(values)
        shape = (nx, ny, h1 - h0)
        keep = _dilate(visible.reshape(shape))[:, :, k0 - h0 : k0 - h0 + (k1 - k0)]
        values = values.reshape(shape)[:, :, k0 - h0 : k0 - h0 + (k1 - k0)]
        levels = levels.reshape(shape)[:, :, k0 - h0 : k0 - h0 + (k1 - k0)]
        # Keep whole leaves: pad to leaf multiples, reduce per leaf, expand back.
        px, py = -nx % LEAF, -ny % LEAF
        padded = np.pad(keep, ((0, px), (0, py), (0, LEAF - (k1 - k0))))
        lx, ly = padded.shape[0] // LEAF, padded.shape[1] // LEAF
        leaf_keep = padded.reshape(lx, LEAF, ly, LEAF, LEAF).any(axis=(1, 3, 4))
        full = np.repeat(np.repeat(leaf_keep, LEAF, 0), LEAF, 1)[:nx, :ny]
        keep = np.broadcast_to(full[:, :, None], keep.shape) & np.isfinite(values)
        out_v = np.where(keep, values, background).astype(np.float32)
        out_l = np.where(keep, levels, -1).astype(np.float32)
        yield k0, out_v, out_l, int(leaf_keep.sum()), leaf_keep.size


def background_value(tf: TransferFunction, data_min: float | None = None) -> float:
    """A value far below the transfer function's range and the data: read as empty."""
    lo, hi = tf.vmin, tf.vmax
    floor = lo if data_min is None or not math.isfinite(data_min) else min(lo, data_min)
    if tf.scale == "log":
        return float(min(floor, 0.0) - abs(hi) * 1e3 - 1.0)
    return float(floor - 1e3 * (hi - lo))


def data_min(h: Hierarchy) -> float:
    """Smallest finite value of the hierarchy's field (NaN when there is none)."""
    lows = [np.nanmin(h.data(level, b)) for level in range(h.num_levels)
            for b in range(h.num_boxes(level))]  # fmt: skip
    finite = [v for v in lows if np.isfinite(v)]
    return float(min(finite)) if finite else float("nan")


# Blender's OpenVDB module: "openvdb" from Blender 4.4 on, "pyopenvdb" in 4.2 and 4.3
# (the same bindings under the older name).
_VDB_NAMES = ("openvdb", "pyopenvdb")


def _import_vdb() -> ModuleType | None:
    for name in _VDB_NAMES:
        try:
            return importlib.import_module(name)
        except ImportError:
            continue
    return None


def blender_openvdb() -> ModuleType:
    """Blender's bundled OpenVDB module (also with the pip ``bpy`` module).

    Inside Blender it is on sys.path already, as ``openvdb`` (Blender 4.4+) or
    ``pyopenvdb`` (4.2, 4.3). The pip ``bpy`` wheel ships it under
    ``bpy/<version>/python/lib/python3.X/site-packages`` without putting that folder on
    sys.path; this adds it (after ``import bpy``). The pip ``bpy`` 4.2 wheel has none.
    """
    vdb = _import_vdb()
    if vdb is not None:
        return vdb
    try:
        import bpy  # noqa: PLC0415
    except ImportError as exc:
        raise ImportError(
            "OpenVDB export needs an openvdb Python module: run it inside Blender (which "
            "ships one), import bpy first, or pass openvdb=<module>"
        ) from exc
    root = bpy.utils.resource_path("LOCAL")
    py = f"python{sys.version_info[0]}.{sys.version_info[1]}"
    for folder in glob.glob(os.path.join(root, "python", "lib", py, "site-packages")):
        if folder not in sys.path:
            sys.path.append(folder)
    vdb = _import_vdb()
    if vdb is None:
        raise ImportError(
            f"this Blender ({bpy.app.version_string}) has no OpenVDB Python module "
            "(openvdb or pyopenvdb); Blender's own downloads ship one, the pip bpy 4.2 "
            "wheel does not"
        )
    return vdb


def export_vdb(
    h: Hierarchy,
    tf: TransferFunction,
    path: str | os.PathLike,
    *,
    mesh: Mesh | None = None,
    voxel_size: float | None = None,
    memory_budget: int = DEFAULT_MEMORY_BUDGET,
    level_opacity: list[float] | None = None,
    openvdb: ModuleType | None = None,
) -> VolumeExport:
    """Write the interpolant on a sparse grid to ``path`` (.vdb), atomically.

    Two float grids: ``value`` (the field at voxel centres) and ``level`` (the level of
    the cell there, for per-level weights in a material). Both are inactive (background)
    outside the kept leaves (background: :func:`background_value`, below the data and
    the transfer function's range). ``mesh``: the hierarchy's Mesh if already built.
    """
    vdb = openvdb or blender_openvdb()
    start = time.perf_counter()
    mesh = mesh if mesh is not None else Mesh(h)
    plan = plan_voxels(h, voxel_size, memory_budget)
    bg = background_value(tf, data_min(h))
    value = vdb.FloatGrid(background=bg)
    level = vdb.FloatGrid(background=-1.0)
    kept = total = 0
    for k0, v, lv, leaves_kept, leaves in sample_voxels(mesh, tf, plan, level_opacity, bg):
        value.copyFromArray(v, ijk=(0, 0, k0), tolerance=0.0)
        level.copyFromArray(lv, ijk=(0, 0, k0), tolerance=0.0)
        kept += leaves_kept
        total += leaves
    for grid, name in ((value, VALUE_GRID), (level, LEVEL_GRID)):
        grid.prune()
        xform = vdb.createLinearTransform(plan.voxel_size)
        xform.postTranslate(plan.origin)
        grid.transform = xform
        grid.name = name
        grid.gridClass = vdb.GridClass.FOG_VOLUME
    value["amrstitch_field"] = h.field
    value["amrstitch_source"] = h.source
    value["amrstitch_reason"] = plan.reason
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        vdb.write(str(tmp), grids=[value, level])
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return VolumeExport(
        path=path,
        plan=plan,
        active_voxels=int(value.activeVoxelCount()),
        leaves_kept=kept,
        leaves_total=total,
        seconds=time.perf_counter() - start,
        grid_bytes=int(value.memUsage() + level.memUsage()),
    )
