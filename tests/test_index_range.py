"""Index arithmetic cannot overflow (issue 12, item 2): lattice indices at and beyond
2^31 work (the mesh stores cubes as 32-bit offsets from each level's lowest cube), and
indices the core cannot handle exactly (near 2^63, or whose finest-lattice coordinate
passes 2^52) give a HierarchyError naming the file, level and box. Cases that used to
crash run in a subprocess, so a regression fails the test instead of killing pytest."""

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from test_render_cases import ramp_tf

import amrstitch
from amrstitch import Hierarchy, HierarchyError


def run_isolated(code, timeout=120):
    """Run code in a fresh interpreter, with this folder importable; return its stdout
    (a crash fails the test instead of killing pytest)."""
    here = os.path.dirname(os.path.abspath(__file__))
    code = f"import sys\nsys.path.insert(0, {here!r})\n" + textwrap.dedent(code)
    proc = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert proc.returncode == 0, f"exit {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    return proc.stdout


def two_level_at(offset, ratio=2):
    """The two-level layout of test_render_cases shifted by `offset` level-0 cells, with
    the origin shifted back so that the world geometry is the same for every offset."""
    rng = np.random.default_rng(3)
    o = np.asarray(offset, dtype=np.int64)
    r = ratio

    def box(level, lo, hi):
        lo = np.asarray(lo) + o * (r if level else 1)
        hi = np.asarray(hi) + o * (r if level else 1)
        return (level, tuple(int(v) for v in lo), tuple(int(v) for v in hi), None)

    boxes = [box(0, (0, 0, 0), (7, 7, 7)), box(1, (4, 4, 4), (9, 11, 11))]
    boxes = [
        (lev, lo, hi, rng.random(tuple(b - a + 1 for a, b in zip(lo, hi, strict=True))))
        for lev, lo, hi, _ in boxes
    ]
    origin = -o.astype(float)
    return Hierarchy.from_arrays(origin, 1.0, [r], boxes)


def image(h):
    cam = amrstitch.Camera.look_at((-6, -9, -11), (4, 4, 4), (0, 0, 1), 35, 24, 24)
    return amrstitch.render_image(amrstitch.Mesh(h), cam, ramp_tf(), check_watertight=True)


@pytest.mark.parametrize(
    "offset",
    [(2**31 - 4, 0, 0), (2**31, 2**31, 2**31), (-(2**31) - 3, 5, 2**33), (2**40, -(2**40), 7)],
)
def test_indices_at_and_beyond_2_31_render_like_index_0(offset):
    # Level-1 indices reach 2 * offset: beyond 2^31 and 2^32 (these read out of bounds in
    # Mesh::corners_from). The world geometry is the same as at offset 0, and the frame
    # is relative to the domain's corner, so the image must be the same.
    out = run_isolated(
        f"""
        import numpy as np
        from test_index_range import image, two_level_at
        base = image(two_level_at((0, 0, 0)))
        far = image(two_level_at({offset!r}))
        print("unchained", base.stats["unchained_pixels"], far.stats["unchained_pixels"])
        print("alpha", float(base.image[..., 3].max()))
        print("diff", float(np.abs(far.image - base.image).max()))
        """
    )
    assert "unchained 0 0" in out
    assert float(out.split("alpha")[1].split()[0]) > 0.1
    assert float(out.split("diff")[1].split()[0]) < 1e-6


def test_sample_and_explicit_cells_beyond_2_31():
    out = run_isolated(
        """
        import numpy as np
        import amrstitch
        from test_index_range import two_level_at
        shift = np.array([2**33, 3, 2**31 + 1])
        m0 = amrstitch.Mesh(two_level_at((0, 0, 0)))
        m = amrstitch.Mesh(two_level_at(tuple(int(v) for v in shift)))
        pts = np.random.default_rng(0).uniform(0.6, 7.4, (500, 3))
        # World points map to the same lattice positions in both: same values.
        print("sample", float(np.abs(m.sample(pts) - m0.sample(pts)).max()))
        _, info0 = m0._explicit_cell_arrays()
        _, info = m._explicit_cell_arrays()
        lev = info[:, 0]
        cubes = info[:, 4:] - np.where(lev[:, None] == 1, 2 * shift, shift)
        print("cubes", bool(np.array_equal(cubes, info0[:, 4:])))
        """
    )
    assert float(out.split("sample")[1].split()[0]) <= 1e-12
    assert "cubes True" in out


def test_level_spanning_2_31_cells_is_a_clear_error():
    # Two level-0 boxes 2^31 cells apart: the level spans more than 32-bit offsets hold.
    boxes = [
        (0, (0, 0, 0), (3, 3, 3), np.ones((4, 4, 4))),
        (0, (2**31, 0, 0), (2**31 + 3, 3, 3), np.ones((4, 4, 4))),
    ]
    h = Hierarchy.from_arrays((0, 0, 0), 1.0, [], boxes, source="far.npz")
    with pytest.raises(
        HierarchyError,
        match=r"far\.npz: level 0: its boxes span 2147483652 "
        r"cells along axis 0; the mesh supports less than 2\^31",
    ):
        amrstitch.Mesh(h)


