"""amrstitch.series: discovery of numbered steps, header times, the frame mapping and the
bounded, change-aware step cache (no Blender needed)."""

import os
import shutil
import time

import numpy as np
import pytest

import amrstitch
from amrstitch import series

from blender_harness import data_dir

CLAW = data_dir() / "amrclaw" / "euler_3d_radial_r22"


def small_hierarchy(step: int, t: float, n: int = 4) -> amrstitch.Hierarchy:
    """Level 0 of n^3 cells and one refined box whose place moves with the step."""
    lo = (step % 2, 0, 0)
    fine = np.full((4, 4, 4), 2.0 + step)
    base = np.full((n, n, n), 1.0 + 0.1 * step)
    boxes = [
        (0, (0, 0, 0), (n - 1,) * 3, base),
        (1, tuple(2 * v for v in lo), tuple(2 * v + 3 for v in lo), fine),
    ]
    return amrstitch.Hierarchy.from_arrays((0.0, 0.0, 0.0), 1.0, [2], boxes, time=t)


@pytest.fixture()
def plotfiles(tmp_path):
    folder = tmp_path / "run"
    folder.mkdir()
    for step in (10, 0, 5, 20):  # written out of order: discovery sorts by number
        amrstitch.write_plotfile(small_hierarchy(step, 0.5 * step), folder / f"plt{step:05d}")
    (folder / "plt_other").mkdir()  # not numbered: not a step
    (folder / "plt00007").mkdir()  # no Header: not a step
    (folder / "chk00005").mkdir()  # another prefix
    return folder


def test_discover_plotfiles_from_folder_or_header(plotfiles):
    expected = [(n, str(plotfiles / f"plt{n:05d}")) for n in (0, 5, 10, 20)]
    for start in (plotfiles / "plt00005", plotfiles / "plt00020" / "Header"):
        steps = series.discover(start)
        assert [(s.number, s.path) for s in steps] == expected
    assert [series.step_time(s.path) for s in steps] == [0.0, 2.5, 5.0, 10.0]
    assert all(series.step_time(s.path) == amrstitch.load(s.path).time for s in steps)


def test_discover_amrclaw_frames_and_npz(tmp_path):
    for name in ("fort.q0003", "fort.t0003", "fort.q0000"):
        steps = series.discover(CLAW / name)
        assert [(s.number, os.path.basename(s.path)) for s in steps] == [
            (0, "fort.q0000"),
            (3, "fort.q0003"),
        ]
    times = [series.step_time(s.path) for s in steps]
    assert times == [amrstitch.load(s.path).time for s in steps] and times[0] < times[1]
    # A fort.q without its fort.t is not a frame; numbered .npz files form a series.
    for n in (2, 1, 12):
        amrstitch.save_npz(small_hierarchy(n, 0.1 * n), tmp_path / f"blast_{n:03d}.npz")
    (tmp_path / "blast_x.npz").write_bytes(b"")
    (tmp_path / "fort.q0001").write_text("")
    steps = series.discover(tmp_path / "blast_002.npz")
    assert [s.number for s in steps] == [1, 2, 12]
    assert series.step_time(steps[2].path) == pytest.approx(1.2)
    alone = tmp_path / "single.npz"
    amrstitch.save_npz(small_hierarchy(0, 0.0), alone)
    assert series.discover(alone) == [series.Step(0, str(alone))]
    with pytest.raises(amrstitch.HierarchyError, match="missing"):
        series.discover(tmp_path / "missing" / "plt00001")


def test_frame_and_time_mapping_hold_the_ends():
    # Two frames per step from frame 1: frames 1-2 step 0, 3-4 step 1, ...
    got = [series.step_for_frame(f, 3, 1, 2) for f in range(-2, 10)]
    assert got == [0, 0, 0, 0, 0, 1, 1, 2, 2, 2, 2, 2]
    times = [0.0, 0.1, 0.25, 0.7]
    got = [series.step_for_time(t, times) for t in (-1.0, 0.0, 0.05, 0.1, 0.3, 0.7, 9.0)]
    assert got == [0, 0, 0, 1, 2, 3, 3]


