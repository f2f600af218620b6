"""amrstitch.defaults, amrstitch.layout and amrstitch.colormaps (no Blender)."""

import numpy as np
import OpenImageIO as oiio
import pytest

import amrstitch
from amrstitch import cli, colormaps, defaults
from amrstitch.layout import read_layout

from blender_harness import data_dir

DATA = data_dir()
SHARED = [
    DATA / "amrclaw" / "euler_3d_radial_r22" / "fort.q0003",
    DATA / "amrclaw" / "euler_3d_radial_r22" / "fort.q0000",
    DATA / "amrex" / "plt2_F",
    DATA / "amrex" / "plt_eb_3d",
]


@pytest.mark.parametrize("path", SHARED, ids=lambda p: p.name)
@pytest.mark.parametrize("max_level", [None, 1])
def test_layout_from_headers_matches_the_loaded_hierarchy(path, max_level):
    lay = read_layout(path, max_level)
    h = amrstitch.load(path, max_level=max_level)
    assert lay.num_levels == h.num_levels and lay.ratios == list(h.ratios)
    assert lay.fields == list(h.fields) and lay.time == h.time
    np.testing.assert_allclose(lay.origin, h.origin, rtol=0, atol=1e-15)
    for lev in range(h.num_levels):
        np.testing.assert_array_equal(lay.boxes(lev), h.boxes(lev))
        np.testing.assert_allclose(lay.dx(lev), h.dx(lev), rtol=1e-12)
        assert lay.domain(lev) == h.domain(lev)
    for name, (vmin, vmax) in lay.field_ranges.items():  # plotfiles: Cell_H min/max
        ref = amrstitch.load(path, field=name, max_level=max_level).value_range
        assert (vmin, vmax) == pytest.approx(ref)


def test_layout_of_npz_reads_no_values(tmp_path):
    h = amrstitch.load(SHARED[1])
    path = amrstitch.save_npz(h, tmp_path / "h.npz")
    lay = read_layout(path)
    assert lay.fields == [h.field] and lay.num_levels == h.num_levels
    for lev in range(h.num_levels):
        np.testing.assert_array_equal(lay.boxes(lev), h.boxes(lev))


def test_default_field_prefers_density_and_skips_degenerate():
    assert defaults.choose_field(["x_velocity", "density", "temp"]) == "density"
    assert defaults.choose_field(["volFrac", "density"]) == "density"
    assert defaults.choose_field(["x_velocity", "temp"]) == "temp"
    ranges = {"rho": (1.0, 1.0 + 1e-9), "temp": (300.0, 1500.0)}
    assert defaults.choose_field(["rho", "temp"], ranges) == "temp"  # rho is constant
    asked = []

    def value_range(name: str) -> tuple[float, float]:
        asked.append(name)
        return {"density": (2.0, 2.0), "pressure": (1.0, 5.0)}[name]

    assert defaults.choose_field(["velx", "density", "pressure"], None, value_range) == "pressure"
    assert asked == ["density", "pressure"]
    lay = read_layout(DATA / "amrex" / "plt2_F")  # x_velocity is +-1.5e-13 there
    assert defaults.choose_field(lay.fields, lay.field_ranges) == "density"


def test_weighted_quantiles_equal_repeated_values():
    rng = np.random.default_rng(3)
    values = rng.normal(size=200)
    weights = rng.integers(1, 9, size=200)
    expanded = np.sort(np.repeat(values, weights))
    got = defaults.weighted_quantiles(values, weights.astype(float), [0.5, 0.995])
    for q, g in zip([0.5, 0.995], got, strict=True):
        # within one value of the expanded sample's quantile
        k = np.searchsorted(expanded, g)
        assert abs(k / len(expanded) - q) < 0.01


@pytest.mark.parametrize("path", SHARED, ids=lambda p: p.name)
def test_visible_cells_tile_the_domain(path):
    h = amrstitch.load(path)
    values, volumes = defaults.visible_cells(h)
    lo, hi = cli._domain(h)
    assert volumes.sum() == pytest.approx(np.prod(hi - lo), rel=1e-9)
    assert values.min() >= h.value_range[0] and values.max() <= h.value_range[1]


def _two_level(values0: np.ndarray, fine_value: float) -> amrstitch.Hierarchy:
    fine = np.full((4, 4, 4), fine_value)
    return amrstitch.Hierarchy.from_arrays(
        (0, 0, 0), 1.0, [2], [(0, (0, 0, 0), (7, 7, 7), values0), (1, (4, 4, 4), (7, 7, 7), fine)]
    )


def test_value_defaults_weight_volume_and_pick_log():
    # Level 0 is 1 everywhere but the block the fine level covers (1000, unseen there).
    coarse = np.ones((8, 8, 8))
    coarse[2:4, 2:4, 2:4] = 1000.0
    h = _two_level(coarse, 5.0)
    d = defaults.value_defaults(h)
    assert d.data_max == 5.0 and d.scale == "linear"  # the covered 1000s are not seen
    wide = np.geomspace(1e-3, 1e3, 512).reshape(8, 8, 8)  # positive over 6 decades
    d = defaults.value_defaults(_two_level(wide, 1.0))
    assert d.scale == "log" and d.vmin < d.vmax
    flat = defaults.value_defaults(_two_level(np.ones((8, 8, 8)), 1.0))
    assert flat.vmin < 1.0 < flat.vmax  # a constant field still gets a valid range


