"""Watertight on the shared real datasets (needs amrstitch.load from the readers)."""

import numpy as np
import pytest
from test_render_cases import dual_box

import amrstitch

from shared_data import DATA

FILES = [
    "amrclaw/euler_3d_radial_r22/fort.q0003",
    "amrclaw/euler_3d_radial_r22/fort.q0000",
    "amrex/plt2_F",
    "amrex/plt_eb_3d",
]


def loaded(name: str):
    """Hierarchy, mesh, centre and largest extent of the level-0 dual box of a file."""
    h = amrstitch.load(DATA / name)
    lo, hi = dual_box(h)
    return h, amrstitch.Mesh(h), (lo + hi) / 2, float(np.max(hi - lo))


def oblique(c, ext, size: int, fov: float = 35.0) -> amrstitch.Camera:
    return amrstitch.Camera.look_at(
        c + np.array([1.3, -1.7, 1.1]) * ext, c, (0, 0, 1), fov, size, size
    )


@pytest.mark.parametrize("name", FILES)
def test_dataset_chains_in_every_pass(name):
    h, mesh, c, ext = loaded(name)
    v0, v1 = h.value_range
    rgba = np.array([[0, 0, 1, 0.02], [0, 1, 0, 0.3], [1, 0, 0, 0.8]])
    tf = amrstitch.TransferFunction(rgba, v0, v1, unit=ext / 10)
    cams = {
        "oblique": oblique(c, ext, 64),
        "ortho-z": amrstitch.Camera.orthographic(
            c + (0, 0, 3 * ext), c, (0, 1, 0), 1.1 * ext, 64, 64
        ),
        "ortho-x": amrstitch.Camera.orthographic(
            c - (3 * ext, 0, 0), c, (0, 0, 1), 1.1 * ext, 64, 64
        ),
        "persp-y": amrstitch.Camera.look_at(c + (0, 3 * ext, 0), c, (0, 0, 1), 30, 65, 65),
    }
    for cname, cam in cams.items():
        for order in ("top-down", "bottom-up"):
            passes = list(amrstitch.render(mesh, cam, tf, order=order, check_watertight=True))
            assert len(passes) == h.num_levels
            for p in passes:
                assert p.stats["unchained_pixels"] == 0, (name, cname, order, p.levels)
                assert np.isfinite(p.image).all()
            if order == "top-down":
                final = passes[-1].image
            else:
                np.testing.assert_allclose(passes[-1].image, final, atol=1e-5)
        assert final[..., 3].max() > 0.05


@pytest.mark.parametrize("name", FILES)
def test_culling_transparent_cells_changes_no_pixel(name):
    # Without the watertight check, cells transparent under the transfer function are
    # not projected: every pass must equal the checked render bit for bit.
    h, mesh, c, ext = loaded(name)
    v0, v1 = h.value_range
    # Opacity 0 over the lower 40 % of the range: most cells of these files are there.
    rgba = np.array(
        [[0, 0, 1, 0.0], [0, 0, 1, 0.0], [0, 1, 0, 0.0], [0, 1, 0, 0.4], [1, 0, 0, 0.9]]
    )
    tf = amrstitch.TransferFunction(rgba, v0, v1, unit=ext / 10)
    cam = oblique(c, ext, 48)
    culled_any = False
    for order in ("top-down", "bottom-up"):
        fast = list(amrstitch.render(mesh, cam, tf, order=order))
        checked = list(amrstitch.render(mesh, cam, tf, order=order, check_watertight=True))
        for f, k in zip(fast, checked, strict=True):
            assert np.array_equal(f.image, k.image), (name, order, f.levels)
            assert f.stats["unchained_pixels"] is None and k.stats["unchained_pixels"] == 0
            assert k.stats["culled_cells"] == 0
            assert f.stats["segments"] <= k.stats["segments"]
            culled_any |= f.stats["culled_cells"] > 0
    # plt_eb_3d's zero-valued cells (inside the embedded boundary) all sit in regions
    # that also hold visible cells, so nothing there can be culled whole.
    assert culled_any == (name != "amrex/plt_eb_3d")


@pytest.mark.parametrize("name", FILES)
def test_complete_pass_projects_every_cell_once(name):
    # Regular regions, dual blocks (box borders marched as one block) and the other
    # explicit cells together are exactly the complete mesh, when the whole volume is in
    # view and nothing is culled: projected where they cover a pixel centre, unseen
    # (between pixel centres) elsewhere.
    h, mesh, c, ext = loaded(name)
    tf = amrstitch.TransferFunction([[1, 1, 1, 0.5]] * 2, *h.value_range, unit=ext)
    cam = oblique(c, ext, 32, fov=40)
    stats = amrstitch.render_image(mesh, cam, tf, check_watertight=True).stats
    counts = mesh.cell_counts()
    total = sum(v for k, v in counts.items() if k != "folded_cubes_split")
    assert stats["cells_projected"] + stats["unseen_cells"] == total
    assert stats["cells_projected"] > 0 and stats["culled_cells"] == 0
    assert stats["unchained_pixels"] == 0
    if name != "amrex/plt_eb_3d":  # its one fine box has no same-level neighbour
        assert 0 < stats["dual_blocks"] < stats["explicit_cells"] / 10
    # The gathered corner values stay below the data's own size.
    assert mesh.dual_block_bytes < h.memory_bytes