def test_cache_reloads_changed_files_and_stays_within_memory(plotfiles, tmp_path):
    path = plotfiles / "plt00005"
    cache = series.StepCache()
    h = cache.hierarchy(path)
    assert cache.hierarchy(str(path) + "/Header") is h  # same step, no second load
    assert cache.hierarchy(path, h.field) is h  # the default field by name
    mesh = cache.mesh(path)
    assert cache.mesh(path) is mesh and cache.loads == 1
    # Rewrite the step on disk with other values: the next access reloads it.
    shutil.rmtree(path)
    amrstitch.write_plotfile(small_hierarchy(6, 9.0), path)
    stamp = time.time() + 5
    for f in series.step_files(path):
        os.utime(f, (stamp, stamp))
    h2 = cache.hierarchy(path)
    assert h2 is not h and h2.time == 9.0 and cache.loads == 2
    assert cache.mesh(path) is not mesh
    # A bound of one step's size: older steps go, the one asked for last stays.
    one = cache.used_bytes
    cache.max_bytes = int(one * 1.5)
    for n in (0, 10, 20):
        cache.mesh(plotfiles / f"plt{n:05d}")
        assert cache.used_bytes <= cache.max_bytes
    assert {k[0] for k in cache.keys()} == {str(plotfiles / "plt00020")}
    cache.max_bytes = 1  # below any step: the last one is still kept
    assert len({k[0] for k in cache.keys()}) == 1
    assert cache.invalidate(plotfiles / "plt00020") >= 1 and not cache.keys()
    shutil.rmtree(plotfiles / "plt00000")
    with pytest.raises(amrstitch.HierarchyError, match="plt00000"):
        cache.hierarchy(plotfiles / "plt00000")
    assert series.default_cache_bytes() > 1 << 20


def test_cache_keeps_each_storage_apart(plotfiles):
    # The same step as float64 and as float32: two entries, the float32 one smaller, and
    # each asked for again is the one loaded (no reload).
    cache = series.StepCache()
    path = plotfiles / "plt00010"
    h64 = cache.hierarchy(path)
    h32 = cache.hierarchy(path, dtype="float32")
    assert (h64.dtype, h32.dtype) == ("float64", "float32")
    assert {k[3] for k in cache.keys()} == {"float32", "float64"}
    assert h32.memory_bytes < h64.memory_bytes
    assert cache.hierarchy(path, dtype="float32") is h32 and cache.hierarchy(path) is h64
    cache.mesh(path, dtype="float32")
    built = {k[3]: has_mesh for k, has_mesh in cache.keys().items()}
    assert built == {"float32": True, "float64": False}
    assert cache.loads == 2


def test_hundred_step_series_discovers_and_reads_times_fast(tmp_path):
    h = small_hierarchy(0, 0.0, n=2)
    first = amrstitch.write_plotfile(h, tmp_path / "plt00000")
    for n in range(1, 100):  # copies with their own time line: realistic headers
        dst = tmp_path / f"plt{n:05d}"
        shutil.copytree(first, dst)
        text = (dst / "Header").read_text().splitlines()
        text[2 + len(h.fields) + 1] = f"{0.01 * n}"
        (dst / "Header").write_text("\n".join(text) + "\n")
    start = time.perf_counter()
    steps = series.discover(tmp_path / "plt00042")
    times = [series.step_time(s.path) for s in steps]
    elapsed = time.perf_counter() - start
    assert len(steps) == 100 and times == pytest.approx([0.01 * n for n in range(100)])
    assert elapsed < 0.25, elapsed


def test_outline_from_headers_matches_the_loaded_hierarchy(plotfiles, tmp_path):
    npz = amrstitch.save_npz(small_hierarchy(1, 0.3), tmp_path / "one.npz")
    for path in (plotfiles / "plt00005", npz):
        h = amrstitch.load(path)
        for max_level in (None, 0):
            outline = series.read_outline(path, max_level)
            count = h.num_levels if max_level is None else 1
            assert outline.num_levels == count and outline.time == h.time
            assert np.allclose(outline.origin, h.origin, rtol=0, atol=1e-12)
            for level in range(count):
                np.testing.assert_array_equal(outline.boxes(level), h.boxes(level))
                assert np.allclose(outline.dx(level), h.dx(level), rtol=1e-15, atol=0)
    assert series.read_outline(CLAW / "fort.q0000") is None  # AMRClaw: boxes need the data
    cache = series.StepCache()
    assert isinstance(cache.outline(plotfiles / "plt00005"), series.Outline)
    assert cache.loads == 0  # headers only
    h = cache.hierarchy(plotfiles / "plt00005")
    assert cache.outline(plotfiles / "plt00005") is h  # a loaded step answers itself
    assert cache.outline(CLAW / "fort.q0000").num_boxes(2) == 6 and cache.loads == 2
