"""The OpenVDB export's trade: voxel size against time, memory and error.

For each dataset and three voxel sizes (the finest level's dx, 2x and 4x it) this
exports the interpolant with amrstitch.volume_export, then measures how far the voxel
grid's trilinear interpolation (what Cycles and EEVEE sample) is from the mesh's own
interpolant (Mesh.sample) at random points inside the visible region (every point
with all 8 surrounding voxels stored). Errors are relative to the transfer function's
value range (what the picture shows) and, in the last column, to the sampled values'
range. Memory: OpenVDB's estimate of the grids in memory and the file size.

    .venv/bin/python bench/bench_vdb.py            # prints the table, writes results
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bpy  # noqa: E402,F401  (puts Blender's openvdb within reach)

import amrstitch  # noqa: E402
from amrstitch import volume_export  # noqa: E402

from common import SHARED, measured_commit, tf_for  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"
POINTS = 200_000


def grid_values(vdb, path: str):
    grids = {g.name: g for g in vdb.readAll(path)[0]}
    grid = grids["value"]
    lo, hi = grid.evalActiveVoxelBoundingBox()
    shape = tuple(b - a + 1 for a, b in zip(lo, hi, strict=True))
    dense = np.zeros(shape, np.float32)
    grid.copyToArray(dense, ijk=lo)
    origin = np.array(grid.transform.indexToWorld(tuple(lo)))
    return dense, origin, grid.transform.voxelSize()[0]


def trilinear(dense: np.ndarray, origin: np.ndarray, size: float, pts: np.ndarray):
    """Trilinear interpolation of voxel-centred values, and where all 8 voxels exist."""
    u = (pts - origin) / size
    i0 = np.floor(u).astype(np.int64)
    f = u - i0
    shape = np.array(dense.shape)
    ok = np.all((i0 >= 0) & (i0 + 1 < shape), axis=1)
    i0, f = i0[ok], f[ok]
    out = np.zeros(len(i0))
    for corner in range(8):
        o = np.array([(corner >> a) & 1 for a in range(3)])
        w = np.prod(np.where(o == 1, f, 1.0 - f), axis=1)
        idx = i0 + o
        out += w * dense[idx[:, 0], idx[:, 1], idx[:, 2]]
    return out, ok


def measure(name: str, vdb, rng: np.random.Generator) -> list[dict]:
    path, field = SHARED[name]
    h = amrstitch.load(str(path), field=field)
    tf = tf_for(h)
    mesh = amrstitch.Mesh(h)
    finest = float(np.min(h.dx(h.num_levels - 1)))
    bg = volume_export.background_value(tf, volume_export.data_min(h))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for factor in (1, 2, 4):
            size = finest * factor
            path = os.path.join(tmp, f"{factor}.vdb")
            t0 = time.perf_counter()
            report = volume_export.export_vdb(h, tf, path, mesh=mesh, voxel_size=size, openvdb=vdb)
            seconds = time.perf_counter() - t0
            dense, origin, vsize = grid_values(vdb, path)
            lo = origin
            hi = origin + (np.array(dense.shape) - 1) * vsize
            pts = rng.uniform(lo, hi, size=(POINTS, 3))
            approx, ok = trilinear(
                np.where(dense > 0.5 * (bg + tf.vmin), dense, np.nan), origin, vsize, pts
            )
            stored = np.isfinite(approx)  # all 8 voxels stored (background is NaN here)
            truth = mesh.sample(pts[ok])
            good = stored & np.isfinite(truth)
            err = (approx[good] - truth[good]) / (tf.vmax - tf.vmin)
            span = float(np.ptp(truth[good])) if good.any() else 1.0
            rows.append(
                {
                    "dataset": name,
                    "voxel": f"{factor}x finest ({size:.4g})",
                    "shape": "x".join(map(str, report.plan.shape)),
                    "active": report.active_voxels,
                    "leaves": f"{report.leaves_kept}/{report.leaves_total}",
                    "seconds": seconds,
                    "grid_mb": report.grid_bytes / 2**20,
                    "file_mb": os.path.getsize(path) / 2**20,
                    "points": int(good.sum()),
                    "rmse": float(np.sqrt(np.mean(err**2))),
                    "max": float(np.max(np.abs(err))),
                    "max_data": float(np.max(np.abs(err))) * (tf.vmax - tf.vmin) / span,
                }
            )
    return rows


def main() -> None:
    vdb = volume_export.blender_openvdb()
    rng = np.random.default_rng(7)
    rows = []
    for name in ("amrclaw_frame3", "plt2_F"):
        rows += measure(name, vdb, rng)
    header = (
        "| dataset | voxel | grid | active voxels | leaves kept | export s | grids MiB "
        "| file MiB | points | RMSE / TF range | max / TF range | max / data range |"
    )
    lines = [header, "|" + "---|" * 12]
    for r in rows:
        lines.append(
            f"| {r['dataset']} | {r['voxel']} | {r['shape']} | {r['active']} | {r['leaves']} "
            f"| {r['seconds']:.2f} | {r['grid_mb']:.2f} | {r['file_mb']:.2f} | {r['points']} "
            f"| {r['rmse']:.2e} | {r['max']:.2e} | {r['max_data']:.2e} |"
        )
    commit = measured_commit()
    text = "\n".join([f"bench/bench_vdb.py at commit {commit}", "", *lines])
    print(text)
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "bench_vdb.txt").write_text(text + "\n")


if __name__ == "__main__":
    main()
