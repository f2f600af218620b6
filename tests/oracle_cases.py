"""Scenes compared with the reference integrator (tests/oracle.py), shared by the oracle
and golden-image tests (no tests here). Oracle images are cached per process.

Tolerance of a comparison renderer vs oracle (max over pixels and channels):

    tol = 4 * max(oracle error estimate) + allowance + 2e-6

- The oracle's error estimate is Richardson's |I(dt) - I(2 dt)| / 3 of its midpoint rule
  (O(dt^2)). The renderer uses the same midpoint rule with samples_per_cell samples per
  cell crossing; the scenes pick samples_per_cell so that its step (at most a level-0
  cell diagonal / samples) is no longer than the oracle's, so its error is of the same
  size: the factor 4 is 2 (both errors) times 2 (safety for the leading-order estimate).
- 2e-6: the renderer's float32 output.
- allowance: what the renderer may differ from the true interpolant by for reasons other
  than sampling, stated per scene. Since exact faces became the default (the renderer
  meets stitch and border cells at the interpolant's bilinear faces) there is none for
  geometry; what is left (measured by `python tests/measure_allowances.py`, which prints
  each view's difference beyond its sampling tolerance):
  * LINEAR: mapping="linear" interpolates the cube parameters linearly between entry and
    exit (the paper's approximation), which is not the interpolant inside non-affine
    (stitch) cells: measured up to 7.0e-4 beyond the sampling tolerance on the generated
    layouts. In regular regions and dual blocks it is exact, so on plt2_F (only dual
    hexahedra) it gets no allowance.
  * PASSES: the bottom-up pass that shows the finest level alone exceeds the sampling
    tolerance by 7.6e-6 on mixed_2_4 (every other pass, weighted or not, by nothing).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np
import oracle

import amrstitch

from amr_cases import case, dual_domain, smooth_field
from shared_data import DATA

FLOAT32 = 2e-6
LINEAR = 1.05e-3  # mapping="linear" in stitch cells (measured at most 7.0e-4 beyond)
PASSES = 1.5e-5  # mixed_2_4's bottom-up pass 0 (measured 7.6e-6 beyond)

RAMP = [[1.0, 0.1, 0.0, 0.05], [0.2, 1.0, 0.1, 0.3], [0.0, 0.2, 1.0, 0.6]]


@dataclass(frozen=True)
class View:
    """One comparison: data, camera, transfer function, renderer settings."""

    data: str  # a case name of amr_cases, or a path under the shared data
    size: int = 24
    direction: tuple = (1.3, -1.7, 1.1)  # eye = centre + direction * extent
    scale: str = "linear"
    order: str = "top-down"
    pass_index: int = -1  # -1: the complete image
    level_opacity: tuple = ()
    level_saturation: tuple = ()
    mapping: str = "exact"
    samples: int = 32
    background: tuple = (0.0, 0.0, 0.0, 0.0)
    allowance: float = 0.0
    note: str = ""
    extra: dict = field(default_factory=dict, compare=False, hash=False)


@functools.cache
def hierarchy(data: str) -> amrstitch.Hierarchy:
    if "/" in data:
        return amrstitch.load(DATA / data)
    return case(data, field=smooth_field)


@functools.cache
def mesh(data: str, max_level: int | None = None) -> amrstitch.Mesh:
    return amrstitch.Mesh(hierarchy(data), max_level=max_level)


def frame(h: amrstitch.Hierarchy) -> tuple[np.ndarray, float]:
    lo, hi = dual_domain(h)
    return (lo + hi) / 2, float(np.max(hi - lo))


def camera(v: View) -> amrstitch.Camera:
    c, ext = frame(hierarchy(v.data))
    eye = c + np.asarray(v.direction, float) * ext
    return amrstitch.Camera.look_at(eye, c, (0, 0, 1), 30.0, v.size, v.size)


def transfer(v: View) -> amrstitch.TransferFunction:
    h = hierarchy(v.data)
    _, ext = frame(h)
    lo, hi = h.value_range
    if v.scale == "log":
        lo = max(lo, hi * 1e-3)
    return amrstitch.TransferFunction(np.array(RAMP), lo, hi, scale=v.scale, unit=ext / 8)


def oracle_step(v: View) -> float:
    """A twelfth of a level-0 cell: 32 renderer samples per crossing are finer than it."""
    return float(hierarchy(v.data).dx(0)[0]) / 12


def pass_scene(v: View) -> oracle.Scene:
    """What the requested pass shows (oracle.py: top-down pass k is Mesh(max_level=k),
    bottom-up pass j the complete mesh's cells of levels >= L - j)."""
    h = hierarchy(v.data)
    top = h.num_levels - 1
    k = top if v.pass_index < 0 else v.pass_index
    if v.order == "top-down":
        return oracle.mesh_scene(h, max_level=k)
    return oracle.mesh_scene(h, min_level=top - k)


def reference(v: View) -> oracle.OracleImage:
    """The oracle image of a view (renderer-only settings do not change it)."""
    same = View(
        v.data, v.size, v.direction, v.scale, v.order, v.pass_index,
        v.level_opacity, v.level_saturation, background=v.background,
    )  # fmt: skip
    return _reference(same)


@functools.cache
def _reference(v: View) -> oracle.OracleImage:
    return oracle.render(
        pass_scene(v),
        camera(v),
        transfer(v),
        oracle_step(v),
        level_opacity=v.level_opacity,
        level_saturation=v.level_saturation,
        background=v.background,
    )


def rendered(v: View) -> amrstitch.RenderPass:
    passes = list(
        amrstitch.render(
            mesh(v.data),
            camera(v),
            transfer(v),
            level_opacity=list(v.level_opacity) or None,
            level_saturation=list(v.level_saturation) or None,
            order=v.order,
            samples_per_cell=v.samples,
            mapping=v.mapping,
            background=v.background,
            progressive=v.pass_index >= 0,
        )
    )
    return passes[v.pass_index]


def tolerance(v: View) -> float:
    return 4 * float(reference(v).error.max()) + v.allowance + FLOAT32


def compare(v: View) -> tuple[float, float, amrstitch.RenderPass]:
    """(max |renderer - oracle|, tolerance, the rendered pass)."""
    r = rendered(v)
    diff = float(np.abs(r.image - reference(v).image).max())
    return diff, tolerance(v), r


FRAME3 = "amrclaw/euler_3d_radial_r22/fort.q0003"

# Golden images (tests/golden/*.exr, written by tests/golden/regenerate.py): a few
# datasets, views, transfer functions and settings, each also compared with the oracle.
GOLDEN = {
    "amrclaw_frame3_log": View(FRAME3, scale="log"),
    "plt_eb_3d": View("amrex/plt_eb_3d", direction=(1.3, -1.7, 1.2)),
    "plt2_F_pass1": View("amrex/plt2_F", pass_index=1),
    "mixed_2_4_weights": View(
        "mixed_2_4",
        level_opacity=(0.4, 1.6, 0.7),
        level_saturation=(0.2, 1.0, 3.0),
    ),
    # Level 1 alone at ratio 4 (the triangle split was off by 3.3e-4 in 4 of 576 pixels).
    "lshape_r4_bottom_up": View("lshape_r4", order="bottom-up", pass_index=0),
}
