"""An independent reference integrator for the render tests (no tests here).

Written from the paper (Weber et al. 2001, section 5, equations 3 to 8) and the
documented semantics of the public API, not from the renderer's code:

- Emission-absorption (Max): along a ray, the transparency T(s) = exp(-int tau) and the
  emission E = int C tau T ds (equations 1, 2). The transfer function gives, per data
  value, a straight colour C and an opacity `a` of a slab `unit` world units thick, so
  tau = -ln(1 - a) / unit (equation 5, slab convention of ``TransferFunction``).
- The integrals are Riemann sums with fine equidistant steps dt (equations 6 to 8): a
  step's opacity is o = 1 - (1 - a)^(dt / unit) at its midpoint, composited front to
  back, E += T o C, T *= 1 - o (this is equations 3 and 4 applied step by step).
- The table (``TransferFunction`` docstring): K entries evenly over [vmin, vmax], or
  over [log10 vmin, log10 vmax] for scale "log", linear between entries, clamped
  outside; NaN data is transparent. Per level (paper section 7): opacity a -> min(1, w a),
  the colour's HSV saturation multiplied by a weight (clamped to 1), hue and value kept.
- The interpolant is ``Mesh.sample`` (NaN outside every cell) or an analytic field. A top-
  down pass k shows ``Mesh(h, max_level=k)``; a bottom-up pass j shows the complete
  mesh's cells of levels >= L - j. Which level's cell holds a point follows the mesh's
  definition (DESIGN.md section 4), see ``LevelMap``.
- Rays come from the camera's two matrices (``Camera.world_to_camera`` and the OpenGL
  ``Camera.projection``) with the documented pixel convention (row 0 at the top, centres
  at half-integers), clipped to the camera's near/far distances.

Everything is vectorised over pixels and steps; Python loops only over chunks of rays.

Sampling error: the midpoint rule on [t0, t1] with n equal steps has error
O(dt^2) where the integrand is smooth; the interpolant is only continuous across cell
faces (and the table across its entries), which keeps the global error O(dt^2). Where a
ray crosses the edge of the mesh inside its clip box (a "sliver" where fine boxes touch
the domain boundary, or NaN data), the midpoint rule is only O(dt) for that one step:
at most tau_max * dt of optical depth per crossing, so the integrator finds that edge by
bisection and ends the step there, which restores O(dt^2). A ray that stays inside the
mesh for less than one step between two NaN samples (grazing a corner) is missed; views
must not graze the mesh that closely. ``render`` returns the result at
step dt and ``error_estimate`` the Richardson estimate |I(dt) - I(2 dt)| / 3 of its error.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

import amrstitch

Sampler = Callable[[np.ndarray], np.ndarray]  # (N, 3) world points -> (N,) values


# --- rays -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Rays:
    origin: np.ndarray  # (H, W, 3)
    direction: np.ndarray  # (H, W, 3), unit length
    tmin: np.ndarray  # (H, W)
    tmax: np.ndarray  # (H, W)


def camera_rays(cam: amrstitch.Camera) -> Rays:
    """Each pixel's ray through its centre, from the camera's matrices alone.

    NDC of pixel (px, py): x = (px + 0.5) / W * 2 - 1, y = 1 - (py + 0.5) / H * 2 (row 0
    on top). Unprojecting NDC (x, y, -1) with the inverse OpenGL projection gives a point
    on the near plane in camera space (camera looks along -z). A perspective ray starts
    at the eye; an orthographic one on the eye plane z = 0. t is world distance; the
    visible part is camera depth in [near, far] (look_at cameras: [0, inf)).
    """
    W, H = cam.width, cam.height
    px, py = np.meshgrid(np.arange(W) + 0.5, np.arange(H) + 0.5)
    ndc = np.stack([px / W * 2 - 1, 1 - py / H * 2, -np.ones_like(px), np.ones_like(px)], -1)
    inv_p = np.linalg.inv(np.asarray(cam.projection, float))
    q = ndc @ inv_p.T
    q = q[..., :3] / q[..., 3:]
    c2w = np.linalg.inv(np.asarray(cam.world_to_camera, float))
    R, tr = c2w[:3, :3], c2w[:3, 3]
    if cam.is_orthographic:
        d_cam = np.broadcast_to([0.0, 0.0, -1.0], q.shape)
        o_cam = q * [1.0, 1.0, 0.0]
    else:
        d_cam = q / -q[..., 2:3]  # depth 1 per unit of d_cam
        o_cam = np.zeros_like(q)
    d = d_cam @ R.T
    per_depth = np.linalg.norm(d, axis=-1)  # world length per unit of camera depth
    origin = o_cam @ R.T + tr
    direction = d / per_depth[..., None]
    tmin = cam.near * per_depth
    tmax = np.where(np.isinf(cam.far), np.inf, cam.far * per_depth)
    return Rays(origin, direction, tmin, tmax)


def clip_to_box(rays: Rays, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(t0, t1) of each ray inside the box [lo, hi] and its own [tmin, tmax]; t1 <= t0
    where it misses."""
    o, d = rays.origin, rays.direction
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d
        ta = (lo - o) * inv
        tb = (hi - o) * inv
    par = d == 0
    inside = (o >= lo) & (o <= hi)
    near = np.where(par, np.where(inside, -np.inf, np.inf), np.minimum(ta, tb))
    far = np.where(par, np.where(inside, np.inf, -np.inf), np.maximum(ta, tb))
    t0 = np.maximum(near.max(-1), rays.tmin)
    t1 = np.minimum(far.min(-1), rays.tmax)
    return t0, t1