def test_density_is_relative_to_the_domain():
    assert defaults.domain_size((0, 0, 0), (2, 2, 2)) == pytest.approx(4 / 3)  # 2/3 side
    small = defaults.extinction_per_unit(12.0, defaults.domain_size((0, 0, 0), (0.01,) * 3))
    big = defaults.extinction_per_unit(12.0, defaults.domain_size((0, 0, 0), (3e16,) * 3))
    assert small * 0.01 == pytest.approx(big * 3e16)


@pytest.mark.parametrize("direction", [defaults.DEFAULT_DIRECTION, (0.2, 1.0, -0.4)])
def test_fit_distance_frames_every_corner_tightly(direction):
    lo, hi = np.array([-1.0, 0.0, 2.0]), np.array([3.0, 0.5, 2.25])
    corners = defaults.box_corners(lo, hi)
    target = (lo + hi) / 2
    right, up, forward = defaults.look_axes(direction)
    ty = np.tan(np.radians(20.0))
    tx = ty * 16 / 9
    d = defaults.fit_distance(corners, target, right, up, forward, (-tx, tx), (-ty, ty), 0.1)
    cam = amrstitch.Camera.look_at(list(target - forward * d), list(target), (0, 0, 1), 40.0,
                                   1600, 900)  # fmt: skip
    px = cam.project(corners)
    ndc = np.stack([px[:, 0] / 800 - 1, 1 - px[:, 1] / 450], axis=1)
    assert np.abs(ndc).max() == pytest.approx(0.9, abs=1e-6)  # the margin, no more


def test_colormap_tables_match_matplotlib():
    import matplotlib as mpl  # installed in .venv by .ci/dev.sh (for this check only)

    t = np.arange(256) / 255  # entry k of a 256-entry matplotlib map sits at k / 255
    for name in colormaps.COLORMAPS:
        ref = mpl.colormaps[name](t)[:, :3]
        got = colormaps.colormap_rgb(name, t)
        srgb = np.where(got <= 0.0031308, 12.92 * got, 1.055 * got ** (1 / 2.4) - 0.055)
        assert np.abs(srgb - ref).max() < 2.5 / 255, name


def test_contour_bands():
    t = np.linspace(0, 1, 1001)
    a = colormaps.contour_alpha(t, 4, width=0.1)
    peaks = t[1:-1][(a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:])]
    np.testing.assert_allclose(peaks, [0.125, 0.375, 0.625, 0.875], atol=1e-3)
    assert a[0] < 1e-3 and a.max() == pytest.approx(1.0, abs=1e-3)


def _read(path) -> np.ndarray:
    inp = oiio.ImageInput.open(str(path))
    pixels = np.asarray(inp.read_image("float"))
    inp.close()
    return pixels


def test_cli_defaults_look_the_same_at_any_scale(tmp_path):
    h = amrstitch.load(SHARED[1], max_level=1)
    images = []
    for scale in (0.01, 3.0857e16):  # 1 cm and 1 pc across (roughly)
        boxes = [(lev, tuple(b[0]), tuple(b[1]), np.asarray(h.data(lev, i)))
                 for lev in range(h.num_levels) for i, b in enumerate(h.boxes(lev))]  # fmt: skip
        scaled = amrstitch.Hierarchy.from_arrays(
            tuple(scale * np.asarray(h.origin)), scale * h.dx(0)[0], list(h.ratios), boxes
        )
        path = amrstitch.save_npz(scaled, tmp_path / f"s{len(images)}.npz")
        out = tmp_path / f"out{len(images)}"
        assert cli.main(["render", str(path), "--out", str(out), "--size", "48", "32"]) == 0
        images.append(_read(out / f"{path.stem}_npz.exr"))
    assert images[0][..., 3].max() > 0.1
    np.testing.assert_allclose(images[0], images[1], atol=2e-4)


def test_cli_options_legend_boxes_colormap_contours(tmp_path):
    out = tmp_path / "out"
    args = ["render", str(SHARED[1]), "--out", str(out), "--size", "320", "180", "--max-level",
            "1", "--colormap", "magma", "--contours", "4", "--legend", "--legend-in-image",
            "--boxes", "2", "--transparent"]  # fmt: skip
    assert cli.main(args) == 0
    legend_png = _read(out / "fort_q0000_legend.png")
    assert legend_png.shape[0] == 180 and legend_png.shape[1] < 100
    final, last = _read(out / "fort_q0000.exr"), _read(out / "fort_q0000_pass1.exr")
    # The legend's panel went into the final image at the right edge (the passes have none).
    width = legend_png.shape[1]
    panel = final[:, 320 - 6 - width : 320 - 6, 3]
    assert (panel >= 0.8).mean() > 0.9 and (
        last[:, 320 - 6 - width : 320 - 6, 3] >= 0.8
    ).mean() < 0.5
    # Box lines: opaque-ish pixels in the level colours.
    lines = last[..., 3] > 0.79
    assert lines.mean() > 0.005
