"""The multithreaded mesh build gives the serial mesh exactly: same cells in the same
order (so the same vertex and apex ids), same counts and volume, bit-identical images."""

import sys
from pathlib import Path

import numpy as np
import pytest
from test_mesh_shared_data import DATASETS
from test_render_cases import ramp_tf

import amrstitch

import amr_cases

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "bench"))
import generated  # noqa: E402

THREADS = (2, 3)  # 3: splits that do not divide evenly


def scattered_r4():
    """125 small ratio-4 boxes: split (folded) stitch cubes in many tasks of level 1."""
    boxes = [
        (1, *amr_cases.scaled(4, (i, j, k), (i + 1, j + 1, k + 1)))
        for i in range(2, 22, 4)
        for j in range(2, 22, 4)
        for k in range(2, 22, 4)
    ]
    return amr_cases.build(boxes, [4], n0=24)


def hierarchies():
    cases = {name: lambda name=name: amr_cases.case(name) for name in amr_cases.CASES}
    cases["scattered_r4"] = scattered_r4
    # Many boxes and about 26k explicit cells: several tasks and batches per level.
    cases["shell_n0=32"] = lambda: generated.shell_hierarchy(32)
    cases.update({name: lambda p=p: amrstitch.load(p) for name, p in DATASETS.items()})
    return cases


CASES = hierarchies()


@pytest.fixture(scope="module", params=sorted(CASES))
def serial(request):
    h = CASES[request.param]()
    return h, amrstitch.Mesh(h, threads=1)


def camera(h):
    lo, hi = amr_cases.dual_domain(h)
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    c, ext = (lo + hi) / 2, float(np.max(hi - lo))
    return amrstitch.Camera.look_at(
        c + np.array([-1.1, -1.7, -2.3]) * ext, c, (0, 0, 1), 35, 32, 32
    )


@pytest.mark.parametrize("threads", THREADS)
def test_same_cells_counts_and_volume(serial, threads):
    h, ref = serial
    mesh = amrstitch.Mesh(h, threads=threads)
    for a, b in zip(ref._explicit_cell_arrays(), mesh._explicit_cell_arrays(), strict=True):
        assert a.dtype == b.dtype and np.array_equal(a, b)
    assert mesh.num_explicit_cells == ref.num_explicit_cells
    assert mesh.cell_counts() == ref.cell_counts()
    assert mesh.volume() == ref.volume()


@pytest.mark.parametrize("threads", THREADS)
def test_same_images_every_pass(serial, threads):
    h, ref = serial
    mesh = amrstitch.Mesh(h, threads=threads)
    cam = camera(h)
    tf = ramp_tf(*h.value_range)
    want = [p.image for p in amrstitch.render(ref, cam, tf)]
    got = [p.image for p in amrstitch.render(mesh, cam, tf)]
    assert len(got) == len(want)
    for a, b in zip(want, got, strict=True):
        assert np.array_equal(a, b)
    assert np.any(want[-1][..., 3] > 0)  # the picture shows the data


def test_split_pieces_use_their_own_cubes_apex():
    # Not a comparison with threads=1 (both run the same task code): apex ids are per
    # task until appended, so a wrong offset would hand a piece another cube's apex.
    mesh = amrstitch.Mesh(scattered_r4(), threads=2)
    assert mesh.cell_counts()["folded_cubes_split"] > 100
    pos, info = mesh._explicit_cell_arrays()
    split = info[:, 2] == 1
    cubes = {}
    for p, key in zip(pos[split], map(tuple, info[split][:, [0, 4, 5, 6]]), strict=True):
        cubes.setdefault(key, []).append(p)
    for pieces in cubes.values():
        apex = pieces[0][4]
        base = np.concatenate([p[:4] for p in pieces])
        assert all(np.array_equal(p[4:], np.broadcast_to(apex, (4, 3))) for p in pieces)
        assert np.all(apex > base.min(axis=0)) and np.all(apex < base.max(axis=0))
    apexes = {tuple(pieces[0][4]) for pieces in cubes.values()}
    assert len(apexes) == len(cubes)


def test_threads_out_of_range():
    h = amr_cases.case("touching")
    with pytest.raises(ValueError, match="threads"):
        amrstitch.Mesh(h, threads=-1)