# --- transfer function ------------------------------------------------------------------


def _hsv_saturate(rgb: np.ndarray, weight: float) -> np.ndarray:
    """Scale the HSV saturation of straight colours by weight (clamped to 1)."""
    v = rgb.max(-1)
    m = rgb.min(-1)
    c = v - m
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(v > 0, c / v, 0.0)
        r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
        safe = np.where(c > 0, c, 1.0)
        # Hue in sextants [0, 6), standard HSV.
        h = np.where(
            v == r, ((g - b) / safe) % 6, np.where(v == g, (b - r) / safe + 2, (r - g) / safe + 4)
        )
    h = np.where(c > 0, h, 0.0)
    s2 = np.minimum(1.0, s * weight)
    c2 = v * s2
    x = c2 * (1 - np.abs(h % 2 - 1))
    sextant = np.floor(h).astype(int) % 6
    z = np.zeros_like(v)
    table = np.stack(
        [
            np.stack([c2, x, z], -1),
            np.stack([x, c2, z], -1),
            np.stack([z, c2, x], -1),
            np.stack([z, x, c2], -1),
            np.stack([x, z, c2], -1),
            np.stack([c2, z, x], -1),
        ],
        0,
    )
    out = np.take_along_axis(table, sextant[None, ..., None].repeat(3, -1), 0)[0]
    return out + (v - c2)[..., None]


class Table:
    """The transfer function's documented meaning, evaluated in NumPy."""

    def __init__(self, tf: amrstitch.TransferFunction):
        self.rgba = np.asarray(tf.rgba, float)
        self.log = tf.scale == "log"
        self.x0 = np.log10(tf.vmin) if self.log else tf.vmin
        self.x1 = np.log10(tf.vmax) if self.log else tf.vmax
        self.unit = tf.unit

    def __call__(self, values: np.ndarray, opacity: float = 1.0, saturation: float = 1.0):
        """Straight RGBA (values.shape + (4,)); alpha is the slab opacity over `unit`."""
        v = np.asarray(values, float)
        nan = np.isnan(v)
        k = len(self.rgba)
        with np.errstate(divide="ignore", invalid="ignore"):
            x = np.where(v > 0, np.log10(np.where(v > 0, v, 1.0)), -np.inf) if self.log else v
            f = (x - self.x0) / (self.x1 - self.x0) * (k - 1)
        f = np.clip(np.nan_to_num(f, nan=0.0, neginf=0.0, posinf=k - 1), 0, k - 1)
        if k == 1:
            out = np.broadcast_to(self.rgba[0], v.shape + (4,)).copy()
        else:
            i = np.minimum(np.floor(f).astype(int), k - 2)
            w = (f - i)[..., None]
            out = self.rgba[i] * (1 - w) + self.rgba[i + 1] * w
        if opacity != 1.0:
            out[..., 3] = np.minimum(1.0, opacity * out[..., 3])
        if saturation != 1.0:
            out[..., :3] = _hsv_saturate(out[..., :3], saturation)
        out[nan] = 0.0
        return out


# --- which level's cell holds a point ---------------------------------------------------


