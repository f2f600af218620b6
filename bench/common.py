"""Shared pieces of the yt comparison and the quality trade-off benchmarks.

- one orthographic view, built both as an amrstitch.Camera and as a yt plane-parallel
  camera, with the image conventions of yt mapped onto ours (see YtView.render);
- one transfer function, given to amrstitch directly and translated into yt's
  emission/absorption tables (see yt_transfer_function);
- the analytic ground truth: the field itself integrated along every pixel's ray
  (vectorised numpy, emission-absorption with amrstitch's transfer-function semantics);
- interleaved timing (median of several runs);
- the process's resident memory (proc_status_kb).

Benchmarks, never tests.
"""

from __future__ import annotations

import statistics
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import amrstitch

ROOT = Path(__file__).resolve().parent.parent
DATA = Path("/work/shared/data")
if not DATA.exists():
    DATA = ROOT.parent / "shared" / "data"
RESULTS = Path(__file__).resolve().parent / "results"

# Shared datasets and the field each benchmark renders.
SHARED = {
    "amrclaw_frame3": (DATA / "amrclaw/euler_3d_radial_r22/fort.q0003", "density"),
    "plt2_F": (DATA / "amrex/plt2_F", "temp"),
    "plt_eb_3d": (DATA / "amrex/plt_eb_3d", "density"),
}


# -------------------------------------------------------------------------- memory
def proc_status_kb(key: str) -> float:
    """/proc/self/status's VmRSS or VmHWM (kB, Linux). Not getrusage's ru_maxrss: Linux
    carries that over fork and exec, so a child would report at least its parent's size."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return float(line.split()[1])
    raise RuntimeError(f"{key} not in /proc/self/status")


def measured_commit() -> str:
    """The checkout's commit when amrstitch is imported from it (PYTHONPATH=native/python,
    "+dirty native" with uncommitted native changes); otherwise the installed wheel's
    origin is unknown here and the label says so."""
    git = ["git", "-C", str(ROOT)]
    head = subprocess.run([*git, "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    commit = head.stdout.strip()
    if not Path(amrstitch.__file__).resolve().is_relative_to(ROOT / "native"):
        return f"wheel (checkout at {commit})"
    dirty = subprocess.run(
        [*git, "status", "--porcelain", "--", "native"], capture_output=True, text=True
    )
    return commit + ("+dirty native" if dirty.stdout.strip() else "")


# ---------------------------------------------------------------------------- view
@dataclass(frozen=True)
class View:
    """An orthographic view of a hierarchy's bounding box (eye outside the box)."""

    eye: np.ndarray
    target: np.ndarray
    up: np.ndarray
    height: float  # world units shown vertically
    width_px: int
    height_px: int
    depth: float  # length of the box the rays cross (yt needs it; covers the volume)

    @property
    def width(self) -> float:
        return self.height * self.width_px / self.height_px

    def camera(self) -> amrstitch.Camera:
        return amrstitch.Camera.orthographic(
            list(self.eye),
            list(self.target),
            list(self.up),
            self.height,
            self.width_px,
            self.height_px,
        )

    def resized(self, w: int, h: int) -> View:
        return View(self.eye, self.target, self.up, self.height, w, h, self.depth)


def bounding_box(h: amrstitch.Hierarchy) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = h.domain(0)
    o = np.array(h.origin, float)
    dx = np.array(h.dx(0), float)
    return o + np.array(lo) * dx, o + (np.array(hi) + 1) * dx


def oblique_view(h: amrstitch.Hierarchy, w: int = 512, hp: int = 512) -> View:
    """An oblique view (not along an axis, so rays cross faces, edges and vertices)."""
    lo, hi = bounding_box(h)
    centre = 0.5 * (lo + hi)
    diag = float(np.linalg.norm(hi - lo))
    d = np.array([0.62, 0.45, 0.64])
    d /= np.linalg.norm(d)
    eye = centre + 1.5 * diag * d
    return View(eye, centre, np.array([0.0, 0.0, 1.0]), 1.05 * diag, w, hp, 1.2 * diag)


# ---------------------------------------------------------------------- transfer fn
def make_tf(
    vmin: float, vmax: float, unit: float, alpha_max: float = 0.9, k: int = 256, ramp_end=1.0
):
    """A colour ramp (blue -> white -> orange) with opacity rising from 0 at vmin to
    alpha_max (opacity of a slab `unit` thick) at the fraction ramp_end of [vmin, vmax],
    constant above."""
    s = np.clip(np.linspace(0.0, 1.0, k) / ramp_end, 0, 1)
    rgba = np.empty((k, 4))
    rgba[:, 0] = np.clip(0.2 + 1.2 * s, 0, 1)
    rgba[:, 1] = np.clip(0.3 + 0.9 * s - 0.6 * s * s, 0, 1)
    rgba[:, 2] = np.clip(1.0 - 0.9 * s, 0, 1)
    rgba[:, 3] = alpha_max * s**1.5
    return amrstitch.TransferFunction(rgba, vmin, vmax, "linear", unit)


