"""Hierarchy.from_arrays validation: every rule of DESIGN.md section 3 gives a
HierarchyError that names the source, the level and the box; and files that break
the rules are rejected with the file's name."""

import numpy as np
import pytest

import amrstitch
from amrstitch import Hierarchy, HierarchyError


def cube(lo, hi, value=1.0):
    shape = tuple(b - a + 1 for a, b in zip(lo, hi, strict=True))
    return np.full(shape, value)


def base(n=8):
    return (0, (0, 0, 0), (n - 1, n - 1, n - 1), cube((0, 0, 0), (n - 1, n - 1, n - 1)))


def fine(lo, hi, level=1, value=2.0):
    return (level, lo, hi, cube(lo, hi, value))


def make(boxes, ratios=(2,), **kw):
    return Hierarchy.from_arrays((0, 0, 0), 1.0, list(ratios), boxes, source="test.src", **kw)


def test_valid_two_levels():
    h = make([base(), fine((4, 4, 4), (11, 11, 11))])
    assert h.num_levels == 2
    assert h.ratios == [2]
    assert h.value_range == (1.0, 2.0)
    assert h.dx(1) == (0.5, 0.5, 0.5)


def test_overlap_within_level():
    with pytest.raises(HierarchyError, match=r"test\.src: level 1 box \d .*overlaps box"):
        make([base(), fine((2, 2, 2), (7, 7, 7)), fine((6, 6, 6), (9, 9, 9))])


def test_overlap_on_level_zero():
    with pytest.raises(HierarchyError, match=r"level 0 box \d .*overlaps box \d"):
        make(
            [
                (0, (0, 0, 0), (3, 3, 3), cube((0, 0, 0), (3, 3, 3))),
                (0, (3, 0, 0), (5, 3, 3), cube((3, 0, 0), (5, 3, 3))),
            ],
            ratios=(),
        )


def test_misaligned_fine_box():
    with pytest.raises(HierarchyError, match=r"level 1 box 0 \(3,4,4\)-\(8,9,9\): not aligned"):
        make([base(), fine((3, 4, 4), (8, 9, 9))])


def test_misaligned_hi_side():
    with pytest.raises(HierarchyError, match="not aligned"):
        make([base(), fine((4, 4, 4), (8, 9, 9))])


def test_fine_box_outside_coarser_level():
    l0 = [
        (0, (0, 0, 0), (3, 7, 7), cube((0, 0, 0), (3, 7, 7))),
        (0, (8, 0, 0), (11, 7, 7), cube((8, 0, 0), (11, 7, 7))),
    ]
    # level 1 over the gap between the two level-0 boxes (coarse cells 4..7 in x)
    with pytest.raises(HierarchyError, match=r"level 1 box 0 .*not inside the boxes of level 0"):
        make(l0 + [fine((8, 4, 4), (13, 9, 9))], domain=((0, 0, 0), (11, 7, 7)))


def test_fine_box_outside_domain():
    with pytest.raises(HierarchyError, match=r"level 1 box 0 .*outside the domain"):
        make([base(), fine((12, 12, 12), (17, 17, 17))])


@pytest.mark.parametrize("ratio", [2.5, 0, -2, 1, float("nan")])
def test_bad_ratio(ratio):
    with pytest.raises(HierarchyError, match=r"test\.src: level 0: refinement ratio .* not an "):
        make([base(), fine((4, 4, 4), (7, 7, 7))], ratios=(ratio,))


def test_missing_ratio():
    with pytest.raises(HierarchyError, match="no refinement ratio"):
        make([base(), fine((4, 4, 4), (7, 7, 7))], ratios=())


def test_shape_mismatch():
    bad = (1, (4, 4, 4), (7, 7, 7), np.zeros((4, 4, 3)))
    with pytest.raises(HierarchyError, match=r"level 1 box 0 .*shape \(4, 4, 3\) does not match"):
        make([base(), bad])


def test_wrong_dimensionality():
    with pytest.raises(HierarchyError, match="does not match the box"):
        make([(0, (0, 0, 0), (3, 3, 3), np.zeros(64))], ratios=())


def test_improper_nesting():
    # level 2 touches the edge of level 1 without a one-cell level-1 buffer
    boxes = [base(), fine((4, 4, 4), (11, 11, 11)), fine((8, 8, 8), (11, 11, 11), level=2)]
    with pytest.raises(HierarchyError, match=r"level 2 box 0 .*not properly nested"):
        make(boxes, ratios=(2, 2))


def test_proper_nesting_at_domain_boundary_is_fine():
    # a fine box on the domain boundary needs no buffer beyond the domain
    h = make([base(), fine((0, 0, 0), (5, 5, 5))])
    assert h.num_boxes(1) == 1


def test_nesting_buffer_satisfied():
    boxes = [base(), fine((4, 4, 4), (11, 11, 11)), fine((12, 12, 12), (19, 19, 19), level=2)]
    assert make(boxes, ratios=(2, 2)).num_levels == 3


@pytest.mark.parametrize("value", [np.inf, -np.inf])
def test_infinite_values(value):
    lo, hi = (4, 4, 4), (7, 7, 7)
    a = cube(lo, hi)
    a[1, 2, 3] = value
    with pytest.raises(HierarchyError, match=r"level 1 box 0 \(4,4,4\)-\(7,7,7\): infinite"):
        make([base(), (1, lo, hi, a)])


def test_nan_is_no_data():
    lo, hi = (4, 4, 4), (7, 7, 7)
    a = cube(lo, hi, 3.0)
    a[0, 0, 0] = np.nan
    h = make([base(), (1, lo, hi, a)])
    assert np.isnan(h.data(1, 0)[0, 0, 0])
    assert h.value_range == (1.0, 3.0)


def test_empty_box():
    with pytest.raises(HierarchyError, match="empty box"):
        make([(0, (0, 0, 0), (-1, 3, 3), np.zeros((0, 4, 4)))], ratios=())


def test_bad_cell_size():
    with pytest.raises(HierarchyError, match="dx > 0"):
        Hierarchy.from_arrays((0, 0, 0), 0.0, [], [base()])


def test_level_without_boxes():
    with pytest.raises(HierarchyError, match="level 1: level has no boxes"):
        make([base(), fine((4, 4, 4), (7, 7, 7), level=2)], ratios=(2, 2))


def test_errors_from_files_name_the_file(tmp_path):
    # the readers pass the file as the source, so the core's messages name it
    boxes = [base(), fine((2, 2, 2), (7, 7, 7)), fine((6, 6, 6), (9, 9, 9))]
    path = amrstitch.write_plotfile(boxes, tmp_path / "overlap", ratios=[2], validate=False)
    with pytest.raises(
        HierarchyError, match=r"/overlap: level 1 box \d \(\d,\d,\d\)-\(\d,\d,\d\): overlaps box \d"
    ):
        amrstitch.load(path)


def test_misaligned_plotfile(tmp_path):
    boxes = [base(), fine((3, 4, 4), (8, 9, 9))]
    path = amrstitch.write_plotfile(boxes, tmp_path / "misaligned", ratios=[2], validate=False)
    with pytest.raises(HierarchyError, match=r"misaligned: level 1 box 0 .*not aligned"):
        amrstitch.load(path)


def test_writer_validates_by_default(tmp_path):
    boxes = [base(), fine((3, 4, 4), (8, 9, 9))]
    with pytest.raises(HierarchyError, match="not aligned"):
        amrstitch.write_plotfile(boxes, tmp_path / "p", ratios=[2])