@pytest.mark.parametrize(
    "lo, hi",
    [
        ((2**63 - 8, 0, 0), (2**63 - 1, 7, 7)),
        ((-(2**63), 0, 0), (-(2**63) + 7, 7, 7)),
        ((0, 0, -(2**63)), (7, 7, 2**63 - 1)),
        ((2**61, 0, 0), (2**61 + 7, 7, 7)),
    ],
)
def test_corners_near_int64_limits_are_refused(lo, hi):
    # Used to overflow in IndexBox (extents, refinement) and read out of bounds in
    # LevelIndex: run in a subprocess so a regression cannot kill pytest.
    out = run_isolated(
        f"""
        import numpy as np, amrstitch
        try:
            amrstitch.Hierarchy.from_arrays((0, 0, 0), 1.0, [],
                [(0, {lo!r}, {hi!r}, np.ones((8, 8, 8)))], source="edge.npz")
        except amrstitch.HierarchyError as e:
            print(e)
        """
    )
    assert "edge.npz: level 0 box 0" in out
    assert "indices beyond +-2^60 are not supported" in out


def test_domain_near_int64_limit_is_refused():
    out = run_isolated(
        """
        import numpy as np, amrstitch
        try:
            amrstitch.Hierarchy.from_arrays((0, 0, 0), 1.0, [],
                [(0, (0, 0, 0), (7, 7, 7), np.ones((8, 8, 8)))],
                domain=((-(2**63), 0, 0), (2**63 - 1, 7, 7)), source="dom.npz")
        except amrstitch.HierarchyError as e:
            print(e)
        """
    )
    assert "dom.npz: domain" in out and "beyond +-2^60" in out


def test_lattice_coordinates_beyond_2_52_are_refused():
    # Representable indices, but (index + 0.5) * ratios is no longer an exact double.
    far = [(0, (2**52, 0, 0), (2**52 + 7, 7, 7), np.ones((8, 8, 8)))]
    with pytest.raises(HierarchyError, match=r"deep\.npz: the domain .* exceed 2\^52"):
        Hierarchy.from_arrays((0, 0, 0), 1.0, [], far, source="deep.npz")
    with pytest.raises(HierarchyError, match=r"deep\.npz: level 0 box 0 .* exceed 2\^52"):
        Hierarchy.from_arrays(
            (0, 0, 0), 1.0, [], far, domain=((0, 0, 0), (7, 7, 7)), source="deep.npz"
        )
    # With ratio 4 below, 2^51 at level 0 is already 2^53 on the finest lattice.
    boxes = [
        (0, (2**51, 0, 0), (2**51 + 7, 7, 7), np.ones((8, 8, 8))),
        (1, (2**53 + 4, 4, 4), (2**53 + 11, 11, 11), np.ones((8, 8, 8))),
    ]
    with pytest.raises(HierarchyError, match=r"exceed 2\^52"):
        Hierarchy.from_arrays((0, 0, 0), 1.0, [4], boxes, source="deep.npz")


def test_ratios_multiplying_beyond_2_52_are_refused():
    boxes = [(lev, (0, 0, 0), (1, 1, 1), np.ones((2, 2, 2))) for lev in range(28)]
    with pytest.raises(
        HierarchyError,
        match=r"zoom\.npz: the refinement ratios of levels .* "
        r"multiply to more than 2\^52",
    ):
        Hierarchy.from_arrays((0, 0, 0), 1.0, [4] * 27, boxes, source="zoom.npz")


def test_deep_zoom_30_levels_ratio_2():
    # 31 levels at ratio 2, each a 4^3 box nested in the middle of the one below: the
    # finest indices pass 2^32 (the finest lattice is 2^33 cells wide).
    out = run_isolated(
        """
        import numpy as np
        import amrstitch
        boxes, lo = [], np.full(3, 4, np.int64)
        for lev in range(31):
            if lev:
                lo = 2 * lo + 2  # coarse cells lo+1..lo+2 of the box below, refined
            boxes.append((lev, tuple(int(v) for v in lo), tuple(int(v) for v in lo + 3),
                          np.full((4, 4, 4), float(lev))))
        h = amrstitch.Hierarchy.from_arrays((0, 0, 0), 1.0, [2] * 30, boxes,
                                            domain=((0, 0, 0), (7, 7, 7)))
        print("lo", int(h.boxes(30)[0, 0, 0]))
        mesh = amrstitch.Mesh(h)
        print("jacobian", mesh.jacobian_range()[0])
        # The middle of the finest box lies in its regular cells: the value is its level's.
        c = (h.boxes(30)[0, 0] + 2) * h.dx(30)[0]
        print("value", mesh.sample(np.array([c]))[0])
        """
    )
    assert int(out.split("lo")[1].split()[0]) > 2**32
    assert float(out.split("jacobian")[1].split()[0]) > 0
    assert "value 30.0" in out


def test_boxes_far_apart_in_every_axis():
    # The level index bins the bounding box of a level's boxes; 2^50 cells between two
    # boxes along each axis made its bin count overflow int64.
    out = run_isolated(
        """
        import numpy as np, amrstitch
        far = 2**50
        boxes = [(0, (0, 0, 0), (3, 3, 3), np.ones((4, 4, 4))),
                 (0, (far, far, far), (far + 3, far + 3, far + 3), np.full((4, 4, 4), 2.0))]
        h = amrstitch.Hierarchy.from_arrays((0, 0, 0), 1.0, [], boxes, source="apart.npz")
        print("boxes", h.num_boxes(0), h.data(0, 1)[0, 0, 0])
        try:
            amrstitch.Mesh(h)
        except amrstitch.HierarchyError as e:
            print(e)
        """
    )
    assert "boxes 2 2.0" in out
    assert "apart.npz: level 0: its boxes span" in out