def cell_values(h: amrstitch.Hierarchy) -> np.ndarray:
    return np.concatenate(
        [np.ravel(h.data(lev, b)) for lev in range(h.num_levels) for b in range(h.num_boxes(lev))]
    )


def tf_for(h: amrstitch.Hierarchy, alpha_max: float = 0.9) -> amrstitch.TransferFunction:
    """make_tf placed on the data's distribution, as a user would: transparent up to the
    median cell value, opacity rising to alpha_max at the 99.5th percentile. Its range
    ends a little above the largest value, because yt's tables return 0 at and outside
    their bounds where ours clamp; below the range both give alpha 0."""
    return tf_from_values(cell_values(h), bounding_box(h), alpha_max)


def tf_by_volume(field: Callable, box, alpha_max: float = 0.9, n: int = 96, unit: float = 0.1):
    """tf_for's placement with the percentiles taken by volume (the analytic field on a
    uniform n^3 grid) rather than by cell count: on a hierarchy whose cells are mostly
    fine cells in a thin shell, the cell median lies inside the shell and would leave
    almost everything transparent. Opacity alpha_max per `unit` of the domain size (a
    thin shell needs a short unit to be seen)."""
    lo, hi = (np.asarray(v, float) for v in box)
    axes = [lo[a] + (np.arange(n) + 0.5) / n * (hi[a] - lo[a]) for a in range(3)]
    vals = field(*np.meshgrid(*axes, indexing="ij")).ravel()
    return tf_from_values(vals, box, alpha_max, unit)


def tf_from_values(vals: np.ndarray, box, alpha_max: float = 0.9, unit: float = 1.0):
    vals = vals[np.isfinite(vals)]
    vmax = float(vals.max())
    lo, top = (float(q) for q in np.percentile(vals, [50, 99.5]))
    hi = vmax + 1e-3 * (vmax - float(vals.min()))
    if not top > lo:
        top = hi
    box_lo, box_hi = box
    unit *= float(np.max(box_hi - box_lo))  # per domain size: same look at any scale
    return make_tf(lo, hi, unit, alpha_max, ramp_end=(top - lo) / (hi - lo))


def extinction_emission(tf: amrstitch.TransferFunction, values: np.ndarray):
    """Per world length: extinction tau(v) = -ln(1 - a(v)) / unit and emission
    tau(v) * rgb(v), the continuous model amrstitch's Riemann sums converge to."""
    rgba = tf(np.ascontiguousarray(values, dtype=np.float64))
    a = np.clip(rgba[..., 3], 0.0, 1.0 - 1e-12)
    tau = -np.log1p(-a) / tf.unit
    return tau, rgba[..., :3] * tau[..., None]


# ------------------------------------------------------------------------ truth
def pixel_rays(view: View) -> tuple[np.ndarray, np.ndarray]:
    """(H, W, 3) ray origins and the common unit direction of the orthographic camera,
    taken from amrstitch's own Camera.ray (origins are affine in the pixel index)."""
    cam = view.camera()
    o00, d, _, _ = cam.ray(0, 0)
    o10, _, _, _ = cam.ray(1, 0)
    o01, _, _, _ = cam.ray(0, 1)
    o00, o10, o01 = (np.array(v) for v in (o00, o10, o01))
    ys, xs = np.mgrid[0 : view.height_px, 0 : view.width_px]
    origins = o00 + xs[..., None] * (o10 - o00) + ys[..., None] * (o01 - o00)
    return origins, np.array(d)