class LevelMap:
    """Level of the mesh cell that holds each point (DESIGN.md section 4).

    A lattice cube of level l is emitted when one of its corners is a level-l cell and
    none is covered by level l + 1. So the complete mesh's cells of level >= l fill
    exactly the level-(l-1) lattice cubes that have a corner covered by level l (with
    proper nesting those cubes have all eight corners at level l-1: they are axis-aligned
    boxes between cell centres), plus, where level l reaches the domain boundary, the
    thin layer beyond the outermost level-(l-1) centres. The level of a point is the
    largest l whose region holds it (the regions are nested).
    """

    def __init__(self, h: amrstitch.Hierarchy, max_level: int | None = None):
        top = h.num_levels - 1 if max_level is None else min(max_level, h.num_levels - 1)
        self.origin = np.asarray(h.origin, float)
        self.levels = []  # per l = 1..top: (dx of l-1, domain lo of l-1, removed-cube grid)
        for lev in range(1, top + 1):
            dlo, dhi = (np.asarray(v) for v in h.domain(lev - 1))
            n = dhi - dlo + 1
            cov = np.zeros(tuple(n), bool)
            r = h.ratios[lev - 1]
            for lo, hi in np.asarray(h.boxes(lev)):
                a, b = lo // r - dlo, hi // r - dlo
                cov[a[0] : b[0] + 1, a[1] : b[1] + 1, a[2] : b[2] + 1] = True
            rem = np.zeros(tuple(n - 1), bool)
            for o in np.ndindex(2, 2, 2):
                rem |= cov[o[0] : n[0] - 1 + o[0], o[1] : n[1] - 1 + o[1], o[2] : n[2] - 1 + o[2]]
            self.levels.append((np.asarray(h.dx(lev - 1), float), dlo, rem))

    def __call__(self, points: np.ndarray) -> np.ndarray:
        out = np.zeros(points.shape[:-1], np.int32)
        for lev, (dx, dlo, rem) in enumerate(self.levels, start=1):
            q = (points - self.origin) / dx - 0.5 - dlo  # in cubes of the lattice
            last = np.asarray(rem.shape)
            # Beyond the outermost centres (not just on them, within rounding).
            bad = np.any((q < -1e-9) | (q > last + 1e-9), axis=-1)
            ic = np.clip(np.floor(q).astype(np.int64), 0, last - 1)
            inside = bad | rem[ic[..., 0], ic[..., 1], ic[..., 2]]
            out = np.where(inside, lev, out)
        return out