def truth_image(
    field: Callable,
    box: tuple[np.ndarray, np.ndarray],
    view: View,
    tf: amrstitch.TransferFunction,
    n: int = 1024,
    points_per_chunk: int = 2_000_000,
) -> np.ndarray:
    """Premultiplied RGBA (H, W, 4) of the analytic field itself: each pixel's ray is
    clipped to `box` and cut into n equal steps; midpoint samples of the field go
    through the transfer function and are composited front to back with the same
    per-sample opacity 1 - (1 - a)^(ds/unit) as amrstitch (error O(ds^2); the callers
    check convergence against 2n)."""
    origins, d = pixel_rays(view)
    o_all = origins.reshape(-1, 3)
    lo, hi = box
    safe = np.where(d == 0, 1e-300, d)
    ta = (lo - o_all) / safe
    tb = (hi - o_all) / safe
    t0 = np.maximum(np.max(np.minimum(ta, tb), axis=1), 0.0)
    t1 = np.min(np.maximum(ta, tb), axis=1)
    hit = np.flatnonzero(t1 > t0)
    out = np.zeros((len(o_all), 4))
    mid = (np.arange(n) + 0.5) / n
    step = max(1, points_per_chunk // n)
    for c0 in range(0, len(hit), step):
        idx = hit[c0 : c0 + step]
        length = (t1[idx] - t0[idx])[:, None]
        t = t0[idx][:, None] + mid[None, :] * length  # (m, n)
        p = o_all[idx][:, None, :] + t[..., None] * d  # (m, n, 3)
        rgba = tf(field(p[..., 0], p[..., 1], p[..., 2]))
        a = np.minimum(np.clip(rgba[..., 3], 0.0, 1.0), 1.0 - 1e-15)
        op = -np.expm1((length / n) / tf.unit * np.log1p(-a))  # (m, n)
        trans = np.cumprod(1.0 - op, axis=1)
        before = np.concatenate([np.ones((len(idx), 1)), trans[:, :-1]], axis=1)
        w = before * op
        out[idx, :3] = np.einsum("mn,mnk->mk", w, rgba[..., :3])
        out[idx, 3] = 1.0 - trans[:, -1]
    return out.reshape(view.height_px, view.width_px, 4)


def errors(img: np.ndarray, ref: np.ndarray) -> tuple[float, float]:
    """(RMSE, max abs) over all pixels and the four premultiplied RGBA channels."""
    diff = np.asarray(img, np.float64) - np.asarray(ref, np.float64)
    return float(np.sqrt(np.mean(diff**2))), float(np.max(np.abs(diff)))


# ------------------------------------------------------------------------ timing
def interleaved_times(fns: dict, runs: int) -> dict[object, list[float]]:
    """Seconds of each callable over `runs` rounds, the callables run round-robin so that
    load from other jobs on the (shared) machine hits all of them alike."""
    times: dict = {k: [] for k in fns}
    for _ in range(runs):
        for k, fn in fns.items():
            t = time.perf_counter()
            fn()
            times[k].append(time.perf_counter() - t)
    return times


def interleaved_medians(fns: dict, runs: int) -> dict:
    """Median seconds of each callable (see interleaved_times)."""
    return {k: statistics.median(v) for k, v in interleaved_times(fns, runs).items()}


def yt_transfer_function(tf: amrstitch.TransferFunction, depth: float, nbins: int = 4096):
    """yt's ColorTransferFunction equivalent to `tf`, with grey_opacity=True.

    yt's sampler (utilities/lib/field_interpolation_tables.pxd, FIT_eval_transfer with
    grey_opacity=1) does per sample
        rgba <- dt * trgba + max(1 - dt * trgba[3], 0) * rgba
    where trgba[3] = alpha table(v) and trgba[0:3] = rgb tables(v) * alpha table(v)
    (ColorTransferFunction weights its red/green/blue tables by table 3, the alpha
    table: transfer_functions.py, add_field_table(..., weight_table_id=3)). dt is a step
    of the ray *parameter*, which runs 0..1 across the camera's depth (plane-parallel
    lens: v_dir = unit_vectors[2] * width[2]), so a world step is ds = dt * depth.
    As dt -> 0 this is dI/ds = extinction * (colour - I): the continuous model of
    amrstitch if
        alpha table = depth * tau(v)   (tau = -ln(1 - a(v)) / unit, per world length)
        rgb tables  = straight colour rgb(v)
    The image channels are then premultiplied colour and alpha = 1 - transmittance, as
    ours. What remains different: yt's per-sample opacity is the first-order dt * A
    (clamped at 1) instead of 1 - exp(-dt * A) (converges with num_samples), yt's tables
    interpolate tau linearly between nbins values instead of a (negligible at 4096
    bins), and yt's tables give 0 at and outside [vmin, vmax] (tf_for pads the range).
    """
    import yt

    ytf = yt.ColorTransferFunction((tf.vmin, tf.vmax), nbins=nbins, grey_opacity=True)
    x = np.linspace(tf.vmin, tf.vmax, nbins)
    rgb = tf(x)[:, :3]
    tau, _ = extinction_emission(tf, x)
    for k, chan in enumerate((ytf.red, ytf.green, ytf.blue)):
        chan.y[:] = rgb[:, k]
    ytf.alpha.y[:] = depth * tau
    return ytf


class YtView:
    """A yt scene on a plotfile showing `view`, with amrstitch's image conventions."""

    def __init__(
        self,
        plotfile: Path,
        field: str,
        view: View,
        tf: amrstitch.TransferFunction,
        ghost_zones: bool,
        threads: int,
        num_samples: int = 10,
    ) -> None:
        import yt

        yt.set_log_level(40)
        self.ds = yt.load(str(plotfile))
        if ghost_zones:
            # yt fetches ghost zones by reading a region one cell beyond each grid and
            # refuses to read outside a non-periodic domain; forcing periodicity is yt's
            # documented way out. It only changes vertex values on the domain boundary.
            self.ds.force_periodicity()
        fld = ("boxlib", field)
        self.scene = yt.create_scene(self.ds, field=fld, lens_type="plane-parallel")
        src = self.scene[0]
        # Our transfer function works on the linear value; yt would take log10 first.
        src.set_log(False)
        src.set_use_ghost_zones(ghost_zones)
        src.num_threads = threads
        src.num_samples = num_samples  # samples per cell crossing (yt default 10)
        src.transfer_function = yt_transfer_function(tf, view.depth)
        self.source = src
        self.look(view)

    def look(self, view: View) -> None:
        """Point the camera at `view` (image size included); the bricks are kept."""
        cam = self.scene.camera
        cam.resolution = (view.width_px, view.height_px)
        # Compositing order: yt's plane-parallel rays start at back_center = focus -
        # width[2] / 2 * unit_vectors[2] (the camera's side, unit_vectors[2] pointing
        # from the camera to the focus) and walk away from the camera, but every sample
        # is composited *in front* of what was gathered (rgba <- dt*E + (1-dt*A)*rgba),
        # and bricks come back-to-front as seen from a viewpoint beyond the far side. So
        # yt draws what an eye on the far side sees (checked with two slabs: the far one
        # occludes). We therefore give yt the mirrored camera: position on the far side,
        # looking back towards our eye; its rays then composite in our eye's order. The
        # pixel grid is the same lines of sight; the image comes out mirrored, which
        # to_our_layout undoes.
        cam.focus = self.ds.arr(view.target, "code_length")
        cam.position = self.ds.arr(2 * view.target - view.eye, "code_length")
        # yt puts its first and last pixel centres on the edges of width (lenses.pyx:
        # px = width * i / (n - 1) - width / 2); ours sit half a pixel inside. A width of
        # w * (n - 1) / n puts yt's pixel centres on ours.
        wx = view.width * (view.width_px - 1) / view.width_px
        wy = view.height * (view.height_px - 1) / view.height_px
        cam.width = self.ds.arr([wx, wy, view.depth], "code_length")
        cam.switch_orientation(normal_vector=view.eye - view.target, north_vector=view.up)
        self.view = view

    def set_threads(self, threads: int) -> None:
        self.source.num_threads = threads

    def build(self) -> None:
        """Bricks and vertex-centred data (ghost zones if asked): yt's one-time setup."""
        _ = self.source.volume
        self.source.volume.set_fields(
            [self.source.field], [False], no_ghost=not self.source.use_ghost_zones
        )
        self.source._volume_valid = True

    def render_raw(self) -> np.ndarray:
        self.scene.render()
        return np.asarray(self.source.current_image)

    def render(self) -> np.ndarray:
        """(H, W, 4) float32, row 0 on top, premultiplied, as amrstitch.

        yt's image is indexed [i, j] with pixel i along unit_vectors[0] (east) and j
        along unit_vectors[1] (north), j = 0 at the bottom; ours is [row, col] with
        row 0 at the top and col along the camera's right. See ORIENTATION below."""
        return to_our_layout(self.render_raw())


# yt image -> ours. With the mirrored camera of YtView, yt's east vector (north x
# normal, normal pointing to our eye) is our camera's right and north is our up, so
# ours[row, col] = yt[col, H - 1 - row]: transpose, then flip the rows. Checked with an
# off-centre blob against all flip/transpose combinations (bench_vs_yt.py
# --check-orientation prints the ranking).
ORIENTATION = ("transpose", "flip_rows")


def to_our_layout(im: np.ndarray, ops=ORIENTATION) -> np.ndarray:
    out = np.asarray(im, np.float64)
    for op in ops:
        if op == "transpose":
            out = out.transpose(1, 0, 2)
        elif op == "flip_rows":
            out = out[::-1]
        elif op == "flip_cols":
            out = out[:, ::-1]
    return np.ascontiguousarray(out.astype(np.float32))