def extent(h: amrstitch.Hierarchy, max_level: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Bounding box of every box's cell centres over levels <= max_level: the mesh lies
    inside it, and where no fine box touches the domain boundary its faces are the mesh's."""
    top = h.num_levels - 1 if max_level is None else min(max_level, h.num_levels - 1)
    o = np.asarray(h.origin, float)
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for lev in range(top + 1):
        dx = np.asarray(h.dx(lev), float)
        b = np.asarray(h.boxes(lev))
        lo = np.minimum(lo, o + (b[:, 0].min(0) + 0.5) * dx)
        hi = np.maximum(hi, o + (b[:, 1].max(0) + 0.5) * dx)
    return lo, hi


# --- the integrator ---------------------------------------------------------------------


@dataclass
class Scene:
    """What to integrate: a sampler, its clip box and the level of each point."""

    sample: Sampler
    lo: np.ndarray
    hi: np.ndarray
    level_of: Callable[[np.ndarray], np.ndarray] | None = None
    min_level: int = 0  # bottom-up passes: cells of coarser levels are not drawn
    planes: tuple = ()  # (origin, dx) of the lattices whose planes bound level regions


def mesh_scene(h: amrstitch.Hierarchy, max_level: int | None = None, min_level: int = 0) -> Scene:
    """The interpolant of top-down pass `max_level` (None: complete), drawing only cells
    of level >= min_level (bottom-up pass L - min_level)."""
    mesh = amrstitch.Mesh(h, max_level=max_level)
    lo, hi = extent(h, max_level)
    lm = LevelMap(h, max_level)
    planes = tuple((lm.origin, dx) for dx, _, _ in lm.levels)
    return Scene(mesh.sample, lo, hi, lm, min_level, planes)


def analytic_scene(field, lo, hi) -> Scene:
    """An analytic field (f(x, y, z) on arrays) inside the box [lo, hi]."""
    return Scene(lambda p: field(p[:, 0], p[:, 1], p[:, 2]), np.asarray(lo), np.asarray(hi))


def _classes(scene: Scene, p: np.ndarray, vals: np.ndarray, by_level: bool) -> np.ndarray:
    """-1 where the sampler is NaN, else the cell's level (or 0 when levels do not matter)."""
    if not by_level:
        return np.where(np.isnan(vals), -1, 0)
    return np.where(np.isnan(vals), -1, scene.level_of(p))


def _boundary(scene: Scene, p_a: np.ndarray, p_b: np.ndarray, by_level: bool, iters: int = 14):
    """Fraction f in [0, 1] along p_a -> p_b where the class of p_a ends (bisection)."""
    ca = _classes(scene, p_a, scene.sample(p_a), by_level)
    lo = np.zeros(len(p_a))
    hi = np.ones(len(p_a))
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        q = p_a + mid[:, None] * (p_b - p_a)
        same = _classes(scene, q, scene.sample(q), by_level) == ca
        lo = np.where(same, mid, lo)
        hi = np.where(same, hi, mid)
    return 0.5 * (lo + hi)


def _plane_crossings(scene: Scene, o: np.ndarray, d: np.ndarray, t0, t1) -> list[np.ndarray]:
    """Per lattice of scene.planes and axis, the t of its planes between t0 and t1 (inf
    padded): cell levels are constant between consecutive crossings (LevelMap)."""
    out = []
    for org, dx in scene.planes:
        for a in range(3):
            with np.errstate(divide="ignore", invalid="ignore"):
                xa, xb = o[:, a] + t0 * d[:, a], o[:, a] + t1 * d[:, a]
                i0 = np.ceil((np.minimum(xa, xb) - org[a]) / dx[a] - 0.5)
                i1 = np.floor((np.maximum(xa, xb) - org[a]) / dx[a] - 0.5)
            ok = (d[:, a] != 0) & np.isfinite(i0) & np.isfinite(i1) & (i1 >= i0)
            count = np.where(ok, i1 - i0 + 1, 0).astype(np.int64)
            m = int(count.max()) if len(count) else 0
            if m == 0:
                continue
            ii = np.where(ok, i0, 0)[:, None] + np.arange(m)[None, :]
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (org[a] + (ii + 0.5) * dx[a] - o[:, a, None]) / d[:, a, None]
            out.append(np.where(np.arange(m)[None, :] < count[:, None], t, np.inf))
    return out


def _integrate(
    scene: Scene,
    rays: Rays,
    table: Table,
    step: float,
    level_opacity: Sequence[float],
    level_saturation: Sequence[float],
    chunk_points: int,
    depth: np.ndarray | None,
) -> np.ndarray:
    t0, t1 = clip_to_box(rays, scene.lo, scene.hi)
    if depth is not None:  # hook for per-pixel depth limits (opaque scene geometry)
        t1 = np.minimum(t1, depth.reshape(t1.shape))
    length = np.maximum(t1 - t0, 0.0).ravel()
    t0, t1 = t0.ravel(), t1.ravel()
    o = rays.origin.reshape(-1, 3)
    d = rays.direction.reshape(-1, 3)
    n = np.ceil(length / step).astype(np.int64)  # equal steps per ray, dt <= step
    dt = np.where(n > 0, length / np.maximum(n, 1), 0.0)
    npix = len(n)
    T = np.ones(npix)
    E = np.zeros((npix, 3))
    weights = {
        lev: (
            float(level_opacity[lev]) if lev < len(level_opacity) else 1.0,
            float(level_saturation[lev]) if lev < len(level_saturation) else 1.0,
        )
        for lev in range(64)
    }
    plain = all(w == (1.0, 1.0) for w in weights.values()) and scene.min_level == 0
    by_level = not plain and scene.level_of is not None
    todo = np.nonzero(n > 0)[0]
    kmax = int(n.max()) if len(todo) else 0
    per = max(1, chunk_points // max(3 * kmax, 1))
    for r0 in range(0, len(todo), per):
        live = todo[r0 : r0 + per]
        # Step edges: uniform, plus (with level weights) every lattice plane where the
        # level of the cell may change, so that no step straddles a level boundary.
        k = np.arange(kmax + 1)[None, :]
        edges = [np.where(k <= n[live, None], t0[live, None] + k * dt[live, None], np.inf)]
        edges[0][np.arange(len(live)), n[live]] = t1[live]
        if by_level:
            edges += _plane_crossings(scene, o[live], d[live], t0[live], t1[live])
        e = np.sort(np.concatenate(edges, 1), 1)
        with np.errstate(invalid="ignore"):
            ds = np.diff(e, axis=1)  # inf - inf past the ray's end: not valid
        valid = np.isfinite(e[:, 1:]) & (ds > 0)
        ds = np.where(valid, ds, 0.0)
        t = np.where(valid, 0.5 * (e[:, :-1] + e[:, 1:]), 0.0)
        p = o[live, None, :] + t[..., None] * d[live, None, :]
        vals = np.full(t.shape, np.nan)
        vals[valid] = scene.sample(p[valid])
        # Each step stands for [edge, next edge] around its midpoint. Where the integrand
        # jumps between two steps (the sampler turns NaN: the mesh's edge inside the clip
        # box, or NaN data; or, with level weights, the cell level changes), find the
        # jump by bisection and let both steps end there: this keeps the rule O(dt^2)
        # across the jump instead of O(dt).
        cls = _classes(scene, p, vals, by_level)
        flip = valid[:, 1:] & valid[:, :-1] & (cls[:, :-1] != cls[:, 1:])
        if flip.any():
            ri, ki = np.nonzero(flip)
            f = _boundary(scene, p[ri, ki], p[ri, ki + 1], by_level)
            tb = t[ri, ki] + f * (t[ri, ki + 1] - t[ri, ki])
            shift = tb - e[ri, ki + 1]
            np.add.at(ds, (ri, ki), shift)
            np.add.at(ds, (ri, ki + 1), -shift)
            ds = np.maximum(ds, 0.0)
        if plain:
            c = table(vals)
        else:
            lev = cls if by_level else np.zeros(t.shape, int)
            c = np.zeros(t.shape + (4,))
            for lv in np.unique(lev[valid]):
                if lv < scene.min_level:
                    continue  # a coarser level's cell (or NaN), not drawn: transparent
                sel = valid & (lev == lv)
                c[sel] = table(vals[sel], *weights[int(lv)])
        c[~valid] = 0.0
        a = np.clip(c[..., 3], 0.0, 1.0)
        with np.errstate(divide="ignore"):
            log_keep = np.where(a < 1, np.log1p(-a), -np.inf)  # ln(1 - a)
        x = np.where(valid & (a > 0) & (ds > 0), log_keep * (ds / table.unit), 0.0)
        opac = -np.expm1(x)  # o = 1 - (1 - a)^(ds / unit), equation 8
        keep = 1.0 - opac
        # Front to back (equations 3, 4): the transparency in front of each step.
        before = np.cumprod(np.concatenate([np.ones((len(live), 1)), keep[:, :-1]], 1), 1)
        E[live] = np.einsum("ps,psc->pc", before * opac, c[..., :3])
        T[live] = np.prod(keep, 1)
    return np.concatenate([E, (1 - T)[:, None]], -1)


@dataclass(frozen=True)
class OracleImage:
    image: np.ndarray  # (H, W, 4) premultiplied RGBA, float64
    error: np.ndarray  # (H, W, 4) Richardson estimate of its quadrature error


def render(
    scene: Scene,
    cam: amrstitch.Camera,
    tf: amrstitch.TransferFunction,
    step: float,
    level_opacity: Sequence[float] = (),
    level_saturation: Sequence[float] = (),
    background: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
    depth: np.ndarray | None = None,
    chunk_points: int = 1 << 19,
) -> OracleImage:
    """The image at ray step `step` (world units) and an estimate of its error.

    The estimate is Richardson's |I(step) - I(2 step)| / 3: for an O(dt^2) rule the error
    of I(step) is (I(2 step) - I(step)) / 3 to leading order. depth: optional (H, W)
    world distance along each ray where it ends (the hook for the renderer's depth
    limits once they exist; the renderer has none yet).
    """
    rays = camera_rays(cam)
    table = Table(tf)
    dep = None if depth is None else np.asarray(depth, float).ravel()
    args = (level_opacity, level_saturation, chunk_points, dep)
    fine = _integrate(scene, rays, table, step, *args)
    coarse = _integrate(scene, rays, table, 2 * step, *args)
    bg = np.asarray(background, float)

    def finish(img):
        T = 1 - img[:, 3:4]
        return (img + T * bg).reshape(cam.height, cam.width, 4)

    fine, coarse = finish(fine), finish(coarse)
    return OracleImage(fine, np.abs(fine - coarse) / 3)
